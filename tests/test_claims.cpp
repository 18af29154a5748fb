#define BOOST_TEST_MODULE claims
// Unit tests of src/claims.hpp on hand-made Monte Carlo data whose statistics are known
// in closed form: envelopes, the coarse window-end substitution, verdicts, time to bound.
#include <boost/test/unit_test.hpp>
#include <cmath>

#include "claims.hpp"
#include "io/format.hpp"
#include "support/cases.hpp"
#include "units.hpp"

using namespace platalign;
using nlohmann::json;
namespace u = units;

namespace {

/// 10 s coarse + 20 s fine; claims on both phases.
Case claims_case() {
  json o = test::errors_off();
  o["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 30.0}};
  o["claims"] = {{{"id", "cl"},
                  {"phase", "coarse"},
                  {"quantity", "level"},
                  {"bound_arcsec", 10.0},
                  {"by_time_s", 10.0}},
                 {{"id", "ca"},
                  {"phase", "coarse"},
                  {"quantity", "azimuth"},
                  {"bound_arcsec", 10.0},
                  {"by_time_s", 5.0}},
                 {{"id", "fl"},
                  {"phase", "fine"},
                  {"quantity", "level"},
                  {"bound_arcsec", 5.0},
                  {"by_time_s", 30.0}},
                 {{"id", "fa"},
                  {"phase", "fine"},
                  {"quantity", "azimuth"},
                  {"bound_arcsec", 1.0},
                  {"by_time_s", 30.0}}};
  return test::make_case(o);
}

/// Runs with values +a, -a alternating (sample std a sqrt(n/(n-1))). Fine alpha/gamma:
/// a = 2" (3 sigma ~ 6" > 5": fail) except gamma = 1"; beta decays as 10"/t_e so its
/// 3 sigma crosses 1" at a known epoch. Coarse history: alpha 1", beta 100"; the window
/// end (coarse_final) alpha 20". The NEES is `nees` at every epoch, the dof (9) by default:
/// a consistent filter.
std::vector<RunRow> synthetic_rows(const Case& c, int runs, double nees = 9.0) {
  const StatsLayout l = stats_layout(c);
  const std::vector<double> t = c.timeline().fine_epoch_times();
  constexpr int W = FineSeries::kWidth;
  std::vector<RunRow> rows(static_cast<std::size_t>(runs));
  for (int r = 0; r < runs; ++r) {
    RunRow& row = rows[static_cast<std::size_t>(r)];
    const double s = r % 2 ? -1.0 : 1.0;
    row.ok = true;
    row.fine.assign(static_cast<std::size_t>(l.fine_epochs) * W, 0.0);
    for (int e = 0; e < l.fine_epochs; ++e) {
      double* v = &row.fine[static_cast<std::size_t>(e) * W];
      v[FineSeries::kAbg + 0] = s * 2.0 * u::arcsec;
      v[FineSeries::kAbg + 1] = s * 10.0 / t[static_cast<std::size_t>(e)] * u::arcsec;
      v[FineSeries::kAbg + 2] = s * 1.0 * u::arcsec;
      v[FineSeries::kNees] = nees;
    }
    row.coarse.assign(static_cast<std::size_t>(l.coarse_epochs) * 3, 0.0);
    for (int j = 0; j < l.coarse_epochs; ++j) {
      row.coarse[static_cast<std::size_t>(j) * 3 + 0] = s * u::arcsec;
      row.coarse[static_cast<std::size_t>(j) * 3 + 1] = s * 100.0 * u::arcsec;
    }
    row.coarse_final[0] = s * 20.0 * u::arcsec;
    row.by_solver.assign(static_cast<std::size_t>(l.solvers) * 3, 0.0);
  }
  return rows;
}

McData stats(const Case& c, const std::vector<RunRow>& rows) {
  return monte_carlo_statistics(c, rows, McOptions{});
}

McData synthetic(const Case& c, int runs, double nees = 9.0) {
  return stats(c, synthetic_rows(c, runs, nees));
}

/// Run r failed (its values in no statistic).
void fail(std::vector<RunRow>& rows, int r) {
  rows[static_cast<std::size_t>(r)].ok = false;
  rows[static_cast<std::size_t>(r)].failure = "fine filter diverged: test";
}

}  // namespace

BOOST_AUTO_TEST_CASE(envelopes_have_the_closed_form_sigma) {
  const Case c = claims_case();
  const int n = 400;
  const McData d = synthetic(c, n);
  const PhaseEnvelopes f = fine_envelopes(d);
  const double k = std::sqrt(static_cast<double>(n) / (n - 1));
  BOOST_TEST(f.alpha.stats.back().three_sigma / u::arcsec == 6.0 * k,
             boost::test_tools::tolerance(1e-12));
  BOOST_TEST(f.gamma.stats.front().three_sigma / u::arcsec == 3.0 * k,
             boost::test_tools::tolerance(1e-12));
  // +v and -v alternating: mean 0 but for the streaming update's rounding.
  BOOST_TEST(std::abs(f.beta.stats.back().mean) <= 1e-12 * f.beta.stats.back().std);
  const PhaseEnvelopes co = coarse_envelopes(d);
  BOOST_TEST(co.beta.stats.size() == 20u);
  BOOST_TEST(co.beta.stats[3].three_sigma / u::arcsec == 300.0 * k,
             boost::test_tools::tolerance(1e-12));
  // A failed run is left out of the coarse envelope.
  std::vector<RunRow> g = synthetic_rows(c, n);
  fail(g, 0);
  BOOST_TEST(coarse_envelopes(stats(c, g)).alpha.stats[0].n == n - 1);
}

BOOST_AUTO_TEST_CASE(verdicts_and_time_to_bound) {
  const Case c = claims_case();
  const McData d = synthetic(c, 400);
  const std::vector<ClaimResult> v = evaluate_claims(c, d);
  BOOST_REQUIRE(v.size() == 4u);
  // Coarse level at the window end uses the final solution (20" -> 3 sigma 60"): fail,
  // though the history's last epoch (1") would pass.
  BOOST_TEST(std::string(to_string(v[0].verdict)) == to_string(Verdict::kFail));
  BOOST_TEST(v[0].three_sigma_rad / u::arcsec == 60.0, boost::test_tools::tolerance(0.01));
  // Coarse azimuth by 5 s: judged on the history (300"): fail, evaluated at 5 s.
  BOOST_TEST(std::string(to_string(v[1].verdict)) == to_string(Verdict::kFail));
  BOOST_TEST(v[1].evaluated_at_s == 5.0, boost::test_tools::tolerance(1e-9));
  // Fine level: the larger of alpha (6") and gamma (3") decides: fail on alpha.
  BOOST_TEST(std::string(to_string(v[2].verdict)) == to_string(Verdict::kFail));
  BOOST_TEST(v[2].component == "alpha");
  // Fine azimuth: 3 sigma = 30"/t_e < 1" from t_e > 30 s: only at the last epoch (30 s,
  // exactly 1" times the n/(n-1) factor: above) -> never below within the run.
  BOOST_TEST(!v[3].time_to_bound_s.has_value());
  // With a bound of 1.1" it holds from the first epoch with 30.03"/t < 1.1".
  Case c2 = c;
  c2.claims[3].bound_rad = 1.1 * u::arcsec;
  const ClaimResult a = evaluate_claims(c2, d)[3];
  BOOST_REQUIRE(a.time_to_bound_s.has_value());
  const double k = std::sqrt(400.0 / 399.0);
  BOOST_TEST(*a.time_to_bound_s == std::ceil(30.0 * k / 1.1), boost::test_tools::tolerance(1e-9));
  BOOST_TEST(std::string(to_string(a.verdict)) == to_string(Verdict::kPass));
}

// The statistics drop the failed runs; the verdicts must not: a claim the successful runs
// pass fails when more runs failed than /monte_carlo/failed_run_allowance allows.
BOOST_AUTO_TEST_CASE(failed_runs_count_against_every_claim) {
  Case c = claims_case();
  c.claims[3].bound_rad = 1.1 * u::arcsec;  // passes on the synthetic data
  std::vector<RunRow> rows = synthetic_rows(c, 400);
  for (int r = 0; r < 10; ++r) fail(rows, r);  // five + and five -: the survivors' sigma stays
  const McData d = stats(c, rows);
  const ClaimResult strict = evaluate_claims(c, d)[3];
  BOOST_TEST(std::string(to_string(strict.statistical_verdict)) == "pass");
  BOOST_TEST(std::string(to_string(strict.verdict)) == "fail");
  BOOST_TEST(strict.failures.failed == 10);
  BOOST_TEST(strict.failures.runs == 400);
  BOOST_TEST(strict.reason.find("10 of 400 runs failed") != std::string::npos, strict.reason);
  for (const ClaimResult& v : evaluate_claims(c, d))
    BOOST_TEST(std::string(to_string(v.verdict)) == "fail", v.claim.id);
  c.monte_carlo.failed_run_allowance = 10.0 / 400.0;
  BOOST_TEST(std::string(to_string(evaluate_claims(c, d)[3].verdict)) == "pass");
  c.monte_carlo.failed_run_allowance = 0.02;
  BOOST_TEST(std::string(to_string(evaluate_claims(c, d)[3].verdict)) == "fail");
}

// ---------------------------------------------------------------------------------
// Consistency is part of the verdict: the fine NEES at the claim's epoch against its band.
// ---------------------------------------------------------------------------------

namespace {

/// The NEES of epochs at or before `until_s` set to `nees` in every run.
void set_early_nees(const Case& c, std::vector<RunRow>& rows, double until_s, double nees) {
  const std::vector<double> t = c.timeline().fine_epoch_times();
  for (RunRow& row : rows)
    for (std::size_t e = 0; e < t.size(); ++e)
      if (t[e] <= until_s + 1e-9) row.fine[e * FineSeries::kWidth + FineSeries::kNees] = nees;
}

}  // namespace

// A mean NEES of 20 over 400 runs of a 9-state filter (band about [8.6, 9.4]): every fine
// verdict is indeterminate with the NEES in its reason, the statistical verdict kept;
// coarse verdicts are untouched. Accepted, the statistical verdicts stand.
BOOST_AUTO_TEST_CASE(an_inconsistent_filter_makes_every_fine_verdict_indeterminate) {
  Case c = claims_case();
  c.claims[3].bound_rad = 1.1 * u::arcsec;  // a pass on the synthetic data
  const std::vector<ClaimResult> ok = evaluate_claims(c, synthetic(c, 400));
  const std::vector<ClaimResult> bad = evaluate_claims(c, synthetic(c, 400, 20.0));
  BOOST_REQUIRE(bad.size() == 4u);
  double lo = 0, hi = 0;
  chi2_mean_band95(kStates, 400, &lo, &hi);
  BOOST_TEST_REQUIRE((lo < 9.0 && 9.0 < hi && hi < 20.0));
  for (std::size_t i = 0; i < 4; ++i) {
    BOOST_TEST(std::string(to_string(bad[i].statistical_verdict)) ==
               to_string(ok[i].statistical_verdict));
    if (bad[i].claim.phase == "coarse") {
      BOOST_TEST(!bad[i].consistency.has_value());
      BOOST_TEST(std::string(to_string(bad[i].verdict)) == to_string(ok[i].verdict));
      BOOST_TEST(bad[i].reason == ok[i].reason);
      continue;
    }
    BOOST_REQUIRE(bad[i].consistency.has_value());
    BOOST_TEST(bad[i].consistency->nees_mean == 20.0);
    BOOST_TEST(bad[i].consistency->runs == 400);
    BOOST_TEST(bad[i].consistency->dof == 9);
    BOOST_TEST(bad[i].consistency->band_lo == lo);
    BOOST_TEST(bad[i].consistency->band_hi == hi);
    BOOST_TEST(bad[i].consistency->at_s == 30.0);
    BOOST_TEST(!bad[i].consistency->consistent());
    BOOST_TEST(ok[i].consistency->consistent());
    BOOST_TEST(std::string(to_string(bad[i].verdict)) == "indeterminate", bad[i].claim.id);
    const std::string prefix = "filter inconsistent: NEES 20 outside [" + format_number(lo) + ", " +
                               format_number(hi) + "]";
    BOOST_TEST(bad[i].reason.rfind(prefix, 0) == 0u, bad[i].reason);
  }
  // Both a fail (fl) and a pass (fa) became indeterminate.
  BOOST_TEST(std::string(to_string(ok[2].verdict)) == "fail");
  BOOST_TEST(std::string(to_string(ok[3].verdict)) == "pass");
  // Accepted: the statistical verdicts stand and the reason says the filter was accepted.
  c.requirements.accept_inconsistent_filter = true;
  const std::vector<ClaimResult> accepted = evaluate_claims(c, synthetic(c, 400, 20.0));
  for (std::size_t i = 2; i < 4; ++i) {
    BOOST_TEST(std::string(to_string(accepted[i].verdict)) == to_string(ok[i].verdict));
    BOOST_TEST(accepted[i].accept_inconsistent);
    BOOST_TEST(accepted[i].reason.find(ok[i].reason + "; filter inconsistent: NEES 20") == 0u,
               accepted[i].reason);
    BOOST_TEST(accepted[i].reason.find("accepted by /requirements/accept_inconsistent_filter") !=
                   std::string::npos,
               accepted[i].reason);
  }
}

// The band is two-sided: a filter far too pessimistic (NEES 1 of 9) is inconsistent too.
BOOST_AUTO_TEST_CASE(a_pessimistic_filter_is_inconsistent_too) {
  const Case c = claims_case();
  for (const ClaimResult& v : evaluate_claims(c, synthetic(c, 400, 1.0)))
    if (v.claim.phase == "fine") BOOST_TEST(std::string(to_string(v.verdict)) == "indeterminate");
}

// Each fine claim is judged with the NEES at its own evaluation epoch: inconsistent up to
// 20 s only, a claim by 15 s is indeterminate, one at the end of the run stands.
BOOST_AUTO_TEST_CASE(consistency_is_read_at_the_claims_epoch) {
  Case c = claims_case();
  Claim early = c.claims[2];
  early.id = "fl_early";
  early.by_time_s = 15.0;
  c.claims.push_back(early);
  std::vector<RunRow> rows = synthetic_rows(c, 400);
  set_early_nees(c, rows, 20.0, 30.0);
  const std::vector<ClaimResult> v = evaluate_claims(c, stats(c, rows));
  BOOST_REQUIRE(v.size() == 5u);
  BOOST_TEST(v[4].evaluated_at_s == 15.0);
  BOOST_TEST(v[4].consistency->nees_mean == 30.0);
  BOOST_TEST(std::string(to_string(v[4].verdict)) == "indeterminate");
  BOOST_TEST(v[2].consistency->nees_mean == 9.0);  // at 30 s
  BOOST_TEST(std::string(to_string(v[2].verdict)) == "fail");
}

// Failed runs beyond the allowance still rule: fail, whatever the filter.
BOOST_AUTO_TEST_CASE(failed_runs_rule_over_consistency) {
  Case c = claims_case();
  std::vector<RunRow> rows = synthetic_rows(c, 400, 20.0);
  fail(rows, 0);
  for (const ClaimResult& v : evaluate_claims(c, stats(c, rows))) {
    BOOST_TEST(std::string(to_string(v.verdict)) == "fail", v.claim.id);
    if (v.claim.phase == "fine") {
      BOOST_TEST(v.consistency->runs == 399);  // the failed run is not in the mean
      BOOST_TEST(v.reason.find("filter inconsistent") != std::string::npos, v.reason);
    }
  }
}

// Requirements without times: a 3600-s case judges its fine claims at 3600 s and its
// coarse claims on the final coarse solution at the window's end.
BOOST_AUTO_TEST_CASE(requirements_are_judged_at_the_end_of_each_phase) {
  json o = test::errors_off();
  o.erase("claims");
  o["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 3600.0}};
  o["requirements"] = {{"coarse", {{"level_arcsec", 100.0}}},
                       {"fine", {{"level_arcsec", 5.0}, {"azimuth_arcsec", 1.0}}}};
  const Case c = test::make_case(o);
  const McData d = synthetic(c, 20);
  const std::vector<ClaimResult> v = evaluate_claims(c, d);
  BOOST_REQUIRE(v.size() == 3u);
  BOOST_TEST(v[0].claim.id == "coarse_level");
  BOOST_TEST(v[0].evaluated_at_s == 10.0);
  // The final coarse solution (20" in every run), not the history (1"): 3 sigma 60".
  const double k = std::sqrt(20.0 / 19.0);
  BOOST_TEST(v[0].three_sigma_rad / u::arcsec == 60.0 * k, boost::test_tools::tolerance(1e-9));
  for (std::size_t i = 1; i < 3; ++i) {
    BOOST_TEST(v[i].evaluated_at_s == 3600.0);
    BOOST_TEST(v[i].consistency->at_s == 3600.0);
  }
  // beta = 10"/t: at 3600 s its 3 sigma is 30"/3600 k.
  BOOST_TEST(v[2].three_sigma_rad / u::arcsec == 30.0 / 3600.0 * k,
             boost::test_tools::tolerance(1e-12));
}

// A real Monte Carlo with a mistuned filter: P0 attitude of 0.1"/1" after a coarse
// alignment good to tens of arcsec at 80 deg N. The filter believes itself far better than
// it is (NEES in the thousands): the loose fine claim's pass is not a verdict, unless the
// case accepts the filter.
BOOST_AUTO_TEST_CASE(a_mistuned_filter_gives_indeterminate_fine_verdicts) {
  json o = {{"site", {{"latitude_deg", 80.0}}},
            {"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 40.0}}},
            {"fine",
             {{"P0",
               {{"level_sigma_arcsec", 0.1},
                {"azimuth_sigma_arcsec", 1.0},
                {"drift_sigma_deg_per_h", 0.01 / 3.0},
                {"acc_bias_sigma_ug", 50.0 / 3.0}}},
              {"Q", {{"gyro_noise_sigma_deg_per_h", 0.001}}},
              {"R", {{"sigma_ug", 0.1}}}}},
            {"requirements",
             {{"coarse", {{"azimuth_arcsec", 1e5}}}, {"fine", {{"azimuth_arcsec", 1e4}}}}}};
  McOptions opt;
  opt.runs = 10;
  opt.seed = 5;
  for (const bool accept : {false, true}) {
    o["requirements"]["accept_inconsistent_filter"] = accept;
    const Case c = test::make_case(o);
    const McData d = run_monte_carlo(c, opt);
    BOOST_REQUIRE(d.failed() == 0);
    const std::vector<ClaimResult> v = evaluate_claims(c, d);
    BOOST_REQUIRE(v.size() == 2u);
    BOOST_TEST(std::string(to_string(v[0].verdict)) == "pass");  // coarse: no filter
    const ClaimResult& f = v[1];
    BOOST_TEST(std::string(to_string(f.statistical_verdict)) == "pass");
    BOOST_REQUIRE(f.consistency.has_value());
    BOOST_TEST_MESSAGE("mistuned filter: NEES " << f.consistency->nees_mean << " band ["
                                                << f.consistency->band_lo << ", "
                                                << f.consistency->band_hi << "]");
    BOOST_TEST(f.consistency->nees_mean > 100.0 * f.consistency->band_hi);
    BOOST_TEST(f.consistency->runs == 10);
    BOOST_TEST(std::string(to_string(f.verdict)) == (accept ? "pass" : "indeterminate"));
    BOOST_TEST(f.reason.find("filter inconsistent: NEES ") != std::string::npos, f.reason);
  }
}
