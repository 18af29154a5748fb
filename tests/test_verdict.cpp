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
