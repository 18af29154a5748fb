#define BOOST_TEST_MODULE predictions
// Unit tests of src/predictions.hpp: the static-base limits against their closed forms.
#include <boost/test/unit_test.hpp>
#include <cmath>

#include "predictions.hpp"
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
  BOOST_TEST(p.azimuth_two_epoch_rad == std::hypot(noise, p.azimuth_drift_floor_rad),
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
