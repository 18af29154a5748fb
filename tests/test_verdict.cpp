#define BOOST_TEST_MODULE verdict
#include <boost/test/unit_test.hpp>

#include "verdict.hpp"

BOOST_TEST_DONT_PRINT_LOG_VALUE(platalign::Verdict)

using namespace platalign;

namespace {
Envelope envelope(const std::vector<double>& t, const std::vector<double>& three_sigma) {
  Envelope e;
  e.t_s = t;
  for (double s : three_sigma) {
    Summary m;
    m.n = 1000;
    m.three_sigma = s;
    m.three_sigma_ci_lo = 0.95 * s;
    m.three_sigma_ci_hi = 1.05 * s;
    e.stats.push_back(m);
  }
  return e;
}
Claim claim(const char* quantity, double bound, double by) {
  // Strings moved in (assigning a literal trips GCC 12's false -Wrestrict, PR 105329).
  Claim c;
  c.id = std::string("x");
  c.phase = std::string("fine");
  c.quantity = std::string(quantity);
  c.bound_rad = bound;
  c.by_time_s = by;
  return c;
}
/// 1000 runs, none failed.
const RunFailures kNone{1000, 0, 0.0};
}  // namespace

BOOST_AUTO_TEST_CASE(classification) {
  BOOST_TEST(classify(10.0, 8.0, 9.0) == Verdict::kPass);
  BOOST_TEST(classify(10.0, 11.0, 12.0) == Verdict::kFail);
  BOOST_TEST(classify(10.0, 9.5, 10.5) == Verdict::kIndeterminate);
  BOOST_TEST(classify(10.0, std::nan(""), std::nan("")) == Verdict::kIndeterminate);
}

BOOST_AUTO_TEST_CASE(time_to_bound_is_the_last_entry_below) {
  // Dips below at t=2, rises at t=3, stays below from t=4.
  const Envelope e = envelope({1, 2, 3, 4, 5}, {20, 5, 12, 8, 7});
  BOOST_TEST(*time_to_bound(e, 10.0, 5.0) == 4.0);
  BOOST_TEST(!time_to_bound(e, 6.0, 5.0).has_value());
  // Only epochs up to until_s count.
  BOOST_TEST(*time_to_bound(e, 10.0, 2.0) == 2.0);
}

BOOST_AUTO_TEST_CASE(level_takes_the_worse_axis_azimuth_takes_beta) {
  const std::vector<double> t = {1, 2, 3};
  const Envelope a = envelope(t, {9, 6, 4});
  const Envelope b = envelope(t, {30, 25, 18});
  const Envelope g = envelope(t, {9, 7, 5.5});
  const ClaimResult lv = evaluate_claim(claim("level", 5.0, 3.0), a, b, g, kNone);
  BOOST_TEST(lv.component == "gamma");
  BOOST_TEST(lv.three_sigma_rad == 5.5);
  BOOST_TEST(lv.verdict == Verdict::kFail);  // CI [5.225, 5.775] above 5
  BOOST_TEST(!lv.time_to_bound_s.has_value());
  const ClaimResult az = evaluate_claim(claim("azimuth", 20.0, 3.0), a, b, g, kNone);
  BOOST_TEST(az.component == "beta");
  BOOST_TEST(az.verdict == Verdict::kPass);  // CI [17.1, 18.9]
  BOOST_TEST(*az.time_to_bound_s == 3.0);
  BOOST_TEST(az.margin_rad == 2.0);
  // Evaluated at the last epoch at or before by_time_s.
  const ClaimResult early = evaluate_claim(claim("azimuth", 26.0, 2.5), a, b, g, kNone);
  BOOST_TEST(early.evaluated_at_s == 2.0);
  BOOST_TEST(early.verdict == Verdict::kIndeterminate);  // CI [23.75, 26.25]
}

// Failed runs are left out of the statistics, so the verdict counts them: beyond the
// allowance a claim fails whatever the successful runs say (45 of 100 diverged runs used
// to give "pass").
BOOST_AUTO_TEST_CASE(failed_runs_beyond_the_allowance_fail_the_claim) {
  const RunFailures some{100, 45, 0.0};
  const Judgement j = judge(Verdict::kPass, "survivors pass", some);
  BOOST_TEST(j.verdict == Verdict::kFail);
  BOOST_TEST(j.reason.find("45 of 100 runs failed (45 %)") != std::string::npos, j.reason);
  BOOST_TEST(j.reason.find("above the allowance of 0 %") != std::string::npos, j.reason);
  BOOST_TEST(j.reason.find("survivors pass") != std::string::npos, j.reason);
  BOOST_TEST(judge(Verdict::kIndeterminate, "", some).verdict == Verdict::kFail);
  BOOST_TEST(judge(Verdict::kPass, "", RunFailures{100, 1, 0.0}).verdict == Verdict::kFail);
  // Within the allowance (the bound included): the statistics decide, the reason says so.
  const Judgement within = judge(Verdict::kPass, "survivors pass", RunFailures{100, 45, 0.45});
  BOOST_TEST(within.verdict == Verdict::kPass);
  BOOST_TEST(within.reason.find("within the allowance of 45 %") != std::string::npos,
             within.reason);
  BOOST_TEST(judge(Verdict::kPass, "", RunFailures{100, 45, 0.44}).verdict == Verdict::kFail);
  BOOST_TEST(judge(Verdict::kPass, "", RunFailures{3, 1, 1.0 / 3.0}).verdict == Verdict::kPass);
  // Every run failed and all allowed: nothing to judge on, the statistics say so.
  BOOST_TEST(judge(Verdict::kIndeterminate, "", RunFailures{10, 10, 1.0}).verdict ==
             Verdict::kIndeterminate);
  // No failure: the statistical verdict and reason unchanged.
  const Judgement none = judge(Verdict::kPass, "survivors pass", kNone);
  BOOST_TEST(none.verdict == Verdict::kPass);
  BOOST_TEST(none.reason == "survivors pass");
}

BOOST_AUTO_TEST_CASE(evaluate_claim_carries_the_failures_and_the_reason) {
  const std::vector<double> t = {1, 2, 3};
  const Envelope a = envelope(t, {9, 6, 4});
  const Envelope b = envelope(t, {30, 25, 18});
  const ClaimResult ok = evaluate_claim(claim("azimuth", 20.0, 3.0), a, b, a, kNone);
  BOOST_TEST(ok.verdict == Verdict::kPass);
  BOOST_TEST(ok.reason.find("below the bound") != std::string::npos, ok.reason);
  const ClaimResult bad =
      evaluate_claim(claim("azimuth", 20.0, 3.0), a, b, a, RunFailures{1000, 2, 0.001});
  BOOST_TEST(bad.statistical_verdict == Verdict::kPass);
  BOOST_TEST(bad.verdict == Verdict::kFail);
  BOOST_TEST(bad.failures.failed == 2);
  BOOST_TEST(bad.failures.fraction() == 0.002);
  BOOST_TEST(bad.reason.find("2 of 1000 runs failed") != std::string::npos, bad.reason);
  // No 3 sigma at all (every run failed): indeterminate on the statistics, and failed.
  const Envelope none = envelope(t, {std::nan(""), std::nan(""), std::nan("")});
  const ClaimResult all =
      evaluate_claim(claim("azimuth", 20.0, 3.0), none, none, none, RunFailures{4, 4, 0.0});
  BOOST_TEST(all.statistical_verdict == Verdict::kIndeterminate);
  BOOST_TEST(all.verdict == Verdict::kFail);
  BOOST_TEST(all.reason.find("no 3") != std::string::npos, all.reason);
}

// ---------------------------------------------------------------------------------
// The filter's consistency in the verdict (judge, consistency_at).
// ---------------------------------------------------------------------------------

namespace {
/// A mean NEES over 1000 runs of a 9-state filter, with the numbers as the band.
FilterConsistency nees(double mean, double lo = 8.53, double hi = 9.49) {
  FilterConsistency c;
  c.at_s = 480.0;
  c.nees_mean = mean;
  c.runs = 1000;
  c.dof = 9;
  c.band_lo = lo;
  c.band_hi = hi;
  return c;
}
}  // namespace

BOOST_AUTO_TEST_CASE(a_consistent_filter_changes_nothing) {
  for (const Verdict v : {Verdict::kPass, Verdict::kFail, Verdict::kIndeterminate})
    for (const RunFailures& f : {kNone, RunFailures{1000, 2, 0.01}, RunFailures{1000, 2, 0.0}}) {
      const Judgement plain = judge(v, "why", f);
      const Judgement with = judge(v, "why", f, nees(9.0));
      BOOST_TEST(with.verdict == plain.verdict);
      BOOST_TEST(with.reason == plain.reason);
    }
  // The band's ends are inside it.
  BOOST_TEST(nees(8.53).consistent());
  BOOST_TEST(nees(9.49).consistent());
  BOOST_TEST(!nees(9.4900001).consistent());
  BOOST_TEST(!nees(std::nan("")).consistent());
}

BOOST_AUTO_TEST_CASE(an_inconsistent_filter_makes_the_verdict_indeterminate) {
  for (const Verdict v : {Verdict::kPass, Verdict::kFail, Verdict::kIndeterminate}) {
    const Judgement j = judge(v, "the statistics", kNone, nees(13.4));
    BOOST_TEST(j.verdict == Verdict::kIndeterminate);
    BOOST_TEST(j.reason.rfind("filter inconsistent: NEES 13.4 outside [8.53, 9.49]", 0) == 0u,
               j.reason);
    BOOST_TEST(
        j.reason.find(std::string("statistical verdict, ") + to_string(v)) != std::string::npos,
        j.reason);
    BOOST_TEST(j.reason.find("the statistics") != std::string::npos, j.reason);
  }
  // Below the band too (an over-cautious filter), and with failed runs within the allowance.
  const Judgement low = judge(Verdict::kPass, "s", RunFailures{1000, 3, 0.01}, nees(7592.0 / 1e3));
  BOOST_TEST(low.verdict == Verdict::kIndeterminate);
  BOOST_TEST(low.reason.find("3 of 1000 runs failed") != std::string::npos, low.reason);
  // No NEES at all: the consistency is unknown, no verdict stands on it.
  const Judgement unknown = judge(Verdict::kPass, "s", kNone, nees(std::nan("")));
  BOOST_TEST(unknown.verdict == Verdict::kIndeterminate);
}

BOOST_AUTO_TEST_CASE(an_accepted_inconsistent_filter_keeps_the_verdict) {
  for (const Verdict v : {Verdict::kPass, Verdict::kFail}) {
    const Judgement j = judge(v, "the statistics", kNone, nees(7592.0), true);
    BOOST_TEST(j.verdict == v);
    BOOST_TEST(j.reason.rfind("the statistics; filter inconsistent: NEES 7592 outside", 0) == 0u,
               j.reason);
    BOOST_TEST(
        j.reason.find("accepted by /requirements/accept_inconsistent_filter") != std::string::npos,
        j.reason);
  }
  // Accepting changes nothing for a consistent filter.
  BOOST_TEST(judge(Verdict::kPass, "s", kNone, nees(9.0), true).reason == "s");
}

BOOST_AUTO_TEST_CASE(failed_runs_rule_over_the_filter) {
  const Judgement j = judge(Verdict::kPass, "s", RunFailures{1000, 2, 0.0}, nees(13.4));
  BOOST_TEST(j.verdict == Verdict::kFail);
  BOOST_TEST(j.reason.find("2 of 1000 runs failed") == 0u, j.reason);
  BOOST_TEST(j.reason.find("filter inconsistent: NEES 13.4") != std::string::npos, j.reason);
}

// evaluate_claim reads the NEES series at the claim's evaluation epoch; the band is the
// chi-square band of the mean of that epoch's runs.
BOOST_AUTO_TEST_CASE(evaluate_claim_reads_the_nees_at_its_epoch) {
  const std::vector<double> t = {1, 2, 3};
  const Envelope a = envelope(t, {9, 6, 4});
  const Envelope b = envelope(t, {30, 25, 18});
  NeesSeries n;
  n.t_s = t;
  n.mean = {9.0, 40.0, 9.1};
  n.runs = {1000, 1000, 999};
  n.dof = 9;
  const ClaimResult at2 = evaluate_claim(claim("azimuth", 30.0, 2.5), a, b, a, kNone, {&n, false});
  BOOST_REQUIRE(at2.consistency.has_value());
  BOOST_TEST(at2.consistency->at_s == 2.0);
  BOOST_TEST(at2.consistency->nees_mean == 40.0);
  BOOST_TEST(at2.statistical_verdict == Verdict::kPass);
  BOOST_TEST(at2.verdict == Verdict::kIndeterminate);
  const ClaimResult at3 = evaluate_claim(claim("azimuth", 30.0, 3.0), a, b, a, kNone, {&n, false});
  BOOST_TEST(at3.consistency->nees_mean == 9.1);
  BOOST_TEST(at3.consistency->runs == 999);
  double lo = 0, hi = 0;
  chi2_mean_band95(9, 999, &lo, &hi);
  BOOST_TEST(at3.consistency->band_lo == lo);
  BOOST_TEST(at3.consistency->band_hi == hi);
  BOOST_TEST(at3.verdict == Verdict::kPass);
  // The same claim accepted at 2 s stands; without a series (a coarse claim) none is read.
  BOOST_TEST(evaluate_claim(claim("azimuth", 30.0, 2.5), a, b, a, kNone, {&n, true}).verdict ==
             Verdict::kPass);
  BOOST_TEST(!evaluate_claim(claim("azimuth", 30.0, 2.5), a, b, a, kNone).consistency.has_value());
}
