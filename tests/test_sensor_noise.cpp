#define BOOST_TEST_MODULE sensor_noise
// Unit tests of src/sensor_noise.hpp and the noise and dispersion forms of the case file:
// the conversions against closed forms from the unit identities, the case keys against
// the conversions, and the truth model's noise against the density it was given
// (statistics with stated confidence).
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/test/unit_test.hpp>
#include <cmath>

#include "case.hpp"
#include "rotation.hpp"
#include "sensor_noise.hpp"
#include "support/cases.hpp"
#include "truth.hpp"
#include "units.hpp"

using namespace platalign;
using nlohmann::json;
namespace u = units;
namespace tt = boost::test_tools;

namespace {

Case with(const json& patch) {
  json d = test::all_error_terms_off("noise");
  d["claims"] = json::array();
  d.merge_patch(patch);
  return parse_case(d, "noise-test");
}

/// The message of the InputError `patch` raises, "" if it parses.
std::string error_of(const json& patch) {
  try {
    (void)with(patch);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

/// n s^2 / sigma^2 ~ chi2(n) for the mean square s^2 of n zero-mean normal values: is
/// `s2` consistent with `variance` at two-sided confidence 1 - alpha?
bool variance_consistent(double s2, double variance, int n, double alpha) {
  const boost::math::chi_squared chi(n);
  const double stat = n * s2 / variance;
  BOOST_TEST_MESSAGE("  sample variance / expected = " << s2 / variance << " over " << n
                                                       << " values");
  return stat >= boost::math::quantile(chi, alpha / 2) &&
         stat <= boost::math::quantile(chi, 1 - alpha / 2);
}

}  // namespace

// 1 deg/sqrt(h) = 60 (deg/h)/sqrt(Hz): an ARW of 0.002 deg/sqrt(h) is a density of
// 0.12 (deg/h)/sqrt(Hz); held over 0.1 s (bandwidth 10 Hz) it is 0.12 sqrt(10) deg/h.
BOOST_AUTO_TEST_CASE(unit_identities) {
  BOOST_TEST(u::deg_per_sqrt_h == u::deg_per_h_per_sqrt_hz * 60.0, tt::tolerance(1e-15));
  BOOST_TEST(u::deg_per_sqrt_h == u::deg / std::sqrt(u::hour), tt::tolerance(1e-15));
  const double arw = 0.002 * u::deg_per_sqrt_h;
  BOOST_TEST(noise::held_rate_sigma_from_arw(arw, 0.1) / u::deg_per_h == 0.12 * std::sqrt(10.0),
             tt::tolerance(1e-14));
  // 10 ug/sqrt(Hz) sampled every 0.1 s: 10 sqrt(10) ug per sample.
  BOOST_TEST(noise::sample_sigma_from_vrw(10.0 * u::micro_g_per_sqrt_hz, 0.1) / u::micro_g ==
                 10.0 * std::sqrt(10.0),
             tt::tolerance(1e-14));
}

// The two forms describe one noise: sigma in B is N sqrt(B); B = 1/T reproduces the held
// sigma exactly (the paper baseline: 10 Hz at 0.1 s, bit for bit).
BOOST_AUTO_TEST_CASE(forms_are_inverse) {
  const double T = 0.1, B = 40.0, sigma = 0.3 * u::deg_per_h;
  const double N = noise::arw_from_rate_sigma(sigma, B);
  BOOST_TEST(N == sigma / std::sqrt(B), tt::tolerance(1e-15));
  BOOST_TEST(
      noise::held_rate_sigma_from_rate_sigma(sigma, B, T) == noise::held_rate_sigma_from_arw(N, T),
      tt::tolerance(1e-14));
  BOOST_TEST(noise::arw_from_held_rate_sigma(noise::held_rate_sigma_from_arw(N, T), T) == N,
             tt::tolerance(1e-15));
  BOOST_TEST(noise::held_rate_sigma_from_rate_sigma(sigma, 10.0, 0.1) == sigma);  // exact
  const double sa = 0.5 * u::micro_g;
  BOOST_TEST(noise::sample_sigma_from_vrw(noise::vrw_from_sample_sigma(sa, 1.0 / T), T) == sa,
             tt::tolerance(1e-15));
}

// The case keys go through the conversions, and the report-side density is kept.
BOOST_AUTO_TEST_CASE(case_keys_of_both_forms) {
  const Case a =
      with({{"gyro", {{"noise", {{"enabled", true}, {"arw_deg_per_sqrt_h", 0.002}}}}},
            {"accelerometer", {{"noise", {{"enabled", true}, {"vrw_ug_per_sqrt_hz", 10.0}}}}}});
  BOOST_TEST((a.gyro.noise_form == NoiseForm::kDensity));
  BOOST_TEST(a.gyro.noise_sigma_rad_per_s / u::deg_per_h == 0.12 * std::sqrt(10.0),
             tt::tolerance(1e-14));
  BOOST_TEST(a.gyro.noise_arw / u::deg_per_sqrt_h == 0.002, tt::tolerance(1e-15));
  BOOST_TEST(a.accelerometer.noise_sigma_mps2 / u::micro_g == 10.0 * std::sqrt(10.0),
             tt::tolerance(1e-14));
  const Case b =
      with({{"timing", {{"torque_period_s", 0.01}, {"coarse_duration_s", 10.0}}},
            {"gyro",
             {{"noise", {{"enabled", true}, {"sigma_deg_per_h", 1.0}, {"bandwidth_hz", 400.0}}}}},
            {"accelerometer",
             {{"noise", {{"enabled", true}, {"sigma_ug", 2.0}, {"bandwidth_hz", 25.0}}}}}});
  // sigma / sqrt(B T) = 1 / sqrt(4) deg/h held per 0.01 s; ARW = 1/sqrt(400) (deg/h)/sqrt(Hz).
  BOOST_TEST(b.gyro.noise_sigma_rad_per_s / u::deg_per_h == 0.5, tt::tolerance(1e-14));
  BOOST_TEST(b.gyro.noise_arw / u::deg_per_h_per_sqrt_hz == 0.05, tt::tolerance(1e-14));
  BOOST_TEST(b.accelerometer.noise_sigma_mps2 / u::micro_g == 2.0, tt::tolerance(1e-15));
  BOOST_TEST(b.accelerometer.noise_vrw / u::micro_g_per_sqrt_hz == 0.4, tt::tolerance(1e-14));
}

// three_sigma is 3 sigma, bit for bit the 1-sigma it stands for (Table 1's 50 ug, 0.01 deg/h).
BOOST_AUTO_TEST_CASE(three_sigma_is_three_sigma) {
  const Case a =
      with({{"accelerometer", {{"bias_ug", {{"enabled", true}, {"three_sigma", 50.0}}}}},
            {"gyro", {{"drift_bias_deg_per_h", {{"enabled", true}, {"three_sigma", 0.01}}}}}});
  const Case b =
      with({{"accelerometer", {{"bias_ug", {{"enabled", true}, {"sigma", 16.666666666666668}}}}},
            {"gyro",
             {{"drift_bias_deg_per_h", {{"enabled", true}, {"sigma", 0.0033333333333333335}}}}}});
  BOOST_TEST(a.accelerometer.bias.sigma == b.accelerometer.bias.sigma);
  BOOST_TEST(a.gyro.drift_bias.sigma == b.gyro.drift_bias.sigma);
  BOOST_TEST(a.accelerometer.bias.given_as_three_sigma);
  BOOST_TEST(!b.accelerometer.bias.given_as_three_sigma);
  const Case v = with(
      {{"gyro",
        {{"torquer_scale_factor_ppm", {{"enabled", true}, {"three_sigma", {3.0, 6.0, 9.0}}}}}}});
  BOOST_TEST(v.gyro.torquer_scale_factor.sigma(2) / u::ppm == 3.0, tt::tolerance(1e-15));
}

// Exactly one form per object, and a sigma needs its bandwidth: bad input names the key.
BOOST_AUTO_TEST_CASE(one_form_exactly) {
  const std::string both =
      error_of({{"accelerometer", {{"bias_ug", {{"sigma", 1.0}, {"three_sigma", 3.0}}}}}});
  BOOST_TEST(both.find("/accelerometer/bias_ug/") != std::string::npos, both);
  BOOST_TEST(both.find("exactly one of") != std::string::npos, both);
  const std::string mixed =
      error_of({{"gyro", {{"noise", {{"arw_deg_per_sqrt_h", 0.01}, {"sigma_deg_per_h", 1.0}}}}}});
  BOOST_TEST(mixed.find("/gyro/noise/") != std::string::npos, mixed);
  const std::string no_bw = error_of({{"gyro", {{"noise", {{"sigma_deg_per_h", 1.0}}}}}});
  BOOST_TEST(no_bw.find("/gyro/noise/bandwidth_hz") != std::string::npos, no_bw);
  BOOST_TEST(no_bw.find("arw_deg_per_sqrt_h") != std::string::npos, no_bw);
  const std::string acc_bw = error_of({{"accelerometer", {{"noise", {{"sigma_ug", 1.0}}}}}});
  BOOST_TEST(acc_bw.find("/accelerometer/noise/bandwidth_hz") != std::string::npos, acc_bw);
  BOOST_TEST(error_of({{"gyro", {{"noise", {{"arw_deg_per_sqrt_h", -1.0}}}}}})
                 .find("/gyro/noise/arw_deg_per_sqrt_h") != std::string::npos);
  BOOST_TEST(error_of({{"gyro", {{"noise", {{"sigma_deg_per_h", 1.0}, {"bandwidth_hz", 0.0}}}}}})
                 .find("/gyro/noise/bandwidth_hz") != std::string::npos);
}

// The truth model integrates the held gyro noise into an angle random walk of the given
// ARW: on a still platform with every other term off, each axis of log(C0^T C(t)) over
// many runs has variance N^2 t. 400 runs x 3 axes, chi-square test at 99.9 % confidence.
BOOST_AUTO_TEST_CASE(truth_angle_random_walk_has_the_given_arw) {
  const double arw_deg_per_sqrt_h = 1.0;
  const Case c = with(
      {{"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 20.0}}},
       {"schedule", {{"fine", {{"preset", "static"}}}}},
       {"gyro", {{"noise", {{"enabled", true}, {"arw_deg_per_sqrt_h", arw_deg_per_sqrt_h}}}}}});
  const int runs = 400;
  double sum2 = 0.0;
  int n = 0;
  double t_end = 0.0;
  for (int r = 0; r < runs; ++r) {
    const Trajectory tr = simulate_truth(c, draw_run(c, 7, static_cast<std::uint64_t>(r)));
    const int K = tr.periods();
    t_end = tr.meas.timeline.t(K);
    // The still platform's p axes stay inertially fixed but for the noise: C_p_i(t) =
    // C_n_i(t) C_p_n(t).
    const Mat3 C0 = C_i_n(c.site, 0.0).transpose() * tr.truth.C_p_n[0];
    const Mat3 Ct = C_i_n(c.site, t_end).transpose() * tr.truth.C_p_n[static_cast<std::size_t>(K)];
    const Vec3 angle = log_so3(C0.transpose() * Ct);
    for (int k = 0; k < 3; ++k) sum2 += angle(k) * angle(k);
    n += 3;
  }
  const double N = arw_deg_per_sqrt_h * u::deg_per_sqrt_h;
  BOOST_TEST(variance_consistent(sum2 / n, N * N * t_end, n, 1e-3));
}

// The accelerometer's per-sample noise has the sigma a VRW gives: N / sqrt(T).
BOOST_AUTO_TEST_CASE(truth_sample_noise_has_the_given_vrw) {
  const double vrw = 20.0;  // ug/sqrt(Hz)
  const Case c =
      with({{"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 20.0}}},
            {"accelerometer", {{"noise", {{"enabled", true}, {"vrw_ug_per_sqrt_hz", vrw}}}}}});
  double sum2 = 0.0;
  int n = 0;
  for (int r = 0; r < 20; ++r) {
    const Trajectory tr = simulate_truth(c, draw_run(c, 3, static_cast<std::uint64_t>(r)));
    for (int k = 1; k <= tr.periods(); ++k) {
      const Vec3 e = tr.meas.f_meas_p[static_cast<std::size_t>(k - 1)] -
                     tr.truth.f_true_p[static_cast<std::size_t>(k - 1)];
      sum2 += e.squaredNorm();
      n += 3;
    }
  }
  const double sigma = vrw * u::micro_g / std::sqrt(c.timing.torque_period_s);
  BOOST_TEST(variance_consistent(sum2 / n, sigma * sigma, n, 1e-3));
}
