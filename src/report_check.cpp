#include "report_check.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <type_traits>

#include "case.hpp"
#include "io/format.hpp"
#include "mc_stats.hpp"
#include "stats.hpp"
#include "units.hpp"
#include "verdict.hpp"

namespace platalign {

namespace {

/// The report's run counts (/runs); `judged` when the report has /runs/failed (every
/// report since failed runs were counted).
struct RunCounts {
  long long requested = 0, succeeded = 0, failed = 0;
  double allowance = 0.0;
  bool judged = false;
  bool monte_carlo = true;  ///< false for `run --method covariance` (no run is made)
  /// Written since each verdict carries its filter consistency (null for a coarse claim):
  /// the report has /requirements or /reference, or its echoed case
  /// /requirements/accept_inconsistent_filter (verify_report).
  bool consistency_rule = false;
};

long long count_at(const JsonReader& r, const std::string& p, long long max = LLONG_MAX) {
  const long long v = r.integer(p);
  if (v < 0) r.fail(p, "expected a count (an integer >= 0), got " + std::to_string(v));
  if (v > max) r.fail(p, "is " + std::to_string(v) + ", above " + std::to_string(max));
  return v;
}

double fraction_at(const JsonReader& r, const std::string& p) {
  const double v = r.number(p);
  if (!(v >= 0.0 && v <= 1.0)) r.fail(p, "expected a fraction in [0, 1], got " + format_number(v));
  return v;
}

std::string str(long long v) { return std::to_string(v); }

RunCounts verify_runs(const JsonReader& r) {
  RunCounts k;
  k.monte_carlo = !(r.has("/method") && r.text("/method") == "covariance");
  k.requested = count_at(r, "/runs/requested", kMaxMonteCarloRuns);
  k.succeeded = k.requested;
  if (!r.has("/runs/failed")) return k;  // written before failed runs were counted
  k.judged = true;
  k.failed = count_at(r, "/runs/failed");
  if (k.failed > k.requested)
    r.fail("/runs/failed", str(k.failed) + " failed of " + str(k.requested) + " requested");
  k.succeeded = k.requested - k.failed;
  if (r.has("/runs/succeeded") && count_at(r, "/runs/succeeded") != k.succeeded)
    r.fail("/runs/succeeded", "is " + str(r.integer("/runs/succeeded")) +
                                  ", /runs/requested - /runs/failed is " + str(k.succeeded));
  const double fraction = k.requested > 0 ? static_cast<double>(k.failed) / k.requested : 0.0;
  if (r.has("/runs/failed_fraction") && fraction_at(r, "/runs/failed_fraction") != fraction)
    r.fail("/runs/failed_fraction", "is " + format_number(r.number("/runs/failed_fraction")) +
                                        ", /runs/failed / /runs/requested is " +
                                        format_number(fraction));
  if (r.has("/runs/failed_run_allowance"))
    k.allowance = fraction_at(r, "/runs/failed_run_allowance");
  if (r.has("/failed_runs")) {  // the lowest failed runs, each once, in order
    // The writer lists every failed run, the lowest kMaxListedFailures (mc_stats.hpp) since
    // it records /statistics/listed_failures_max, all of them before.
    const std::size_t n = r.size("/failed_runs");
    const long long listed = r.has("/statistics/listed_failures_max")
                                 ? std::min<long long>(k.failed, kMaxListedFailures)
                                 : k.failed;
    if (static_cast<long long>(n) != listed)
      r.fail("/failed_runs", str(static_cast<long long>(n)) +
                                 " failed runs listed, /runs/failed is " + str(k.failed) +
                                 " (the lowest " + str(listed) + " are listed)");
    long long last = -1;
    for (std::size_t i = 0; i < n; ++i) {
      const std::string p = json_child(json_child("/failed_runs", i), "run");
      const long long run = count_at(r, p);
      if (run >= k.requested || run <= last)
        r.fail(p, "run " + str(run) + ": not a run of " + str(k.requested) +
                      " listed once in increasing order");
      last = run;
    }
  }
  return k;
}

/// The filter consistency stored at /verdicts/i/consistency, its band and its `consistent`
/// recomputed (chi2_mean_band95, FilterConsistency::consistent) and compared.
FilterConsistency read_consistency(const JsonReader& r, const std::string& c, const RunCounts& k,
                                   const std::string& claim) {
  FilterConsistency f;
  f.at_s = r.finite_number(c + "/at_s");
  f.nees_mean = r.number_or_nan(c + "/nees_mean");
  f.runs = static_cast<int>(count_at(r, c + "/nees_runs", kMaxMonteCarloRuns));
  if (k.monte_carlo && f.runs > k.succeeded)
    r.fail(c + "/nees_runs", "claim " + claim + ": " + str(f.runs) + " runs in the NEES mean, " +
                                 str(k.succeeded) + " succeeded");
  f.dof = static_cast<int>(count_at(r, c + "/nees_dof", 1000));
  if (f.dof < 1) r.fail(c + "/nees_dof", "claim " + claim + ": no filter state");
  if (r.size(c + "/nees_band95") != 2) r.fail(c + "/nees_band95", "expected [lo, hi]");
  double lo = 0, hi = 0;
  chi2_mean_band95(f.dof, std::max(1, f.runs), &lo, &hi);
  f.band_lo = r.number(c + "/nees_band95/0");
  f.band_hi = r.number(c + "/nees_band95/1");
  // Boost's chi2 quantile on another machine (another libm) may differ by an ulp or so:
  // the stored band is the recomputed one within 1e-12 relative.
  const auto same = [](double stored, double want) {
    return std::abs(stored - want) <= 1e-12 * std::abs(want);
  };
  if (!same(f.band_lo, lo) || !same(f.band_hi, hi))
    r.fail(c + "/nees_band95", "claim " + claim + ": [" + format_number(f.band_lo) + ", " +
                                   format_number(f.band_hi) + "], the 95 % band of the mean of " +
                                   str(f.runs) + " chi2(" + str(f.dof) + ") is [" +
                                   format_number(lo) + ", " + format_number(hi) + "]");
  if (r.boolean(c + "/consistent") != f.consistent())
    r.fail(c + "/consistent", "claim " + claim + ": stored " + (f.consistent() ? "false" : "true") +
                                  ", the NEES " + format_number(f.nees_mean) +
                                  " against its band gives " + (f.consistent() ? "true" : "false"));
  return f;
}

/// The 3 sigma and its interval of /verdicts/i (v), null only as the statistic allows.
void read_statistic(const JsonReader& r, const std::string& v, const RunCounts& k,
                    const std::string& claim, ClaimEvidence& e) {
  const std::string ci = v + "/three_sigma_ci95_arcsec";
  e.bound = r.finite_number(v + "/bound_arcsec");
  e.three_sigma = r.number_or_nan(v + "/three_sigma_arcsec");
  if (r.size(ci) != 2) r.fail(ci, "claim " + claim + ": expected [lo, hi]");
  e.ci_lo = r.number_or_nan(ci + "/0");
  e.ci_hi = r.number_or_nan(ci + "/1");
  const bool no_ci = std::isnan(e.ci_lo) || std::isnan(e.ci_hi);
  if (std::isnan(e.ci_lo) != std::isnan(e.ci_hi))
    r.fail(ci, "claim " + claim + ": one end of the interval null, the other a number");
  if (std::isnan(e.three_sigma) && !no_ci)
    r.fail(ci, "claim " + claim +
                   ": an interval beside a null 3 sigma (an undefined statistic "
                   "has no interval)");
  if (e.three_sigma < 0.0) r.fail(v + "/three_sigma_arcsec", "claim " + claim + ": negative");
  if (!no_ci && !(e.ci_lo <= e.three_sigma && e.three_sigma <= e.ci_hi))
    r.fail(v + "/three_sigma_arcsec", "claim " + claim + ": 3 sigma " +
                                          format_number(e.three_sigma) + " outside its interval [" +
                                          format_number(e.ci_lo) + ", " + format_number(e.ci_hi) +
                                          "]");
  if (k.monte_carlo && k.judged && k.succeeded < 2 && !no_ci)
    r.fail(ci, "claim " + claim + ": an interval of 3 sigma from " + str(k.succeeded) +
                   " successful run(s) (it needs two)");
  if (r.has(v + "/margin_arcsec")) {
    const double m = r.number_or_nan(v + "/margin_arcsec");
    const double want = e.bound - e.three_sigma;
    const double ulps = 1e-9 * std::max({1.0, std::abs(e.bound), std::abs(e.three_sigma)});
    if (std::isnan(m) != std::isnan(want) || std::abs(m - want) > ulps)
      r.fail(v + "/margin_arcsec", "claim " + claim + ": " + format_number(m) +
                                       ", bound - 3 sigma is " + format_number(want));
  }
}

Verdict parse_verdict(const JsonReader& r, const std::string& p) {
  const std::string s = r.choice(p, {"pass", "fail", "indeterminate"});
  return s == "pass" ? Verdict::kPass : s == "fail" ? Verdict::kFail : Verdict::kIndeterminate;
}

void verify_verdict(const JsonReader& r, const std::string& v, const RunCounts& k) {
  const std::string claim = r.text(v + "/id");
  const std::string phase = r.choice(v + "/phase", {"coarse", "fine"});
  const Verdict stored = parse_verdict(r, v + "/verdict");
  ClaimEvidence e;
  read_statistic(r, v, k, claim, e);
  const bool allowance = r.has(v + "/failed_run_allowance");
  const bool consistency = r.has(v + "/consistency");
  if (k.consistency_rule && !(allowance && consistency))
    r.fail(v + (allowance ? "/consistency" : "/failed_run_allowance"),
           "claim " + claim + ": missing (a report of this format judges every verdict with " +
               (allowance ? "its filter consistency, null for a coarse claim)"
                          : "its failed-run allowance)"));
  if (!allowance) {
    // Before the failed-run allowance a verdict was its interval's alone (cmd_check then
    // fails it when runs failed, or makes a fine pass on an inconsistent filter not pass).
    const Verdict interval = classify(e.bound, e.ci_lo, e.ci_hi);
    if (interval != stored)
      r.fail(v + "/verdict", "claim " + claim + ": stored \"" + to_string(stored) +
                                 "\", its 3 sigma interval against the bound gives \"" +
                                 to_string(interval) + "\"");
    return;
  }
  e.failures.allowance = fraction_at(r, v + "/failed_run_allowance");
  const long long failed = count_at(r, v + "/failed_runs");
  if (failed != k.failed)
    r.fail(v + "/failed_runs",
           "claim " + claim + ": " + str(failed) + ", /runs/failed is " + str(k.failed));
  if (r.has("/runs/failed_run_allowance") && e.failures.allowance != k.allowance)
    r.fail(v + "/failed_run_allowance",
           "claim " + claim + ": differs from /runs/failed_run_allowance");
  e.failures.runs = static_cast<int>(k.requested);
  e.failures.failed = static_cast<int>(k.failed);
  if (r.has(v + "/failed_fraction") &&
      fraction_at(r, v + "/failed_fraction") != e.failures.fraction())
    r.fail(v + "/failed_fraction", "claim " + claim + ": differs from /runs/failed_fraction");
  if (consistency) {
    const std::string c = v + "/consistency";
    const bool fine = phase == "fine";
    if (fine != !r.at(c).is_null())
      r.fail(c, "claim " + claim +
                    (fine ? ": a fine claim rests on the filter's consistency"
                          : ": a coarse claim does not rest on the filter"));
    if (fine) {
      e.consistency = read_consistency(r, c, k, claim);
      e.accept_inconsistent = r.boolean(c + "/accept_inconsistent_filter");
      if (r.has("/requirements/accept_inconsistent_filter") &&
          e.accept_inconsistent != r.boolean("/requirements/accept_inconsistent_filter"))
        r.fail(c + "/accept_inconsistent_filter",
               "claim " + claim + ": differs from /requirements/accept_inconsistent_filter");
    }
  }
  const Decision d = decide(e);
  if (r.has(v + "/statistical_verdict") &&
      parse_verdict(r, v + "/statistical_verdict") != d.statistical)
    r.fail(v + "/statistical_verdict", "claim " + claim + ": stored \"" +
                                           r.text(v + "/statistical_verdict") +
                                           "\", its 3 sigma interval against the bound gives \"" +
                                           to_string(d.statistical) + "\"");
  if (stored != d.verdict)
    r.fail(v + "/verdict", "claim " + claim + ": stored \"" + to_string(stored) +
                               "\", recomputed from the statistics beside it \"" +
                               to_string(d.verdict) + "\" (" + d.reason + ")");
}

/// `p` (a number or a boolean) as the case ran it: `want`.
template <class T>
void expect_as_run(const JsonReader& r, const std::string& p, T stored, T want,
                   const std::string& what) {
  if (stored == want) return;
  std::string w, s;
  if constexpr (std::is_same_v<T, bool>) {
    w = want ? "true" : "false";
    s = stored ? "true" : "false";
  } else {
    w = format_number(want);
    s = format_number(stored);
  }
  r.fail(p, what + s + ", the case as run (/case/echo) has " + w);
}

/// The allowance, the acceptance of an inconsistent filter and each claim's bound are the
/// case's: re-read from /case/echo (parse_case, the very parse of the run) and compared,
/// after the verdicts (which are judged on the report's copies).
void verify_against_echo(const JsonReader& r, bool current) {
  const Case c = parse_case(r.at("/case/echo"), r.origin() + " /case/echo");
  if (current || r.has("/runs/failed_run_allowance"))
    expect_as_run(r, "/runs/failed_run_allowance", r.number("/runs/failed_run_allowance"),
                  c.monte_carlo.failed_run_allowance, "");
  if (current || r.has("/requirements/accept_inconsistent_filter"))
    expect_as_run(r, "/requirements/accept_inconsistent_filter",
                  r.boolean("/requirements/accept_inconsistent_filter"),
                  c.requirements.accept_inconsistent_filter, "");
  const std::size_t n = r.has("/verdicts") ? r.size("/verdicts") : 0;
  if (n != c.claims.size())
    r.fail("/verdicts", str(static_cast<long long>(n)) + " verdicts, the case as run " +
                            "(/case/echo) has " + str(static_cast<long long>(c.claims.size())) +
                            " claims");
  for (std::size_t i = 0; i < n; ++i) {
    const std::string v = json_child("/verdicts", i);
    const Claim& cl = c.claims[i];
    const std::string claim = r.text(v + "/id");
    if (claim != cl.id)
      r.fail(v + "/id",
             "claim " + claim + ": the case as run (/case/echo) has claim " + cl.id + " here");
    const std::string of = "claim " + claim + ": ";
    expect_as_run(r, v + "/bound_arcsec", r.number(v + "/bound_arcsec"),
                  cl.bound_rad / units::arcsec, of);
    if (r.has(v + "/failed_run_allowance"))
      expect_as_run(r, v + "/failed_run_allowance", r.number(v + "/failed_run_allowance"),
                    c.monte_carlo.failed_run_allowance, of);
    const std::string a = v + "/consistency/accept_inconsistent_filter";
    if (r.has(a)) expect_as_run(r, a, r.boolean(a), c.requirements.accept_inconsistent_filter, of);
  }
}

}  // namespace

void verify_report(const JsonReader& rep) {
  RunCounts k = verify_runs(rep);
  // /requirements, /reference and the echoed case's accept_inconsistent_filter all came
  // with the per-verdict consistency: any one of them marks the format.
  k.consistency_rule = rep.has("/requirements") || rep.has("/reference") ||
                       rep.has("/case/echo/requirements/accept_inconsistent_filter");
  if (!rep.has("/verdicts")) return;
  if (!rep.at("/verdicts").is_array()) rep.fail("/verdicts", "expected an array of verdicts");
  for (std::size_t i = 0; i < rep.size("/verdicts"); ++i)
    verify_verdict(rep, json_child("/verdicts", i), k);
  // The case as run: required since the consistency rule (every report the tool wrote
  // echoes its case); an older report with failed-run allowances is compared when it has it.
  if (k.consistency_rule || (rep.has("/runs/failed_run_allowance") && rep.has("/case/echo")))
    verify_against_echo(rep, k.consistency_rule);
}

}  // namespace platalign
