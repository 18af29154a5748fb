#include "verdict.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "io/format.hpp"

namespace platalign {

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::kPass:
      return "pass";
    case Verdict::kFail:
      return "fail";
    case Verdict::kIndeterminate:
      return "indeterminate";
  }
  return "?";
}

Verdict classify(double bound, double ci_lo, double ci_hi) {
  if (!(ci_lo <= ci_hi)) return Verdict::kIndeterminate;  // NaN: nothing to judge on
  if (ci_hi < bound) return Verdict::kPass;
  if (ci_lo > bound) return Verdict::kFail;
  return Verdict::kIndeterminate;
}

std::optional<double> time_to_bound(const Envelope& env, double bound, double until_s) {
  std::optional<double> first;
  for (std::size_t j = 0; j < env.t_s.size() && env.t_s[j] <= until_s + 1e-9; ++j) {
    const double s = env.stats[j].three_sigma;
    if (std::isfinite(s) && s < bound) {
      if (!first) first = env.t_s[j];
    } else {
      first.reset();
    }
  }
  return first;
}

namespace {

std::string percent(double fraction) { return format_number(100.0 * fraction) + " %"; }

/// "F of N runs failed (p %)".
std::string failed_runs_text(const RunFailures& f) {
  return std::to_string(f.failed) + " of " + std::to_string(f.runs) + " runs failed (" +
         percent(f.fraction()) + ")";
}

const char* statistical_reason(Verdict v, bool judged) {
  if (!judged) return "no 3\u03C3 to judge on: fewer than two successful runs";
  switch (v) {
    case Verdict::kPass:
      return "the whole 95 % interval of 3\u03C3 is below the bound";
    case Verdict::kFail:
      return "the whole 95 % interval of 3\u03C3 is above the bound";
    case Verdict::kIndeterminate:
      break;
  }
  return "the bound lies inside the 95 % interval of 3\u03C3";
}

std::string inconsistency_text(const FilterConsistency& c) {
  if (!(c.runs > 0))
    return "filter consistency unknown: no run has a NEES at " + format_number(c.at_s) + " s";
  return "filter inconsistent: NEES " + format_number(c.nees_mean) + " outside [" +
         format_number(c.band_lo) + ", " + format_number(c.band_hi) + "] (the 95 % band of the " +
         "mean of " + std::to_string(c.runs) + " runs' NEES, " + std::to_string(c.dof) +
         " states, at " + format_number(c.at_s) + " s)";
}

}  // namespace

FilterConsistency consistency_at(const NeesSeries& nees, std::size_t j) {
  FilterConsistency c;
  c.at_s = nees.t_s.at(j);
  c.nees_mean = nees.mean.at(j);
  c.runs = nees.runs.at(j);
  c.dof = nees.dof;
  chi2_mean_band95(nees.dof, std::max(1, c.runs), &c.band_lo, &c.band_hi);
  return c;
}

Judgement judge(Verdict statistical, const std::string& statistical_reason,
                const RunFailures& failures, const std::optional<FilterConsistency>& consistency,
                bool accept_inconsistent) {
  const bool inconsistent = consistency && !consistency->consistent();
  const std::string filter = inconsistent ? inconsistency_text(*consistency) : "";
  if (!failures.within_allowance())
    return {Verdict::kFail, failed_runs_text(failures) + ", above the allowance of " +
                                percent(failures.allowance) +
                                ": a failed run is an alignment that met no bound (the "
                                "successful runs alone: " +
                                statistical_reason + ")" + (inconsistent ? "; " + filter : "")};
  const std::string runs = failures.failed > 0
                               ? "; " + failed_runs_text(failures) + ", within the allowance of " +
                                     percent(failures.allowance)
                               : "";
  if (inconsistent && !accept_inconsistent)
    return {Verdict::kIndeterminate,
            filter + ": a verdict does not stand on a filter whose covariance does not " +
                "describe its errors (the statistical verdict, " + to_string(statistical) + ": " +
                statistical_reason + ")" + runs};
  if (inconsistent)
    return {statistical, statistical_reason + "; " + filter +
                             ", accepted by /requirements/accept_inconsistent_filter" + runs};
  return {statistical, statistical_reason + runs};
}

Decision decide(const ClaimEvidence& e) {
  Decision d;
  d.statistical = classify(e.bound, e.ci_lo, e.ci_hi);
  const Judgement j = judge(d.statistical, statistical_reason(d.statistical, e.ci_lo <= e.ci_hi),
                            e.failures, e.consistency, e.accept_inconsistent);
  d.verdict = j.verdict;
  d.reason = j.reason;
  return d;
}

ClaimResult evaluate_claim(const Claim& claim, const Envelope& alpha, const Envelope& beta,
                           const Envelope& gamma, const RunFailures& failures,
                           const ConsistencyRule& rule) {
  ClaimResult r;
  r.claim = claim;
  const Envelope& ref = beta;
  int j = -1;
  for (std::size_t i = 0; i < ref.t_s.size(); ++i)
    if (ref.t_s[i] <= claim.by_time_s + 1e-9) j = static_cast<int>(i);
  if (j < 0) throw std::runtime_error("claim " + claim.id + ": no epoch at or before by_time_s");
  r.evaluated_at_s = ref.t_s[j];
  const Summary* s = nullptr;
  if (claim.quantity == "azimuth") {
    s = &beta.stats[j];
    r.component = "beta";
  } else {
    const bool a_wins = !(gamma.stats[j].three_sigma > alpha.stats[j].three_sigma);
    s = a_wins ? &alpha.stats[j] : &gamma.stats[j];
    r.component = a_wins ? "alpha" : "gamma";
  }
  r.three_sigma_rad = s->three_sigma;
  r.ci_lo_rad = s->three_sigma_ci_lo;
  r.ci_hi_rad = s->three_sigma_ci_hi;
  r.margin_rad = claim.bound_rad - s->three_sigma;
  r.failures = failures;
  r.accept_inconsistent = rule.accept_inconsistent;
  if (rule.nees) {
    // The NEES series has the envelopes' epochs: read it at the evaluation epoch.
    const NeesSeries& n = *rule.nees;
    std::size_t k = n.t_s.size();
    for (std::size_t i = 0; i < n.t_s.size(); ++i)
      if (std::abs(n.t_s[i] - r.evaluated_at_s) < 1e-9) k = i;
    if (k == n.t_s.size())
      throw std::runtime_error("claim " + claim.id + ": no NEES at its epoch " +
                               format_number(r.evaluated_at_s) + " s");
    r.consistency = consistency_at(n, k);
  }
  const Decision decided = decide({claim.bound_rad, r.three_sigma_rad, r.ci_lo_rad, r.ci_hi_rad,
                                   failures, r.consistency, rule.accept_inconsistent});
  r.statistical_verdict = decided.statistical;
  r.verdict = decided.verdict;
  r.reason = decided.reason;
  if (claim.quantity == "azimuth") {
    r.time_to_bound_s = time_to_bound(beta, claim.bound_rad, claim.by_time_s);
  } else {
    // Level: both alpha and gamma must stay below the bound.
    const auto ta = time_to_bound(alpha, claim.bound_rad, claim.by_time_s);
    const auto tg = time_to_bound(gamma, claim.bound_rad, claim.by_time_s);
    if (ta && tg) r.time_to_bound_s = std::max(*ta, *tg);
  }
  return r;
}

}  // namespace platalign
