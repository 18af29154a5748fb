#pragma once
/// \file verdict.hpp
/// Verdicts on the paper's claims, evaluated on the Monte Carlo 3-sigma statistic.
#include <optional>
#include <string>
#include <vector>

#include "case.hpp"
#include "stats.hpp"

namespace platalign {

enum class Verdict { kPass, kFail, kIndeterminate };
const char* to_string(Verdict v);

/// A 3-sigma series of one quantity over a phase's epochs (rad).
struct Envelope {
  std::vector<double> t_s;
  std::vector<Summary> stats;  ///< one per epoch
};

/// The runs behind a claim's statistics: the statistics are taken over the successful
/// runs only, so the failed ones are judged here.
struct RunFailures {
  int runs = 0;            ///< requested
  int failed = 0;          ///< CVODE failure, degenerate coarse geometry, filter divergence
  double allowance = 0.0;  ///< /monte_carlo/failed_run_allowance, a fraction in [0, 1]
  double fraction() const { return runs > 0 ? static_cast<double>(failed) / runs : 0.0; }
  bool within_allowance() const { return fraction() <= allowance; }
};

/// The fine filter's consistency at one epoch: the mean NEES over the successful runs
/// against the 95 % band of the mean of `runs` chi2(dof) (stats.hpp chi2_mean_band95).
struct FilterConsistency {
  double at_s = 0.0;  ///< the epoch
  double nees_mean = 0.0;
  int runs = 0;  ///< runs in the mean (those with a finite NEES)
  int dof = 0;   ///< the number of filter states
  double band_lo = 0.0, band_hi = 0.0;
  /// In the band (false for a NaN mean: no run to judge the filter on).
  bool consistent() const { return nees_mean >= band_lo && nees_mean <= band_hi; }
};

/// The mean NEES of a phase's runs per epoch, with the number of runs behind each mean.
struct NeesSeries {
  std::vector<double> t_s;
  std::vector<double> mean;  ///< NaN where no run has a finite NEES
  std::vector<int> runs;
  int dof = 0;
};

/// The consistency at epoch j of the series.
FilterConsistency consistency_at(const NeesSeries& nees, std::size_t j);

/// How a claim's verdict depends on the filter: fine claims are judged with the NEES at
/// their evaluation epoch (nees != nullptr); coarse claims do not rest on the filter.
struct ConsistencyRule {
  const NeesSeries* nees = nullptr;
  bool accept_inconsistent = false;  ///< /requirements/accept_inconsistent_filter
};

struct ClaimResult {
  Claim claim;
  double evaluated_at_s = 0.0;  ///< the last epoch at or before by_time_s
  std::string component;        ///< alpha, beta or gamma: the one that decides
  double three_sigma_rad = 0.0;
  double ci_lo_rad = 0.0, ci_hi_rad = 0.0;
  double margin_rad = 0.0;  ///< bound - 3 sigma (> 0: inside the bound)
  Verdict verdict = Verdict::kIndeterminate;
  Verdict statistical_verdict = Verdict::kIndeterminate;  ///< on the successful runs alone
  RunFailures failures;
  /// Fine claims: the filter's consistency at evaluated_at_s; none for coarse claims.
  std::optional<FilterConsistency> consistency;
  bool accept_inconsistent = false;       ///< the rule it was judged under
  std::string reason;                     ///< why `verdict`, in words
  std::optional<double> time_to_bound_s;  ///< first epoch after which 3 sigma stays below
};

/// pass: the whole 95 % interval of 3 sigma is below the bound; fail: all above;
/// indeterminate: the bound lies inside the interval.
Verdict classify(double bound, double ci_lo, double ci_hi);

/// First epoch t_j such that 3 sigma < bound for every epoch from j to the end of the
/// series (only epochs up to `until_s`); nullopt if never.
std::optional<double> time_to_bound(const Envelope& env, double bound, double until_s);

/// The verdict with the failed runs and the filter's consistency counted, and its reason,
/// in this order:
///  1. More failed runs than the allowance: fail, whatever the successful runs say, because
///     a failed run is an alignment that met no bound (its error is undefined or beyond the
///     small-angle model) and the statistics of the survivors say nothing about it.
///  2. A fine claim on a filter whose NEES is outside its 95 % band: indeterminate, reason
///     "filter inconsistent: NEES x outside [lo, hi] ...", because the filter's covariance
///     does not describe its errors -- the run is not the filter the claim is about (a
///     mistuned P0/Q/R, an unmodelled error) -- so neither a pass nor a fail stands on it.
///     With accept_inconsistent the statistical verdict stands and the reason says so.
///  3. Otherwise the statistical verdict.
/// The statistical verdict itself (on the successful runs alone) is kept by the caller.
struct Judgement {
  Verdict verdict = Verdict::kIndeterminate;
  std::string reason;
};
Judgement judge(Verdict statistical, const std::string& statistical_reason,
                const RunFailures& failures,
                const std::optional<FilterConsistency>& consistency = std::nullopt,
                bool accept_inconsistent = false);

/// Everything a claim's verdict is decided on, as the report stores it beside the verdict
/// (/verdicts/i: three_sigma_arcsec, its interval, bound_arcsec, failed_runs of
/// /runs/requested, failed_run_allowance, consistency, accept_inconsistent_filter). The
/// angles in any one unit (the run's are rad, the report's arcsec: classify() compares
/// them only with each other). NaN: the statistic is undefined (null in the report).
struct ClaimEvidence {
  double bound = 0.0;
  double three_sigma = 0.0;
  double ci_lo = 0.0, ci_hi = 0.0;
  RunFailures failures;
  std::optional<FilterConsistency> consistency;  ///< fine claims only
  bool accept_inconsistent = false;
};

/// The statistical verdict and the verdict with its reason.
struct Decision {
  Verdict statistical = Verdict::kIndeterminate;
  Verdict verdict = Verdict::kIndeterminate;
  std::string reason;
};

/// The one decision of a claim: classify() on the interval, then judge() with the failed
/// runs and the filter's consistency. evaluate_claim() (the run) and `platalign check`
/// (report_check.hpp, re-judging a stored report) both call it, on the same inputs.
Decision decide(const ClaimEvidence& e);

/// Evaluate one claim. `alpha, beta, gamma` are the phase's envelopes over the successful
/// runs; `failures` the runs they leave out; `rule` the filter consistency it rests on
/// (fine claims: the NEES series of the same epochs, read at the evaluation epoch). A
/// "level" claim takes the larger 3 sigma of alpha and gamma; "azimuth" takes beta.
ClaimResult evaluate_claim(const Claim& claim, const Envelope& alpha, const Envelope& beta,
                           const Envelope& gamma, const RunFailures& failures,
                           const ConsistencyRule& rule = {});

}  // namespace platalign
