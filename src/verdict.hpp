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

struct ClaimResult {
  Claim claim;
  double evaluated_at_s = 0.0;  ///< the last epoch at or before by_time_s
  std::string component;        ///< alpha, beta or gamma: the one that decides
  double three_sigma_rad = 0.0;
  double ci_lo_rad = 0.0, ci_hi_rad = 0.0;
  double margin_rad = 0.0;  ///< bound - 3 sigma (> 0: inside the bound)
  Verdict verdict = Verdict::kIndeterminate;
  std::optional<double> time_to_bound_s;  ///< first epoch after which 3 sigma stays below
};

/// pass: the whole 95 % interval of 3 sigma is below the bound; fail: all above;
/// indeterminate: the bound lies inside the interval.
Verdict classify(double bound, double ci_lo, double ci_hi);

/// First epoch t_j such that 3 sigma < bound for every epoch from j to the end of the
/// series (only epochs up to `until_s`); nullopt if never.
std::optional<double> time_to_bound(const Envelope& env, double bound, double until_s);

/// Evaluate one claim. `alpha, beta, gamma` are the phase's envelopes. A "level" claim
/// takes the larger 3 sigma of alpha and gamma; "azimuth" takes beta.
ClaimResult evaluate_claim(const Claim& claim, const Envelope& alpha, const Envelope& beta,
                           const Envelope& gamma);

}  // namespace platalign
