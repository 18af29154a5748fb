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
  std::string reason;                     ///< why `verdict`, in words
  std::optional<double> time_to_bound_s;  ///< first epoch after which 3 sigma stays below
};

/// pass: the whole 95 % interval of 3 sigma is below the bound; fail: all above;
/// indeterminate: the bound lies inside the interval.
Verdict classify(double bound, double ci_lo, double ci_hi);

/// First epoch t_j such that 3 sigma < bound for every epoch from j to the end of the
/// series (only epochs up to `until_s`); nullopt if never.
std::optional<double> time_to_bound(const Envelope& env, double bound, double until_s);

/// The verdict with the failed runs counted, and its reason. More failed runs than the
/// allowance: fail, whatever the successful runs say, because a failed run is an alignment
/// that met no bound (its error is undefined or beyond the small-angle model) and the
/// statistics of the survivors say nothing about it. Otherwise the statistical verdict.
struct Judgement {
  Verdict verdict = Verdict::kIndeterminate;
  std::string reason;
};
Judgement judge(Verdict statistical, const std::string& statistical_reason,
                const RunFailures& failures);

/// Evaluate one claim. `alpha, beta, gamma` are the phase's envelopes over the successful
/// runs; `failures` the runs they leave out. A "level" claim takes the larger 3 sigma of
/// alpha and gamma; "azimuth" takes beta.
ClaimResult evaluate_claim(const Claim& claim, const Envelope& alpha, const Envelope& beta,
                           const Envelope& gamma, const RunFailures& failures);

}  // namespace platalign
