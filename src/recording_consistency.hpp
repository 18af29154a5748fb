#pragma once
/// \file recording_consistency.hpp
/// Does the fine filter's model describe the data it was run on? Three tests on the
/// filter's own quantities -- its innovations, corrections and estimates, never the truth --
/// that `align` and `run-one` apply to every run (docs/recording.md, "Consistency"):
///
///  (a) nis: the normalised innovation squared NIS_j = nu_j^T S_j^-1 nu_j of each epoch is
///      chi2(m), m = 3 (the accelerometer triad), for a filter whose model holds, and the
///      NIS of different epochs are independent (the innovations are white). The mean over
///      a window of K epochs is then chi2(K m) / K; every window's mean must lie inside its
///      two-sided band of probability 1 - alpha / W (W windows: Bonferroni), so that the
///      whole test raises a false alarm on a consistent run with probability <= alpha.
///  (b) correction: the attitude correction of one epoch (phi-hat before the reset, |.|)
///      must stay within the small-angle model. The filter's error model (Eq 16-19) keeps
///      the first order of exp([phi x]) = I + [phi x] + [phi x]^2 / 2 + ...: its relative
///      error is |phi| / 2; at kMaxCorrection_rad = 0.01 rad (34.4') that is 0.5 %, and a
///      correction beyond it is an update the linear model does not describe.
///  (c) prior: an estimate (the first epoch's attitude correction in n axes -- the estimate
///      of the coarse solution's error --, the gyro drift and the accelerometer bias at every
///      epoch, their prior sigmas grown by their random walks, every augmented block at
///      every epoch) must stay within
///      kPriorSigmas = 6 prior sigmas of its prior mean: an estimate x-hat = E[x | z] has
///      the variance P0 - P <= P0, and the path of a Gaussian martingale leaves +-k sigma
///      with probability <= 4 Phi(-k) (reflection), 3.9e-9 per state at k = 6.
/// The false-alarm probability of the whole test on a consistent run is at most
/// alpha + n 4 Phi(-6) = 1e-3 + n 3.9e-9 (n states) plus the probability of a correction
/// beyond 0.01 rad, which a consistent filter with an arcminute prior does not reach.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fine.hpp"

namespace platalign {

/// The tests' settings (the values above).
inline constexpr int kNisWindowEpochs = 10;
inline constexpr double kNisFalseAlarm = 1e-3;
inline constexpr double kMaxCorrection_rad = 0.01;
inline constexpr double kPriorSigmas = 6.0;

/// The two-sided band [lo, hi] of the mean of n independent chi2(dof): chi2(n dof) / n
/// between its (1 - p) / 2 and (1 + p) / 2 quantiles (Boost.Math).
void chi2_mean_band(int dof, int n, double probability, double* lo, double* hi);

/// One failed test at its first failing epoch.
struct ConsistencyFailure {
  std::string test;           ///< "nis", "correction" or "prior"
  int epoch = 0;              ///< filter epoch (1-based): the window's last for nis
  double t_s = 0.0;           ///< its time
  int window_first = 0;       ///< nis: the window's first epoch
  double window_t0_s = 0;     ///< nis: its first epoch's time
  std::string quantity;       ///< what was tested, e.g. "drift_hat_y_deg_per_h"
  double value = 0.0;         ///< in `unit`
  double lo = 0.0, hi = 0.0;  ///< the band (nis) or [-threshold, threshold]
  std::string unit;
  std::string message;  ///< in words, with the epoch
};

struct RecordingConsistency {
  bool checked = false;                      ///< false: no filter epoch to judge
  std::vector<ConsistencyFailure> failures;  ///< at most one per test, in test order
  int windows = 0;
  double nis_min_window_mean = 0.0, nis_max_window_mean = 0.0;
  double max_correction_rad = 0.0;
  double max_prior_ratio = 0.0;  ///< the largest |x-hat - x0| / sigma0
  bool consistent() const { return failures.empty(); }
  /// "filter inconsistent with the data: <first failure's message>".
  std::string reason() const;
  /// The run.json object: the tests, their settings, the extremes and the failures.
  nlohmann::json to_json() const;
};

/// The three tests on a fine result (its epochs' nis, x, x_aug and C_c_n) with the
/// filter's tuning (P0, the augmented blocks' priors). No truth is read.
RecordingConsistency check_recording_consistency(const FineSpec& tuning, const FineResult& fine);

/// The tests on a run of `align` or `run-one`: an `ok` run found inconsistent becomes not
/// ok, `failure` its reason (a run that failed already keeps its own failure).
RecordingConsistency judge_consistency(const FineSpec& tuning, const FineResult& fine, bool& ok,
                                       std::string& failure);

}  // namespace platalign
