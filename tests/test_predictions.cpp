#define BOOST_TEST_MODULE predictions
// Unit tests of src/predictions.hpp: the static-base limits against their closed forms.
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/test/unit_test.hpp>
#include <cmath>

#include "montecarlo.hpp"
#include "predictions.hpp"
#include "stats.hpp"
#include "support/cases.hpp"
#include "units.hpp"

using namespace platalign;
namespace u = units;

// The defaults (Table 1: bias 50 ug 3 sigma, drift 0.01 deg/h 3 sigma, noise 0.1 ug) at
// Changsha: level floor 3 sigma_a / g, azimuth floor 3 sigma_eps / (Omega cos L), and the
// two-epoch noise term 3 sqrt(2) sigma_n / (g Omega cos L dt) with dt = 10 s - 0.1 s.
BOOST_AUTO_TEST_CASE(closed_forms_at_the_default_sensors) {
  const Case c = test::make_case(nlohmann::json::object());
  const CoarsePredictions p = predict_coarse(c);
  const double g = c.gravity.magnitude(c.site);
  const double L = 28.2 * u::deg;
  BOOST_TEST(p.level_bias_floor_rad == 50.0 * u::micro_g / g, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(p.level_bias_floor_rad / u::arcsec > 10.0);  // the finding: above the 10" claim
  BOOST_TEST(p.azimuth_drift_floor_rad == 0.01 * u::deg_per_h / (kOmegaIe * std::cos(L)),
             boost::test_tools::tolerance(1e-12));
  const double noise = 3.0 * std::sqrt(2.0) * 0.1 * u::micro_g / (g * kOmegaIe * std::cos(L) * 9.9);
  BOOST_TEST(p.azimuth_two_epoch_noise_rad == noise, boost::test_tools::tolerance(1e-12));
  // The gyro noise (0.001 deg/h held over 0.1 s: N = 0.001 deg/h sqrt(0.1 s)) read as a
  // drift over the 9.9 s between the epochs.
  const double arw =
      3.0 * 0.001 * u::deg_per_h * std::sqrt(0.1) / (kOmegaIe * std::cos(L) * std::sqrt(9.9));
  BOOST_TEST(p.azimuth_arw_two_epoch_rad == arw, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(p.azimuth_two_epoch_rad == std::hypot(noise, p.azimuth_drift_floor_rad),
             boost::test_tools::tolerance(1e-12));
  // The chosen (default: optimal) solver's full 1-sigma, the attitude P0 of from_sensors,
  // adds its walk term to its budget.
  BOOST_TEST(c.coarse.solver == "optimal");
  BOOST_TEST(
      3.0 * p.azimuth_sigma_rad == std::hypot(p.azimuth_optimal_rad, p.azimuth_arw_optimal_rad),
      boost::test_tools::tolerance(1e-12));
}

// Terms switched off predict zero; explicit epochs set dt.
BOOST_AUTO_TEST_CASE(disabled_terms_and_epochs) {
  nlohmann::json o = test::errors_off();
  o["coarse"] = {{"epoch_a_s", 2.0}, {"epoch_b_s", 7.0}};
  const Case c = test::make_case(o);
  const CoarsePredictions p = predict_coarse(c);
  BOOST_TEST(p.level_bias_floor_rad == 0.0);
  BOOST_TEST(p.azimuth_drift_floor_rad == 0.0);
  BOOST_TEST(p.azimuth_two_epoch_noise_rad == 0.0);
  nlohmann::json n = o;
  n["accelerometer"]["noise"] = {{"enabled", true}, {"sigma_ug", 1.0}, {"bandwidth_hz", 10.0}};
  const Case cn = test::make_case(n);
  const double g = cn.gravity.magnitude(cn.site);
  BOOST_TEST(predict_coarse(cn).azimuth_two_epoch_noise_rad ==
                 3.0 * std::sqrt(2.0) * u::micro_g / (g * kOmegaIe * std::cos(28.2 * u::deg) * 5.0),
             boost::test_tools::tolerance(1e-12));
}

namespace {

/// Is the sample variance of beta (the coarse azimuth at the window end) over the runs
/// of `c` consistent with the predicted 3-sigma `three_sigma_rad`? Chi-square with n - 1
/// degrees of freedom, two-sided at 99.9 % confidence.
bool azimuth_matches(const Case& c, double three_sigma_rad, int runs) {
  McOptions opt;
  opt.runs = runs;
  opt.seed = 5;
  const McData d = run_monte_carlo(c, opt);
  const Summary& s = d.coarse_final(1);
  const double expected = three_sigma_rad / 3.0;
  const boost::math::chi_squared chi(s.n - 1);
  const double stat = (s.n - 1) * s.std * s.std / (expected * expected);
  BOOST_TEST_MESSAGE("  measured 1-sigma " << s.std / u::arcsec << "\", predicted "
                                           << expected / u::arcsec << "\" over " << s.n << " runs");
  return s.n == runs && stat >= boost::math::quantile(chi, 5e-4) &&
         stat <= boost::math::quantile(chi, 1.0 - 5e-4);
}

/// Every error off but `patch`, a 10 s still window and a 1 s fine phase.
Case coarse_only(const nlohmann::json& patch) {
  nlohmann::json d = test::all_error_terms_off("coarse");
  d["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 11.0}};
  d["claims"] = nlohmann::json::array();
  d["schedule"] = {{"coarse", {{"preset", "static"}}}, {"fine", {{"preset", "static"}}}};
  d.merge_patch(patch);
  return parse_case(d, "coarse-only");
}

}  // namespace

// The optimal fit's azimuth noise: the least-squares slope across the arc over all its
// samples (1 ug per sample, every other term off), against 400 runs.
BOOST_AUTO_TEST_CASE(optimal_noise_term_against_monte_carlo) {
  const Case c =
      coarse_only({{"accelerometer",
                    {{"noise", {{"enabled", true}, {"sigma_ug", 1.0}, {"bandwidth_hz", 10.0}}}}}});
  const CoarsePredictions p = predict_coarse(c);
  BOOST_TEST(p.azimuth_optimal_noise_rad > 0.0);
  BOOST_TEST(azimuth_matches(c, 3.0 * p.azimuth_sigma_rad, 400));
}

// The gyro's angle random walk read as a drift: the least-squares slope of the walk
// (optimal) and the mean rate between the epochs (TRIAD), every other term off.
BOOST_AUTO_TEST_CASE(arw_terms_against_monte_carlo) {
  const nlohmann::json arw = {
      {"gyro", {{"noise", {{"enabled", true}, {"arw_deg_per_sqrt_h", 0.01}}}}}};
  const Case c = coarse_only(arw);
  const CoarsePredictions p = predict_coarse(c);
  // Continuous limit of the walk's slope: 3 N sqrt(6 / (5 L)) / (Omega cos L).
  const double N = 0.01 * u::deg_per_sqrt_h, earth = kOmegaIe * std::cos(28.2 * u::deg);
  BOOST_TEST(p.azimuth_arw_optimal_rad == 3.0 * N * std::sqrt(6.0 / (5.0 * 10.0)) / earth,
             boost::test_tools::tolerance(0.02));
  BOOST_TEST(azimuth_matches(c, 3.0 * p.azimuth_sigma_rad, 400));
  nlohmann::json triad = arw;
  triad["coarse"] = {{"solver", "triad"}};
  const Case t = coarse_only(triad);
  const CoarsePredictions pt = predict_coarse(t);
  BOOST_TEST(pt.azimuth_arw_two_epoch_rad == 3.0 * N / (earth * std::sqrt(9.9)),
             boost::test_tools::tolerance(1e-12));
  BOOST_TEST(azimuth_matches(t, 3.0 * pt.azimuth_sigma_rad, 400));
}
