#define BOOST_TEST_MODULE claims
// Unit tests of src/claims.hpp on hand-made Monte Carlo data whose statistics are known
// in closed form: envelopes, the coarse window-end substitution, verdicts, time to bound.
#include <boost/test/unit_test.hpp>
#include <cmath>

#include "claims.hpp"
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
/// end (coarse_abg) alpha 20".
McData synthetic(const Case& c, int runs) {
  const Timeline tl = c.timeline();
  McData d;
  d.runs = runs;
  d.fine_t_s = tl.fine_epoch_times();
  d.coarse_t_s = tl.coarse_history_times();
  d.fine_epochs = static_cast<int>(d.fine_t_s.size());
  d.coarse_epochs = static_cast<int>(d.coarse_t_s.size());
  d.ok.assign(runs, 1);
  d.failure.assign(runs, "");
  d.fine_series.assign(static_cast<std::size_t>(runs) * d.fine_epochs * FineSeries::kWidth, 0.0f);
  d.coarse_series.assign(static_cast<std::size_t>(runs) * d.coarse_epochs * 3, 0.0f);
  d.fine_final.assign(static_cast<std::size_t>(runs) * FineSeries::kWidth, 0.0);
  d.coarse_abg.assign(runs, Vec3::Zero());
  for (int r = 0; r < runs; ++r) {
    const double s = r % 2 ? -1.0 : 1.0;
    for (int e = 0; e < d.fine_epochs; ++e) {
      float* row =
          &d.fine_series[(static_cast<std::size_t>(r) * d.fine_epochs + e) * FineSeries::kWidth];
      row[FineSeries::kAbg + 0] = static_cast<float>(s * 2.0 * u::arcsec);
      row[FineSeries::kAbg + 1] = static_cast<float>(s * 10.0 / d.fine_t_s[e] * u::arcsec);
      row[FineSeries::kAbg + 2] = static_cast<float>(s * 1.0 * u::arcsec);
    }
    for (int j = 0; j < d.coarse_epochs; ++j) {
      float* row = &d.coarse_series[(static_cast<std::size_t>(r) * d.coarse_epochs + j) * 3];
      row[0] = static_cast<float>(s * u::arcsec);
      row[1] = static_cast<float>(s * 100.0 * u::arcsec);
    }
    d.coarse_abg[r] = Vec3(s * 20.0 * u::arcsec, 0.0, 0.0);
  }
  return d;
}

}  // namespace

BOOST_AUTO_TEST_CASE(envelopes_have_the_closed_form_sigma) {
  const Case c = claims_case();
  const int n = 400;
  const McData d = synthetic(c, n);
  const PhaseEnvelopes f = fine_envelopes(d);
  const double k = std::sqrt(static_cast<double>(n) / (n - 1));
  BOOST_TEST(f.alpha.stats.back().three_sigma / u::arcsec == 6.0 * k,
             boost::test_tools::tolerance(1e-6));
  BOOST_TEST(f.gamma.stats.front().three_sigma / u::arcsec == 3.0 * k,
             boost::test_tools::tolerance(1e-6));
  BOOST_TEST(f.beta.stats.back().mean == 0.0);
  const PhaseEnvelopes co = coarse_envelopes(d);
  BOOST_TEST(co.beta.stats.size() == 20u);
  BOOST_TEST(co.beta.stats[3].three_sigma / u::arcsec == 300.0 * k,
             boost::test_tools::tolerance(1e-6));
  // A failed run is left out of the coarse envelope.
  McData g = d;
  g.ok[0] = 0;
  BOOST_TEST(coarse_envelopes(g).alpha.stats[0].n == n - 1);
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
  McData d = synthetic(c, 400);
  for (int r = 0; r < 10; ++r) {  // five + and five - runs: the survivors' sigma is unchanged
    d.ok[r] = 0;
    d.failure[r] = "fine filter diverged: test";
    for (int e = 0; e < d.fine_epochs; ++e)
      for (int k = 0; k < FineSeries::kWidth; ++k)
        d.fine_series[(static_cast<std::size_t>(r) * d.fine_epochs + e) * FineSeries::kWidth + k] =
            NAN;
    d.coarse_abg[r] = Vec3::Constant(std::nan(""));
  }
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
