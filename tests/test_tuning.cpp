#define BOOST_TEST_MODULE tuning
// Unit tests of src/tuning.hpp: the filter tuning derived from the case's own sensors
// ("from_sensors", the default) against the closed forms it is made of, the warnings on
// explicit values, and the consistency (NEES in its band) it buys on site/grade cases
// that nobody tuned by hand.
#include <algorithm>
#include <boost/test/unit_test.hpp>
#include <cmath>

#include "case.hpp"
#include "montecarlo.hpp"
#include "predictions.hpp"
#include "stats.hpp"
#include "support/cases.hpp"
#include "tuning.hpp"
#include "units.hpp"

using namespace platalign;
using nlohmann::json;
namespace u = units;
namespace tt = boost::test_tools;

namespace {

/// A case at `lat` with the library defaults (no test tuning) and `patch`.
Case at_site(double lat, const json& patch = json::object()) {
  json d = {{"name", "tuning"}, {"site", {{"latitude_deg", lat}, {"longitude_deg", 10.0}}}};
  d.merge_patch(patch);
  return parse_case(d, "tuning-test");
}

const TuningEntry& entry(const Case& c, const std::string& key) {
  for (const TuningEntry& e : c.tuning)
    if (e.key == key) return e;
  BOOST_FAIL("no tuning entry " << key);
  return c.tuning.front();
}

std::string error_of(double lat, const json& patch) {
  try {
    (void)at_site(lat, patch);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// The defaults (Table 1 sensors) derive P0 from the biases, Q and R from the noise, the
// attitude P0 from the coarse solver's prediction; none of it is a warning.
BOOST_AUTO_TEST_CASE(from_sensors_is_the_sensor_model) {
  const Case c = at_site(45.0);
  const CoarsePredictions p = predict_coarse(c);
  BOOST_TEST(c.fine.P0_level_sigma_rad == p.level_sigma_rad);
  BOOST_TEST(c.fine.P0_azimuth_sigma_rad == p.azimuth_sigma_rad);
  // The optimal solver at 45 deg: level = bias floor (50 ug 3 sigma / g) and the noise of
  // 100 samples, azimuth = drift floor (0.01 deg/h 3 sigma / (Omega cos L)) and the fit's noise.
  const double g = c.gravity.magnitude(c.site);
  // The gyro noise's random walk (N = 0.001 deg/h sqrt(0.1 s)) tilts the platform by
  // N sqrt(L / 3) against the window's mean over L = 10 s.
  const double N = 0.001 * u::deg_per_h * std::sqrt(0.1);
  const double level_3s =
      std::hypot(50.0 * u::micro_g / g,
                 std::hypot(3.0 * 0.1 * u::micro_g / (g * 10.0), 3.0 * N * std::sqrt(10.0 / 3.0)));
  BOOST_TEST(c.fine.P0_level_sigma_rad == level_3s / 3.0, tt::tolerance(1e-12));
  const double drift_3s = 0.01 * u::deg_per_h / (kOmegaIe * std::cos(45.0 * u::deg));
  BOOST_TEST(c.fine.P0_azimuth_sigma_rad >= drift_3s / 3.0);
  BOOST_TEST(
      c.fine.P0_azimuth_sigma_rad ==
          std::hypot(std::hypot(drift_3s, p.azimuth_optimal_noise_rad), p.azimuth_arw_optimal_rad) /
              3.0,
      tt::tolerance(1e-12));
  for (int i = 0; i < 3; ++i) {
    BOOST_TEST(c.fine.P0_drift_sigma_rad_per_s(i) / u::deg_per_h == 0.01 / 3.0,
               tt::tolerance(1e-14));
    BOOST_TEST(c.fine.P0_acc_bias_sigma_mps2(i) / u::micro_g == 50.0 / 3.0, tt::tolerance(1e-14));
  }
  BOOST_TEST(c.fine.Q_gyro_noise_sigma_rad_per_s == c.gyro.noise_sigma_rad_per_s);
  BOOST_TEST(c.fine.Q_drift_rw_psd == 0.0);
  BOOST_TEST(c.fine.Q_acc_bias_rw_psd == 0.0);
  BOOST_TEST(c.fine.R_sigma_mps2 == c.accelerometer.noise_sigma_mps2);
  BOOST_TEST(c.tuning.size() == 12u);  // 2 + 3 + 3 + 3 + 1
  for (const TuningEntry& e : c.tuning) {
    BOOST_TEST(e.from_sensors, e.key);
    BOOST_TEST(e.warning.empty(), e.key);
  }
  BOOST_TEST(tuning_warnings(c).empty());
}

// The two-epoch (paper) solver's azimuth prediction is the drift floor and the two-sample
// noise in quadrature; its level noise counts two samples.
BOOST_AUTO_TEST_CASE(attitude_P0_follows_the_solver) {
  const Case c = at_site(60.0, {{"coarse", {{"solver", "paper"}}}});
  const CoarsePredictions p = predict_coarse(c);
  BOOST_TEST(c.fine.P0_azimuth_sigma_rad ==
                 std::hypot(p.azimuth_two_epoch_rad, p.azimuth_arw_two_epoch_rad) / 3.0,
             tt::tolerance(1e-14));
  const double g = c.gravity.magnitude(c.site);
  const double N = 0.001 * u::deg_per_h * std::sqrt(0.1);
  BOOST_TEST(p.level_noise_rad == std::hypot(3.0 * 0.1 * u::micro_g / (g * std::sqrt(2.0)),
                                             3.0 * N * std::sqrt(10.0 / 3.0)),
             tt::tolerance(1e-12));
  // The site enters through cos L: 60 deg doubles the equator's drift floor.
  const Case e = at_site(0.0, {{"coarse", {{"solver", "paper"}}}});
  BOOST_TEST(
      predict_coarse(c).azimuth_drift_floor_rad / predict_coarse(e).azimuth_drift_floor_rad == 2.0,
      tt::tolerance(1e-12));
}

// A mean counts like a dispersion (rms over runs): mean 30, sigma 40 -> 50.
BOOST_AUTO_TEST_CASE(a_mean_counts_in_P0) {
  const Case c =
      at_site(30.0, {{"accelerometer", {{"bias_ug", {{"mean", 30.0}, {"sigma", 40.0}}}}}});
  BOOST_TEST(c.fine.P0_acc_bias_sigma_mps2(1) / u::micro_g == 50.0, tt::tolerance(1e-14));
}

// Explicit values stay; beyond the factor either way, or zero against non-zero, they are
// warnings that name the key; inside it they are not.
BOOST_AUTO_TEST_CASE(explicit_values_are_compared) {
  const Case c = at_site(60.0, {{"fine",
                                 {{"P0",
                                   {{"level_sigma_arcsec", 10.0},
                                    {"azimuth_sigma_arcsec", 100.0},
                                    {"drift_sigma_deg_per_h", 0.004},
                                    {"acc_bias_sigma_ug", 100.0}}},
                                  {"Q", {{"drift_rw_psd_deg2_per_h2_per_s", 1e-6}}},
                                  {"R", {{"sigma_ug", 0.0999}}}}}});
  const CoarsePredictions p = predict_coarse(c);
  BOOST_TEST(c.fine.P0_level_sigma_rad == 10.0 * u::arcsec);
  BOOST_TEST(c.fine.P0_acc_bias_sigma_mps2(2) == 100.0 * u::micro_g);
  const TuningEntry& az = entry(c, "/fine/P0/azimuth_sigma_arcsec");
  BOOST_TEST(!az.from_sensors);
  BOOST_TEST(az.truth_model == p.azimuth_sigma_rad / u::arcsec, tt::tolerance(1e-12));
  // 100" against about 180" 1-sigma at 60 deg: inside a factor 2, no warning.
  BOOST_TEST(az.truth_model / 100.0 < kTuningWarningFactor);
  BOOST_TEST(az.warning.empty(), az.warning);
  BOOST_TEST(entry(c, "/fine/P0/drift_sigma_deg_per_h/0").warning.empty());
  const std::string& bias = entry(c, "/fine/P0/acc_bias_sigma_ug/1").warning;
  BOOST_TEST(bias.find("/fine/P0/acc_bias_sigma_ug/1") != std::string::npos, bias);
  BOOST_TEST(bias.find("pessimistic") != std::string::npos, bias);
  const std::string& rw = entry(c, "/fine/Q/drift_rw_psd_deg2_per_h2_per_s").warning;
  BOOST_TEST(rw.find("has none") != std::string::npos, rw);
  BOOST_TEST(entry(c, "/fine/R/sigma_ug").warning.empty());
  const Case z = at_site(60.0, {{"fine", {{"Q", {{"gyro_noise_sigma_deg_per_h", 0.0}}}}}});
  BOOST_TEST(entry(z, "/fine/Q/gyro_noise_sigma_deg_per_h").warning.find("over-confident") !=
             std::string::npos);
  const Case lo = at_site(60.0, {{"fine", {{"P0", {{"level_sigma_arcsec", 1.0}}}}}});
  BOOST_TEST(entry(lo, "/fine/P0/level_sigma_arcsec").warning.find("over-confident") !=
             std::string::npos);
  BOOST_TEST(tuning_warnings(lo).size() == 1u);
}

// "P0": "from_sensors" sets every member; one number broadcasts over a vector.
BOOST_AUTO_TEST_CASE(shorthands) {
  const Case c = at_site(20.0, {{"fine", {{"P0", {{"drift_sigma_deg_per_h", 0.02}}}}}});
  for (int i = 0; i < 3; ++i) BOOST_TEST(c.fine.P0_drift_sigma_rad_per_s(i) == 0.02 * u::deg_per_h);
  BOOST_TEST(entry(c, "/fine/P0/level_sigma_arcsec").from_sensors);
  json back = {{"fine", {{"P0", "from_sensors"}}}};
  const Case d = at_site(20.0, back);
  BOOST_TEST(entry(d, "/fine/P0/drift_sigma_deg_per_h/2").from_sensors);
}

// Unusable or malformed tuning is bad input naming the key.
BOOST_AUTO_TEST_CASE(bad_tuning_names_the_key) {
  const std::string r = error_of(30.0, {{"accelerometer", {{"noise", {{"enabled", false}}}}}});
  BOOST_TEST(r.find("/fine/R/sigma_ug") != std::string::npos, r);
  BOOST_TEST(r.find("from_sensors") != std::string::npos, r);
  const std::string s = error_of(30.0, {{"fine", {{"R", {{"sigma_ug", "from_sensor"}}}}}});
  BOOST_TEST(s.find("/fine/R/sigma_ug") != std::string::npos, s);
  const std::string v =
      error_of(30.0, {{"fine", {{"P0", {{"drift_sigma_deg_per_h", {1.0, 2.0}}}}}}});
  BOOST_TEST(v.find("/fine/P0/drift_sigma_deg_per_h") != std::string::npos, v);
  // A tactical drift (1 deg/h) leaves a coarse azimuth of degrees: beyond the filter's
  // small-angle range, said with the derived value.
  const std::string tac = error_of(30.0, {{"grade", "tactical"}});
  BOOST_TEST(tac.find("/fine/P0/azimuth_sigma_arcsec") != std::string::npos, tac);
  BOOST_TEST(tac.find("small-angle") != std::string::npos, tac);
  const std::string neg = error_of(30.0, {{"fine", {{"P0", {{"azimuth_sigma_arcsec", -1.0}}}}}});
  BOOST_TEST(neg.find("/fine/P0/azimuth_sigma_arcsec") != std::string::npos, neg);
}

// A truth-model term the filter's state does not model is said, by key.
BOOST_AUTO_TEST_CASE(unmodelled_terms_are_said) {
  const Case c = at_site(
      30.0, {{"gyro", {{"torquer_scale_factor_ppm", {{"enabled", true}, {"sigma", 10.0}}}}}});
  const std::vector<std::string> w = tuning_warnings(c);
  BOOST_TEST_REQUIRE(w.size() == 1u);
  BOOST_TEST(w[0].find("/gyro/torquer_scale_factor_ppm") != std::string::npos, w[0]);
}

// Consistency without hand tuning: three site/grade cases shipped in cases/ (the paper's
// sensors at 60 deg N, a navigation grade at 30 and 60 deg N), each with the default
// from_sensors tuning, give a final-epoch NEES inside its 95 % band (chi-square of
// runs x 9 degrees of freedom, src/stats.hpp), with no failed run. 500 runs each.
BOOST_AUTO_TEST_CASE(from_sensors_is_consistent_on_site_grade_cases) {
  for (const char* name : {"paper_sensors_60N", "navigation_30N", "navigation_60N"}) {
    const Case c = load_case(std::string(PLATALIGN_SOURCE_DIR) + "/cases/" + name + ".json");
    for (const TuningEntry& e : c.tuning) BOOST_TEST(e.from_sensors, name << " " << e.key);
    McOptions opt;
    opt.runs = 500;
    opt.seed = c.monte_carlo.seed;
    const McData d = run_monte_carlo(c, opt);
    BOOST_TEST(d.failed() == 0, name);
    const Summary& s = d.final_fine(FineSeries::kNees);
    double lo = 0.0, hi = 0.0;
    chi2_mean_band95(kStates, s.n, &lo, &hi);
    BOOST_TEST_MESSAGE(name << ": final NEES " << s.mean << " in [" << lo << ", " << hi << "]");
    BOOST_TEST(s.mean >= lo, name << ": NEES " << s.mean << " below " << lo);
    BOOST_TEST(s.mean <= hi, name << ": NEES " << s.mean << " above " << hi);
  }
}

// The augmented filter's first-order model (docs/algorithm.md §11) is said to be stretched
// when a block's |mean| + 3 sigma turns the uncompensated frame by more than 2" per filter
// period: not for the shipped case (1.6"), for a 100 ppm torquer scale mean (2.8"); an
// estimated term that is off in the truth is said too.
BOOST_AUTO_TEST_CASE(augmented_blocks_beyond_the_first_order_model_are_said) {
  const std::string path =
      std::string(PLATALIGN_SOURCE_DIR) + "/cases/full_error_model_augmented.json";
  const auto count = [](const std::vector<std::string>& w, const std::string& what) {
    return std::count_if(w.begin(), w.end(),
                         [&](const std::string& s) { return s.find(what) != std::string::npos; });
  };
  const Case shipped = load_case(path);
  BOOST_TEST(count(tuning_warnings(shipped), "first-order model") == 0);
  BOOST_TEST(count(tuning_warnings(shipped), "not in the filter's state") == 0);
  json doc = load_json_file(path, "case").doc();
  doc["gyro"]["torquer_scale_factor_ppm"]["mean"] = 100.0;
  doc["accelerometer"]["asymmetry_ppm"]["enabled"] = false;
  const Case big = parse_case(doc, "big.json");
  const std::vector<std::string> w = tuning_warnings(big);
  BOOST_TEST(
      count(w,
            "/gyro/torquer_scale_factor_ppm: |mean| + 3 sigma turns the computed frame by 2.81") ==
      1);
  BOOST_TEST(count(w, "/accelerometer/asymmetry_ppm is off in the truth model and estimated") == 1);
}
