// Unit tests of src/sensors.hpp: Eq 8-9 accelerometer and Eq 16-17 gyro error models.
#define BOOST_TEST_MODULE sensors
#include <boost/test/unit_test.hpp>
#include <cmath>

#include "case.hpp"
#include "rng.hpp"
#include "sensors.hpp"
#include "support/cases.hpp"
#include "units.hpp"

using namespace platalign;
using nlohmann::json;

namespace {

constexpr double kEps = 2.220446049250313e-16;

/// Case with every sensor error and noise switched off, then `patch` merged in.
Case make_case(const json& patch) {
  json d = test::all_error_terms_off("s");
  d.merge_patch(patch);
  return parse_case(d, "sensors-test");
}

SensorErrors draw(const Case& c, std::uint64_t seed = 9, std::uint64_t run = 0) {
  Rng rng(seed, run, NoiseSource::kSensorErrors);
  return draw_sensor_errors(c, rng);
}

// A few specific forces: gravity-sized, mixed signs, and zero.
const Vec3 kForces[] = {Vec3(0.3, 9.79, -0.2), Vec3(-5.0, -6.0, 5.5), Vec3(9.8, 0.0, 0.0),
                        Vec3(-1e-3, 2e-3, -9.7), Vec3::Zero()};

json on(const json& mean, const json& sigma = 0) {
  return {{"enabled", true}, {"mean", mean}, {"sigma", sigma}};
}

}  // namespace

BOOST_AUTO_TEST_CASE(all_off_is_ideal) {
  const SensorErrors e = draw(make_case(json::object()));
  for (const Vec3& f : kForces) {
    BOOST_TEST((accelerometer_output(e, f) - f).norm() == 0.0);
    BOOST_TEST(drift_f_dependent(e, f).norm() == 0.0);
  }
  BOOST_TEST(!e.has_f_dependent_drift());
  BOOST_TEST(e.sigma_a_mps2 == 0.0);
  BOOST_TEST(e.sigma_g_rad_per_s == 0.0);
  BOOST_TEST((e.torquer_matrix() - Mat3::Identity()).norm() == 0.0);
  BOOST_TEST(e.k_g0.norm() == 0.0);
}

BOOST_AUTO_TEST_CASE(bias_only) {
  const Case c = make_case({{"accelerometer", {{"bias_ug", on(json::array({10.0, 0.0, 0.0}))}}}});
  const SensorErrors e = draw(c);
  const Vec3 bias(10.0 * units::micro_g, 0.0, 0.0);
  BOOST_TEST((e.K_a0 - bias).norm() == 0.0);  // sigma 0: the mean exactly
  for (const Vec3& f : kForces) {
    // out = fl(bias + f): one rounding of the sum, so out - f differs from the bias by at
    // most 1 ulp of |f| (the subtraction is exact by Sterbenz): 1e-15 relative to |f|.
    const Vec3 d = accelerometer_output(e, f) - f;
    BOOST_TEST((d - bias).norm() <= 1e-15 * f.norm(), "f=" << f.transpose());
  }
  BOOST_TEST((accelerometer_output(e, Vec3::Zero()) - bias).norm() == 0.0);
}

BOOST_AUTO_TEST_CASE(scale_factor_only) {
  const Case c = make_case(
      {{"accelerometer", {{"scale_factor_ppm", on(json::array({100.0, -250.0, 30.0}))}}}});
  const SensorErrors e = draw(c);
  const Vec3 k(100e-6, -250e-6, 30e-6);
  BOOST_TEST((e.K_a1 - k).norm() <= 1e-15 * k.norm());  // ppm conversion: one multiply
  for (const Vec3& f : kForces) {
    const Vec3 expect = (Vec3::Ones() + k).cwiseProduct(f);
    // Two roundings per component of (f + k f) vs (1+k) f: a few eps of |f|.
    BOOST_TEST((accelerometer_output(e, f) - expect).norm() <= 4 * kEps * f.norm());
  }
}

BOOST_AUTO_TEST_CASE(asymmetry_only) {
  const Case c =
      make_case({{"accelerometer", {{"asymmetry_ppm", on(json::array({50.0, 60.0, -70.0}))}}}});
  const SensorErrors e = draw(c);
  const Vec3 k(50e-6, 60e-6, -70e-6);
  for (const Vec3& f : kForces) {
    const Vec3 expect = f + k.cwiseProduct(f.cwiseAbs());  // f + k |f|, sign-independent shift
    BOOST_TEST((accelerometer_output(e, f) - expect).norm() <= 4 * kEps * f.norm());
  }
  // The asymmetry term is even in f: out(f) + out(-f) = 2 k |f|.
  const Vec3 f = kForces[1];
  BOOST_TEST(
      (accelerometer_output(e, f) + accelerometer_output(e, -f) - 2 * k.cwiseProduct(f.cwiseAbs()))
          .norm() <= 8 * kEps * f.norm());
}

BOOST_AUTO_TEST_CASE(misalignment_layout) {
  // (xy, xz, yx, yz, zx, zy) in arcsec.
  const Case c = make_case(
      {{"accelerometer", {{"misalignment_arcsec", on(json::array({1, 2, 3, 4, 5, 6}))}}}});
  const SensorErrors e = draw(c);
  const double as = units::pi / 180.0 / 3600.0;
  Mat3 expect;
  expect << 1.0, 1 * as, 2 * as,  //
      3 * as, 1.0, 4 * as,        //
      5 * as, 6 * as, 1.0;
  BOOST_TEST((e.C_p_sa - expect).cwiseAbs().maxCoeff() <= 1e-15 * as * 6);
  Eigen::Matrix<double, 6, 1> m;
  m << 1, 2, 3, 4, 5, 6;
  Mat3 M;
  M << 1, 1, 2, 3, 1, 4, 5, 6, 1;
  BOOST_TEST((installation_matrix(m) - M).norm() == 0.0);
  for (const Vec3& f : kForces)
    BOOST_TEST((accelerometer_output(e, f) - expect * f).norm() <= 4 * kEps * f.norm());
  // The gyro torquer misalignment uses the same layout.
  const Case cg =
      make_case({{"gyro", {{"torquer_misalignment_arcsec", on(json::array({1, 2, 3, 4, 5, 6}))}}}});
  BOOST_TEST((draw(cg).C_sg_p - expect).cwiseAbs().maxCoeff() <= 1e-15 * as * 6);
  BOOST_TEST((draw(cg).torquer_matrix() - expect).cwiseAbs().maxCoeff() <= 1e-15 * as * 6);
}

BOOST_AUTO_TEST_CASE(torquer_scale_factor) {
  const Case c =
      make_case({{"gyro", {{"torquer_scale_factor_ppm", on(json::array({0, 100, 0}))}}}});
  const SensorErrors e = draw(c);
  Mat3 expect = Mat3::Identity();
  expect(1, 1) = 1.0 + 100e-6;
  BOOST_TEST((e.torquer_matrix() - expect).norm() <= 2 * kEps);
}

BOOST_AUTO_TEST_CASE(g_sensitive_and_cross_drift) {
  // K_g1 row-major: gyro axis i, specific-force axis j at index 3 i + j.
  const json kg1 = json::array({1, 2, 3, 4, 5, 6, 7, 8, 9});
  const Case c1 = make_case({{"gyro", {{"g_sensitive_deg_per_h_per_g", on(kg1)}}}});
  const SensorErrors e1 = draw(c1);
  const double u1 = units::pi / 180.0 / 3600.0 / 9.80665;
  Mat3 K;
  K << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  K *= u1;
  BOOST_TEST((e1.K_g1 - K).cwiseAbs().maxCoeff() <= 1e-15 * K.cwiseAbs().maxCoeff());
  BOOST_TEST(e1.has_f_dependent_drift());
  for (const Vec3& f : kForces) {
    const Vec3 expect = K * f;
    BOOST_TEST((drift_f_dependent(e1, f) - expect).norm() <= 1e-14 * K.norm() * f.norm());
  }
  // Cross terms: K_g3 on [fx fy, fx fz, fy fz].
  const Case c3 = make_case({{"gyro", {{"cross_terms_deg_per_h_per_g2", on(kg1)}}}});
  const SensorErrors e3 = draw(c3);
  const double u3 = units::pi / 180.0 / 3600.0 / (9.80665 * 9.80665);
  BOOST_TEST(e3.has_f_dependent_drift());
  BOOST_TEST(e3.K_g1.norm() == 0.0);
  for (const Vec3& f : kForces) {
    const Vec3 p(f.x() * f.y(), f.x() * f.z(), f.y() * f.z());
    const Vec3 expect = (K / u1) * u3 * p;
    BOOST_TEST((drift_f_dependent(e3, f) - expect).norm() <= 1e-14 * expect.norm() + 1e-30);
  }
  // A bias-only gyro is not f-dependent.
  const Case cb = make_case({{"gyro", {{"drift_bias_deg_per_h", on(0.01)}}}});
  BOOST_TEST(!draw(cb).has_f_dependent_drift());
  BOOST_TEST((draw(cb).k_g0 - Vec3::Constant(0.01 * units::deg_per_h)).norm() <=
             1e-15 * 0.02 * units::deg_per_h);
}

BOOST_AUTO_TEST_CASE(switched_off_term_is_zero_even_with_mean) {
  const json mean3 = json::array({1.0, 2.0, 3.0});
  const json patch = {
      {"accelerometer",
       {{"bias_ug", {{"enabled", false}, {"mean", mean3}, {"sigma", 5.0}}},
        {"scale_factor_ppm", {{"enabled", false}, {"mean", mean3}, {"sigma", 5.0}}},
        {"asymmetry_ppm", {{"enabled", false}, {"mean", mean3}, {"sigma", 5.0}}},
        {"misalignment_arcsec", {{"enabled", false}, {"mean", 3.0}, {"sigma", 5.0}}},
        {"noise", {{"enabled", false}, {"sigma_ug", 1.0}, {"bandwidth_hz", 10.0}}}}},
      {"gyro",
       {{"drift_bias_deg_per_h", {{"enabled", false}, {"mean", mean3}, {"sigma", 1.0}}},
        {"g_sensitive_deg_per_h_per_g", {{"enabled", false}, {"mean", 1.0}, {"sigma", 1.0}}},
        {"cross_terms_deg_per_h_per_g2", {{"enabled", false}, {"mean", 1.0}, {"sigma", 1.0}}},
        {"noise", {{"enabled", false}, {"sigma_deg_per_h", 1.0}, {"bandwidth_hz", 10.0}}},
        {"torquer_misalignment_arcsec", {{"enabled", false}, {"mean", 1.0}, {"sigma", 1.0}}},
        {"torquer_scale_factor_ppm", {{"enabled", false}, {"mean", 1.0}, {"sigma", 1.0}}}}}};
  const SensorErrors e = draw(make_case(patch));
  BOOST_TEST(e.K_a0.norm() == 0.0);
  BOOST_TEST(e.K_a1.norm() == 0.0);
  BOOST_TEST(e.K_a1s.norm() == 0.0);
  BOOST_TEST((e.C_p_sa - Mat3::Identity()).norm() == 0.0);
  BOOST_TEST(e.sigma_a_mps2 == 0.0);
  BOOST_TEST(e.k_g0.norm() == 0.0);
  BOOST_TEST(e.K_g1.norm() == 0.0);
  BOOST_TEST(e.K_g3.norm() == 0.0);
  BOOST_TEST(e.sigma_g_rad_per_s == 0.0);
  BOOST_TEST((e.C_sg_p - Mat3::Identity()).norm() == 0.0);
  BOOST_TEST(e.dK_G.norm() == 0.0);
  BOOST_TEST(!e.has_f_dependent_drift());
  // Noise switches report their sigma when on.
  const SensorErrors en = draw(make_case(
      {{"accelerometer",
        {{"noise", {{"enabled", true}, {"sigma_ug", 0.5}, {"bandwidth_hz", 10.0}}}}},
       {"gyro",
        {{"noise", {{"enabled", true}, {"sigma_deg_per_h", 0.002}, {"bandwidth_hz", 10.0}}}}}}));
  BOOST_TEST(std::abs(en.sigma_a_mps2 - 0.5 * units::micro_g) <= 1e-15 * en.sigma_a_mps2);
  BOOST_TEST(std::abs(en.sigma_g_rad_per_s - 0.002 * units::deg_per_h) <=
             1e-15 * en.sigma_g_rad_per_s);
}

BOOST_AUTO_TEST_CASE(draws_of_other_terms_unchanged_when_one_is_off) {
  const char* terms_a[] = {"bias_ug", "scale_factor_ppm", "asymmetry_ppm", "misalignment_arcsec"};
  const char* terms_g[] = {"drift_bias_deg_per_h", "g_sensitive_deg_per_h_per_g",
                           "cross_terms_deg_per_h_per_g2", "torquer_misalignment_arcsec",
                           "torquer_scale_factor_ppm"};
  json all = {{"accelerometer", json::object()}, {"gyro", json::object()}};
  for (const char* t : terms_a) all["accelerometer"][t] = on(1.0, 2.0);
  for (const char* t : terms_g) all["gyro"][t] = on(1.0, 2.0);
  const SensorErrors ref = draw(make_case(all));
  // Every term is random (non-zero sigma), so a shifted stream would change values.
  BOOST_TEST(ref.K_a0(0) != 1.0 * units::micro_g);
  int n_checked = 0;
  for (int which = 0; which < 9; ++which) {
    json p = all;
    if (which < 4)
      p["accelerometer"][terms_a[which]]["enabled"] = false;
    else
      p["gyro"][terms_g[which - 4]]["enabled"] = false;
    const SensorErrors e = draw(make_case(p));
    // Exact equality of the other terms; zero for the switched-off one.
    BOOST_TEST(((which == 0 ? e.K_a0.norm() == 0.0 : e.K_a0 == ref.K_a0)), which);
    BOOST_TEST(((which == 1 ? e.K_a1.norm() == 0.0 : e.K_a1 == ref.K_a1)), which);
    BOOST_TEST(((which == 2 ? e.K_a1s.norm() == 0.0 : e.K_a1s == ref.K_a1s)), which);
    BOOST_TEST(((which == 3 ? e.C_p_sa == Mat3::Identity() : e.C_p_sa == ref.C_p_sa)), which);
    BOOST_TEST(((which == 4 ? e.k_g0.norm() == 0.0 : e.k_g0 == ref.k_g0)), which);
    BOOST_TEST(((which == 5 ? e.K_g1.norm() == 0.0 : e.K_g1 == ref.K_g1)), which);
    BOOST_TEST(((which == 6 ? e.K_g3.norm() == 0.0 : e.K_g3 == ref.K_g3)), which);
    BOOST_TEST(((which == 7 ? e.C_sg_p == Mat3::Identity() : e.C_sg_p == ref.C_sg_p)), which);
    BOOST_TEST(((which == 8 ? e.dK_G.norm() == 0.0 : e.dK_G == ref.dK_G)), which);
    ++n_checked;
  }
  BOOST_TEST(n_checked == 9);
  // Different runs draw different values; same run draws the same.
  BOOST_TEST(draw(make_case(all), 9, 1).K_a0 != ref.K_a0);
  BOOST_TEST(draw(make_case(all), 9, 0).K_a0 == ref.K_a0);
}

BOOST_AUTO_TEST_CASE(drawn_values_follow_mean_and_sigma) {
  // Over many runs the bias draws have the requested mean and sigma (x axis).
  const Case c =
      make_case({{"accelerometer", {{"bias_ug", on(json::array({10.0, 0.0, 0.0}), 20.0)}}}});
  const int N = 4000;
  double s = 0.0, ss = 0.0;
  for (int r = 0; r < N; ++r) {
    const double x = draw(c, 5, r).K_a0(0) / units::micro_g;
    s += x;
    ss += x * x;
  }
  const double mean = s / N, var = ss / N - mean * mean;
  // 5-sigma bounds: mean sd 20/sqrt(N) = 0.32 ug; sd of the sample sd ~ 20/sqrt(2N) = 0.22 ug.
  BOOST_TEST(std::abs(mean - 10.0) <= 5 * 20.0 / std::sqrt(double(N)));
  BOOST_TEST(std::abs(std::sqrt(var) - 20.0) <= 5 * 20.0 / std::sqrt(2.0 * N));
}
