#pragma once
/// \file covariance_analysis.hpp
/// Linear covariance analysis (docs/algorithm.md §9): the covariance of the TRUE errors of
/// the coarse and the fine alignment, without a Monte Carlo, on the case's nominal
/// trajectory (the centre of the initial-attitude dispersion, no sensor error, no noise).
///
/// Everything random in a run is, to first order, a linear input of the closed loop:
///  * the random constants p of the sensor model (every enabled term of sensors.hpp:
///    accelerometer bias, scale factor, asymmetry, installation; gyro drift bias,
///    g-sensitive and cross terms, torquer installation and scale factor), drawn once per
///    run with their case sigmas;
///  * the white noises: gyro rate noise held per torque period, accelerometer noise per
///    sample, with the truth's sigmas (not the filter's Q and R).
/// The coarse solution is linearised about the nominal samples (its sensitivity to every
/// sample it reads: central differences of the two-epoch solvers, the Gauss-Newton normal
/// equations of the optimal fit), so the coarse attitude error enters the fine phase with
/// its correlation with the drift and bias it came from. The fine phase replays the
/// filter's own recursion on the nominal run (fine_align with FineStep records: the same
/// Phi, Qd, H, P0, R, hence the same gains K_k) and propagates the true error
///   e- = Phi e + (Gamma-weighted unmodelled rate) + Gamma n_g,
///   e+ = (I - K H) e - K (H_p p + v)
/// with the truth's error dynamics, so the mismatch between the 9-state model and the
/// truth (unmodelled terms, tuning that differs from the sensors) is in the result.
///
/// The filter's own covariance on the same run is split by its sources (P0 blocks, each Q
/// term, R: filter_covariance_budget, PSINS "kfstat"), and the true covariance by the
/// physical sources (CovarianceResult::*by_source); both sum to their totals exactly.
#include <string>
#include <vector>

#include "case.hpp"
#include "fine.hpp"
#include "fine_model.hpp"
#include "verdict.hpp"

namespace platalign {

/// One independent source of the true errors.
struct CovarianceSource {
  std::string id;      ///< the case key it comes from, e.g. "/accelerometer/bias_ug"
  std::string title;   ///< as printed
  bool noise = false;  ///< white noise; else a random constant per run (columns of p)
  int offset = 0;      ///< constants: first column in the parameter vector p
  int size = 0;        ///< constants: number of components
};

/// Covariance series of one phase (SI; alpha, beta, gamma about N, U, E).
struct PhaseCovariance {
  std::vector<double> t_s;
  std::vector<Mat3> abg;  ///< true covariance of (alpha, beta, gamma); NaN if degenerate
  /// [source][epoch]: the variance of alpha, beta, gamma that source alone gives.
  std::vector<std::vector<Vec3>> abg_by_source;
  /// Standard error of the variances of alpha, beta, gamma from the attitude sample.
  std::vector<Vec3> abg_se;
};

/// The fine phase: the true covariance of every state error and the filter's own.
struct FineCovariance : PhaseCovariance {
  std::vector<StateMat> error;        ///< true covariance of truth - estimate (phi: c axes)
  std::vector<StateMat> filter_P;     ///< the filter's own P after the update
  std::vector<Mat3> filter_abg;       ///< the filter's covariance of alpha, beta, gamma
  std::vector<double> expected_nees;  ///< E[NEES] = tr(P^-1 C_true)
  /// [source][epoch]: the variance of every state error that source alone gives.
  std::vector<std::vector<StateVec>> error_by_source;
  std::vector<StateVec> error_se;  ///< standard error of diag(error), attitude sample
};

struct CovarianceResult {
  std::vector<CovarianceSource> sources;  ///< enabled sources, constants first
  PhaseCovariance coarse;                 ///< the coarse history epochs
  double coarse_end_s = 0.0;
  Mat3 coarse_end_abg = Mat3::Zero();      ///< at the window end (the solution handed on)
  std::vector<Vec3> coarse_end_by_source;  ///< [source]
  Vec3 coarse_end_se = Vec3::Zero();       ///< standard error of its variances
  FineCovariance fine;
  /// What the linearisation leaves out or approximates, in words (reported).
  std::vector<std::string> assumptions;
  int attitude_nodes = 1;  ///< nominal trajectories averaged (CovarianceOptions)
  double wall_s = 0.0;     ///< time the analysis took
};

/// How the initial-attitude dispersion is integrated. The errors' covariance depends on
/// the attitude (the tilt of the rotation axis sets what a single-axis schedule observes:
/// on the paper baseline the final azimuth 3 sigma is 0.8" with a vertical axis and 5"
/// with 5 deg of tilt toward E, with a ridge in the tilt's direction that product rules
/// resolve poorly), so the analysis runs on the nominal trajectories from the initial
/// attitudes of the case's Monte Carlo runs 0 ... attitude_samples - 1 (the same streams:
/// common random numbers) and takes their mean, with its standard error. A case without
/// attitude dispersion, or attitude_samples = 1, has one nominal trajectory (the centre).
inline constexpr int kMaxAttitudeSamples = 100000;
struct CovarianceOptions {
  int attitude_samples = 64;
  /// Threads analysing the attitudes side by side (each attitude on its own, summed in
  /// node order: the same numbers at any count); 0: all hardware threads.
  int threads = 1;
};
struct AttitudeNode {
  Mat3 C_p_n0 = Mat3::Identity();
  double weight = 1.0;  ///< the weights sum to 1
};
std::vector<AttitudeNode> attitude_nodes(const Case& c, const CovarianceOptions& o = {});
/// The options the reports use: the default attitude sample, but never more attitudes than
/// the case's Monte Carlo has runs (so the analysis costs about what a few runs cost when
/// the Monte Carlo is small, e.g. `--runs 1`), on `threads` threads (0: all).
CovarianceOptions covariance_options_for(const Case& c, int threads = 1);

/// The analysis of a case. Throws AlignmentError (coarse.hpp) when a nominal coarse
/// geometry is degenerate, std::invalid_argument for a case it cannot linearise
/// (period-mean samples), std::runtime_error when the filter fails on a nominal run.
CovarianceResult covariance_analysis(const Case& c, const CovarianceOptions& o = {});

/// The fine filter's own recursion on the nominal run from C_p_n0 (the run the analysis
/// linearises about): the epochs' times, what the filter used at each (its Phi, Qd, H),
/// its P0 and R. The observability analysis (observability.hpp) reads its model from it.
/// Throws as covariance_analysis does.
struct NominalFilter {
  double t0_s = 0.0;            ///< start of the fine phase, s
  std::vector<double> t_s;      ///< [j-1]: fine epoch j, s
  std::vector<FineStep> steps;  ///< [j-1]: fine epoch j
  StateMat P0 = StateMat::Zero();
  Mat3 R = Mat3::Zero();
  Vec3 g_c0 = Vec3::Zero();  ///< the specific force in computed axes at t0, m/s^2 (up)
};
NominalFilter nominal_filter(const Case& c, const Mat3& C_p_n0);

/// 3-sigma envelopes of alpha, beta, gamma from a covariance series: each Summary holds
/// 3 sigma and, as its interval, 3 sqrt(variance -+ 1.96 se) from the attitude sample's
/// standard error (the point itself when there is one nominal trajectory), n = 0.
struct CovarianceEnvelopes {
  Envelope alpha, beta, gamma;
};
CovarianceEnvelopes covariance_envelopes(const PhaseCovariance& p);
/// The coarse envelopes with the window end appended when the history does not end there.
CovarianceEnvelopes coarse_covariance_envelopes(const CovarianceResult& r);

/// The case's claims judged on the covariance envelopes (verdict.hpp evaluate_claim): no
/// run fails; a fine claim rests on the expected NEES against the band of a Monte Carlo of
/// the case's run count.
std::vector<ClaimResult> covariance_claims(const Case& c, const CovarianceResult& r);

/// One source of the filter's own covariance and its contribution.
struct FilterBudgetTerm {
  std::string id;     ///< the tuning key, e.g. "/fine/P0/attitude", "/fine/Q/gyro_noise", "/fine/R"
  std::string title;  ///< as printed
  std::vector<Vec3> abg;        ///< [time]: variance of alpha, beta, gamma (rad^2)
  std::vector<StateVec> state;  ///< [time]: variance of every state (SI^2)
};

/// The filter's P on the nominal runs split by source: each P0 block, each Q term, R, by
/// the Joseph recursion with the filter's gain sequence run for that source alone. The
/// terms sum to the total (the filter's P) to rounding.
struct FilterCovarianceBudget {
  std::vector<double> t_s;  ///< the fine epochs used: the last at or before each request
  std::vector<FilterBudgetTerm> terms;
  std::vector<Vec3> total_abg;        ///< [time]: the filter's variance of alpha, beta, gamma
  std::vector<StateVec> total_state;  ///< [time]
};
/// Averaged over the same attitude nodes as covariance_analysis. Throws
/// std::invalid_argument for a time before the first fine epoch.
FilterCovarianceBudget filter_covariance_budget(const Case& c, std::vector<double> at_times_s,
                                                const CovarianceOptions& o = {});

}  // namespace platalign
