// Unit tests of src/truth.hpp: the truth platform against closed forms and an
// independent integrator written here.
#define BOOST_TEST_MODULE truth
#include <boost/test/unit_test.hpp>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include "case.hpp"
#include "earth.hpp"
#include "support/cases.hpp"
#include "truth.hpp"
#include "units.hpp"

using namespace platalign;
using nlohmann::json;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;  // local, not units::deg
constexpr double kMicroG = 1e-6 * 9.80665;
constexpr double kDegPerH = kDeg / 3600.0;
constexpr double kLat = 28.2, kLon = 112.9;

/// Case with every sensor error and noise switched off, then `patch` merged in.
json base_doc() { return test::all_error_terms_off("t"); }
Case make_case(const json& patch) {
  json d = base_doc();
  d.merge_patch(patch);
  return parse_case(d, "truth-test");
}
json on(const json& mean, const json& sigma = 0) {
  return {{"enabled", true}, {"mean", mean}, {"sigma", sigma}};
}

Trajectory run(const Case& c, std::uint64_t seed = 1, std::uint64_t run_index = 0) {
  return simulate_truth(c, draw_run(c, seed, run_index));
}

Site test_site() {
  Site s;
  s.latitude_rad = kLat * kDeg;
  s.longitude_rad = kLon * kDeg;
  return s;
}

/// C_p_i(t_k) from the truth output: C_n_i(t_k) C_p_n(t_k).
Mat3 C_p_i_of(const Trajectory& tr, int k) {
  return C_i_n(test_site(), tr.meas.timeline.t(k)).transpose() * tr.truth.C_p_n[k];
}

/// A piecewise-constant schedule in whole torque periods (test-side bookkeeping).
struct Piece {
  int periods;
  Vec3 w;  // rad/s
};
Vec3 piecewise(const std::vector<Piece>& pcs, int j, bool repeat = true) {  // j: 0-based period
  int cycle = 0;
  for (const auto& p : pcs) cycle += p.periods;
  if (j >= cycle) {
    if (!repeat) return Vec3::Zero();
    j %= cycle;
  }
  for (const auto& p : pcs) {
    if (j < p.periods) return p.w;
    j -= p.periods;
  }
  return Vec3::Zero();
}

double angle(const Vec3& d) { return d.norm(); }

/// Normal gravity written out here (NIMA TR8350.2 Eq 4-1, 4-3).
double gravity_reference(double L, double h) {
  const double s2 = std::sin(L) * std::sin(L);
  const double g0 =
      9.7803253359 * (1 + 0.00193185265241 * s2) / std::sqrt(1 - 6.69437999013e-3 * s2);
  const double a = 6378137.0, f = 1 / 298.257223563, m = 0.00344978650684;
  return g0 * (1 - 2 * h / a * (1 + f + m - 2 * f * s2) + 3 * h * h / (a * a));
}

/// (a): closed-form product of exponentials vs the truth, for a command function.
template <class Cmd>
double closed_form_worst(const Case& c, const Trajectory& tr, const RunDraws& d, Cmd cmd) {
  const double T = c.timing.torque_period_s;
  Mat3 C_p_i = C_e_n(test_site()).transpose() * d.C_p_n0;  // C_n_i(0) = C_e_n^T
  double worst = angle(attitude_error_n(tr.truth.C_p_n[0], d.C_p_n0));
  for (int k = 1; k <= c.torque_periods(); ++k) {
    const Vec3 w = cmd(k);
    BOOST_TEST_REQUIRE((tr.meas.w_cmd_p[k - 1] - w).norm() <= 1e-15, "k=" << k);
    C_p_i = C_p_i * exp_so3(w * T);
    const Mat3 C_p_n = C_i_n(test_site(), k * T) * C_p_i;
    worst = std::max(worst, angle(attitude_error_n(tr.truth.C_p_n[k], C_p_n)));
  }
  return worst;
}

json segments_schedule() {
  return {{"fine",
           {{"preset", "segments"},
            {"segments",
             json::array({{{"duration_s", 1.5}, {"rate_deg_per_s", json::array({3.0, -2.0, 1.0})}},
                          {{"duration_s", 0.7}, {"rate_deg_per_s", 5.0}, {"axis", "y"}},
                          {{"duration_s", 2.3}, {"rate_deg_per_s", json::array({-4.0, 0.0, 6.0})}},
                          {{"duration_s", 3.0}, {"rate_deg_per_s", 10.0}, {"axis", "z"}}})}}},
          {"coarse",
           {{"preset", "segments"},
            {"segments",
             json::array({{{"duration_s", 2.0}, {"rate_deg_per_s", json::array({1.0, 0.0, 0.0})}},
                          {{"duration_s", 3.0}, {"rate_deg_per_s", 2.0}, {"axis", "z"}}})}}}};
}
const std::vector<Piece> kFinePieces = {{15, Vec3(3.0, -2.0, 1.0) * kDeg},
                                        {7, Vec3(0.0, 5.0, 0.0) * kDeg},
                                        {23, Vec3(-4.0, 0.0, 6.0) * kDeg},
                                        {30, Vec3(0.0, 0.0, 10.0) * kDeg}};
const std::vector<Piece> kCoarsePieces = {{20, Vec3(1.0, 0.0, 0.0) * kDeg},
                                          {30, Vec3(0.0, 0.0, 2.0) * kDeg}};

/// All error terms on (sigma > 0), used by (d), (e), (f).
json all_errors_on() {
  return {{"accelerometer",
           {{"bias_ug", on(0.0, 50.0 / 3)},
            {"scale_factor_ppm", on(0.0, 50.0)},
            {"asymmetry_ppm", on(0.0, 20.0)},
            {"misalignment_arcsec", on(0.0, 10.0)},
            {"noise", {{"enabled", true}, {"sigma_ug", 0.1}, {"bandwidth_hz", 10.0}}}}},
          {"gyro",
           {{"drift_bias_deg_per_h", on(0.0, 0.01 / 3)},
            {"g_sensitive_deg_per_h_per_g", on(0.0, 0.01)},
            {"cross_terms_deg_per_h_per_g2", on(0.0, 0.01)},
            {"noise", {{"enabled", true}, {"sigma_deg_per_h", 0.001}, {"bandwidth_hz", 10.0}}},
            {"torquer_misalignment_arcsec", on(0.0, 10.0)},
            {"torquer_scale_factor_ppm", on(0.0, 100.0)}}}};
}

/// Independent reference for (e): explicit midpoint Lie-group integration of
/// dC_p_i/dt = C_p_i [w x], w = (C_sg_p + dK_G) w_cmd + k_g0 + n_g + eps_f(C_p_i^T f_i(t)),
/// `sub` steps per torque period. Second order; the rate's variable part is ~1e-7 rad/s, so
/// the local error ~ h^3 |w| |d eps/dt| is ~1e-19 per step for h = 0.01 s.
std::vector<Mat3> reference_C_p_n(const Case& c, const RunDraws& d, int sub) {
  const Site st = test_site();
  const double T = c.timing.torque_period_s, h = T / sub;
  const double g = gravity_reference(st.latitude_rad, st.height_m);
  const Mat3 M = d.errors.C_sg_p + Mat3(d.errors.dK_G.asDiagonal());
  auto f_i = [&](double t) { return (C_i_n(st, t).transpose() * Vec3(0.0, g, 0.0)).eval(); };
  auto rate = [&](int k, double t, const Mat3& C) {
    const Vec3 u = M * c.commands[k - 1] + d.errors.k_g0 + d.gyro_noise_rad_per_s[k - 1];
    return (u + drift_f_dependent(d.errors, C.transpose() * f_i(t))).eval();
  };
  std::vector<Mat3> out;
  Mat3 C = C_e_n(st).transpose() * d.C_p_n0;
  out.push_back(d.C_p_n0);
  for (int k = 1; k <= c.torque_periods(); ++k) {
    for (int s = 0; s < sub; ++s) {
      const double t = (k - 1) * T + s * h;
      const Mat3 Cm = C * exp_so3(rate(k, t, C) * (h / 2));
      C = C * exp_so3(rate(k, t + h / 2, Cm) * h);
    }
    out.push_back(C_i_n(st, k * T) * C);
  }
  return out;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

// The boundary chain in segments side by side (truth_detail::chain_boundaries) is the
// single chain's product to rounding at every period, for every K: below the segmented
// threshold, at it, and with leftover periods (K not a multiple of the segment count).
// Each product rounds at ~2 eps, so the two groupings differ by a few eps per period.
BOOST_AUTO_TEST_CASE(boundary_chain_in_segments_is_the_single_chain) {
  std::mt19937_64 gen(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  constexpr double kEps = 2.220446049250313e-16;
  double worst = 0.0;  // |difference| / (k eps)
  for (int K : {0, 1, 2, 3, 63, 64, 65, 66, 67, 79, 80, 100, 257, 4800, 4803}) {
    std::vector<Quat> dq(static_cast<std::size_t>(K) + 1, Quat::Identity());
    for (int k = 1; k <= K; ++k)  // turns of up to 0.02 rad about random axes
      dq[k] = quat_from_rotvec(0.02 * Vec3(u(gen), u(gen), u(gen)));
    std::vector<Quat> single = dq, segmented = dq;
    Quat q = Quat::Identity();
    for (int k = 1; k <= K; ++k) single[k] = q = q * single[k];
    single[0] = Quat::Identity();
    truth_detail::chain_boundaries(segmented);
    BOOST_TEST(segmented[0].coeffs() == Quat::Identity().coeffs());
    for (int k = 1; k <= K; ++k) {
      const double d = (segmented[k].coeffs() - single[k].coeffs()).norm();
      worst = std::max(worst, d / (k * kEps));
      BOOST_TEST(d <= 8.0 * k * kEps, "K=" << K << " k=" << k << " |difference|=" << d);
    }
  }
  BOOST_TEST_MESSAGE("boundary chain in segments: worst |difference| / (k eps) = " << worst);
}

BOOST_AUTO_TEST_CASE(initial_attitude_is_RU_RE_RN) {
  const double r = 3 * kDeg, p = -4 * kDeg, a = 70 * kDeg;
  auto Rx = [](double x) {
    Mat3 R;
    R << 1, 0, 0, 0, std::cos(x), -std::sin(x), 0, std::sin(x), std::cos(x);
    return R;
  };
  auto Ry = [](double x) {
    Mat3 R;
    R << std::cos(x), 0, std::sin(x), 0, 1, 0, -std::sin(x), 0, std::cos(x);
    return R;
  };
  auto Rz = [](double x) {
    Mat3 R;
    R << std::cos(x), -std::sin(x), 0, std::sin(x), std::cos(x), 0, 0, 0, 1;
    return R;
  };
  // n axes: x = N, y = U, z = E. Rounding: a few eps.
  BOOST_TEST((initial_attitude(r, p, a) - Ry(a) * Rz(p) * Rx(r)).cwiseAbs().maxCoeff() <=
             1e-15 * 8);
  // Drawn attitudes stay within the dispersion: the up axis of n seen in p has
  // tilt <= level half range * sqrt(2) (two level rotations of <= 5 deg).
  const Case c = make_case({{"timing", {{"total_duration_s", 11.0}}}, {"claims", json::array()}});
  for (int i = 0; i < 50; ++i) {
    const Mat3 C = draw_run(c, 3, i).C_p_n0;
    BOOST_TEST(orthonormality_error(C) <= 1e-14);
    const double tilt =
        std::acos(std::min(1.0, (C.transpose() * Vec3::UnitY())
                                    .dot(initial_attitude(0, 0, 0).transpose() * Vec3::UnitY())));
    BOOST_TEST(tilt <= std::sqrt(2.0) * 5 * kDeg + 1e-12);
  }
}

BOOST_AUTO_TEST_CASE(a_closed_form_products_single_axis) {
  // Default schedule: static coarse window, then 6 deg/s about y for 470 s.
  double worst_all = 0.0;
  for (const char* integ : {"factored", "direct"}) {
    const Case c = make_case({{"truth", {{"integrator", integ}}}});
    const RunDraws d = draw_run(c, 1, 0);
    const auto t0 = std::chrono::steady_clock::now();
    const Trajectory tr = simulate_truth(c, d);
    const int Kc = c.coarse_periods();
    const double worst = closed_form_worst(
        c, tr, d, [&](int k) { return k <= Kc ? Vec3::Zero() : Vec3(0.0, 6.0 * kDeg, 0.0); });
    BOOST_TEST_MESSAGE("(a) single_axis " << integ << ": worst attitude error " << worst << " rad ("
                                          << seconds_since(t0) << " s)");
    // 4800 products of exact rotations: rounding grows ~ K eps ~ 1e-12; bound from the brief.
    BOOST_TEST(worst <= 1e-10);
    worst_all = std::max(worst_all, worst);
  }
}

BOOST_AUTO_TEST_CASE(a_closed_form_products_piecewise) {
  for (const char* integ : {"factored", "direct"}) {
    const Case c =
        make_case({{"truth", {{"integrator", integ}}}, {"schedule", segments_schedule()}});
    const RunDraws d = draw_run(c, 2, 5);
    const Trajectory tr = simulate_truth(c, d);
    const int Kc = c.coarse_periods();
    const double worst = closed_form_worst(c, tr, d, [&](int k) {
      return k <= Kc ? piecewise(kCoarsePieces, k - 1) : piecewise(kFinePieces, k - Kc - 1);
    });
    BOOST_TEST_MESSAGE("(a) piecewise segments " << integ << ": worst attitude error " << worst
                                                 << " rad");
    BOOST_TEST(worst <= 1e-10);
  }
  // multi_axis preset, x/y/z at 6 deg/s for 5 s each.
  const Case c = make_case({{"schedule",
                             {{"fine",
                               {{"preset", "multi_axis"},
                                {"axes", json::array({"x", "y", "z"})},
                                {"rate_deg_per_s", 6.0},
                                {"segment_s", 5.0}}}}}});
  const RunDraws d = draw_run(c, 1, 1);
  const Trajectory tr = simulate_truth(c, d);
  const int Kc = c.coarse_periods();
  const std::vector<Piece> pcs = {
      {50, Vec3(6 * kDeg, 0, 0)}, {50, Vec3(0, 6 * kDeg, 0)}, {50, Vec3(0, 0, 6 * kDeg)}};
  const double worst = closed_form_worst(
      c, tr, d, [&](int k) { return k <= Kc ? Vec3::Zero() : piecewise(pcs, k - Kc - 1); });
  BOOST_TEST_MESSAGE("(a) multi_axis factored: worst attitude error " << worst << " rad");
  BOOST_TEST(worst <= 1e-10);
}

BOOST_AUTO_TEST_CASE(b_still_platform_sees_the_gravity_cone) {
  const double L = kLat * kDeg, lam = kLon * kDeg;
  const double g = gravity_reference(L, 0.0);
  for (const char* integ : {"factored", "direct"}) {
    const Case c = make_case(
        {{"truth", {{"integrator", integ}}},
         {"schedule", {{"coarse", {{"preset", "static"}}}, {"fine", {{"preset", "static"}}}}}});
    const RunDraws d = draw_run(c, 4, 2);
    const Trajectory tr = simulate_truth(c, d);
    const Mat3 C_p_i0 = C_e_n(test_site()).transpose() * d.C_p_n0;
    double worst_cone = 0.0, worst_az = 0.0, worst_g = 0.0, worst_still = 0.0;
    BOOST_TEST(std::abs(tr.truth.g_mps2 - g) <= 1e-14 * g);
    for (int k = 1; k <= tr.periods(); ++k) {
      const double t = tr.meas.timeline.t(k);
      const Mat3 C_p_i = C_p_i_of(tr, k);
      worst_still = std::max(worst_still, angle(log_so3(C_p_i0.transpose() * C_p_i)));
      const Vec3 f_i = C_p_i * tr.truth.f_true_p[k - 1];
      // Half-angle of the cone about the i z-axis: 90 deg - L.
      const double from_z = std::atan2(std::hypot(f_i.x(), f_i.y()), f_i.z());
      worst_cone = std::max(worst_cone, std::abs(from_z - (units::pi / 2 - L)));
      // Azimuth advances with the earth: lambda + Omega_ie t.
      const double az = std::atan2(f_i.y(), f_i.x());
      worst_az =
          std::max(worst_az, std::abs(std::remainder(az - (lam + 7.292115e-5 * t), 2 * units::pi)));
      worst_g = std::max(worst_g, std::abs(tr.truth.f_true_p[k - 1].norm() - g) / g);
      // No errors: the measurement is the true force.
      BOOST_TEST_REQUIRE((tr.meas.f_meas_p[k - 1] - tr.truth.f_true_p[k - 1]).norm() == 0.0);
    }
    BOOST_TEST_MESSAGE("(b) still " << integ << ": cone angle err " << worst_cone
                                    << " rad, azimuth err " << worst_az << " rad, |f| rel err "
                                    << worst_g << ", platform motion in i " << worst_still
                                    << " rad");
    BOOST_TEST(worst_cone <= 1e-9);  // brief's bound; rounding of 3 matrix products ~1e-15
    BOOST_TEST(worst_az <= 1e-9);
    BOOST_TEST(worst_g <= 1e-12);  // |C_p_n^T [0 g 0]| = g up to orthonormality ~1e-15
    BOOST_TEST(worst_still <= 1e-12);
  }
}

BOOST_AUTO_TEST_CASE(b_period_mean_sample_is_the_period_average) {
  // period_mean: f_true is the mean of C_n_p(t) f_n over the period. Reference: composite
  // Simpson (200 panels) of the closed-form f_p(t) = C_p_i(t)^T C_n_i(t) f_n, with
  // C_p_i(t) = C_p_i(t_{k-1}) exp([w x] tau). Simpson error ~ (T/200)^4 |f''''| ~ 1e-22.
  const Case c =
      make_case({{"accelerometer",
                  {{"sample", "period_mean"}, {"bias_ug", on(json::array({0.0, 7.0, 0.0}))}}},
                 {"timing", {{"total_duration_s", 20.0}}},
                 {"claims", json::array()},
                 {"schedule",
                  {{"fine",
                    {{"preset", "single_axis"},
                     {"axis", json::array({1, 2, 2})},
                     {"rate_deg_per_s", 30.0}}}}}});
  const RunDraws d = draw_run(c, 1, 0);
  const Trajectory tr = simulate_truth(c, d);
  const Site st = test_site();
  const double g = gravity_reference(st.latitude_rad, 0.0), T = c.timing.torque_period_s;
  double worst = 0.0;
  for (int k : {1, 50, 100, 101, 102, 150, 200}) {
    const Mat3 C0 = C_p_i_of(tr, k - 1);
    const Vec3 w = c.commands[k - 1];
    auto f_p = [&](double tau) {
      return ((C0 * exp_so3(w * tau)).transpose() * C_i_n(st, (k - 1) * T + tau).transpose() *
              Vec3(0, g, 0))
          .eval();
    };
    const int n = 200;
    Vec3 s = f_p(0) + f_p(T);
    for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * f_p(i * T / n);
    const Vec3 mean = s * (T / n / 3) / T;
    // C0 carries the truth's rounding (~1e-15); tolerance 1e-12 relative to g.
    worst = std::max(worst, (tr.truth.f_true_p[k - 1] - mean).norm() / g);
    // The noise-free output is the mean of Eq 8, i.e. mean + bias here.
    BOOST_TEST(
        (tr.meas.f_meas_p[k - 1] - tr.truth.f_true_p[k - 1] - Vec3(0, 7.0 * kMicroG, 0)).norm() <=
        1e-12 * g);
  }
  BOOST_TEST_MESSAGE("(b') period_mean: worst |f_true - Simpson mean| / g = " << worst);
  BOOST_TEST(worst <= 1e-12);
  // The period mean differs from the end-of-period instantaneous value (rotation 3 deg
  // per period), so the check above discriminates.
  BOOST_TEST(
      (tr.truth.f_true_p[150] - tr.truth.g_mps2 * tr.truth.C_p_n[151].row(1).transpose()).norm() >
      1e-3);
}

BOOST_AUTO_TEST_CASE(c_accelerometer_bias_alone) {
  const Case c = make_case({{"accelerometer", {{"bias_ug", on(json::array({10.0, 0.0, 0.0}))}}}});
  const Trajectory tr = run(c, 6, 0);
  const Vec3 bias(10.0 * kMicroG, 0, 0);
  double worst = 0.0;
  for (int k = 1; k <= tr.periods(); ++k)
    worst = std::max(worst, (tr.meas.f_meas_p[k - 1] - tr.truth.f_true_p[k - 1] - bias).norm());
  // f_meas = fl(f_true + bias); the difference recovers the bias to 1 ulp of |f| ~ 2e-15,
  // i.e. 1e-12 relative to |f| (the bias itself is 1e-5 of |f|).
  BOOST_TEST_MESSAGE("(c) bias: worst |f_meas - f_true - 10 ug| = " << worst << " m/s^2");
  BOOST_TEST(worst <= 1e-12 * tr.truth.g_mps2);
}

BOOST_AUTO_TEST_CASE(c_drift_bias_rotates_the_still_platform) {
  const double eps = 0.01 * kDegPerH;
  const Case c = make_case({{"gyro", {{"drift_bias_deg_per_h", on(json::array({0.01, 0.0, 0.0}))}}},
                            {"schedule", {{"fine", {{"preset", "static"}}}}}});
  const Trajectory tr = run(c, 1, 3);
  const Mat3 C0 = C_p_i_of(tr, 0);
  double worst = 0.0;
  for (int k = 1; k <= tr.periods(); ++k) {
    const Vec3 rot = log_so3(C0.transpose() * C_p_i_of(tr, k));
    worst = std::max(worst, (rot - Vec3(eps * tr.meas.timeline.t(k), 0, 0)).norm());
  }
  BOOST_TEST_MESSAGE("(c) drift bias: worst |log(C0^T C(t)) - eps t| = "
                     << worst << " rad (eps t_end = " << eps * tr.meas.timeline.t(tr.periods())
                     << ")");
  BOOST_TEST(worst <= 1e-12);  // brief's bound: rounding of the products, ~1e-15 per step
}

BOOST_AUTO_TEST_CASE(c_torquer_scale_factor_scales_the_turn) {
  const double dK = 100e-6, rate = 6.0 * kDeg;
  for (const char* integ : {"factored", "direct"}) {
    const Case c =
        make_case({{"truth", {{"integrator", integ}}},
                   {"gyro", {{"torquer_scale_factor_ppm", on(json::array({0.0, 100.0, 0.0}))}}},
                   {"timing", {{"total_duration_s", 130.0}}},
                   {"claims", json::array()}});
    const Trajectory tr = run(c, 1, 4);
    const Mat3 C0 = C_p_i_of(tr, 0);
    const int Kc = c.coarse_periods();
    double worst = 0.0, worst_nominal = 0.0;
    for (int k = 1; k <= tr.periods(); ++k) {
      const double cmd_angle = std::max(0, k - Kc) * c.timing.torque_period_s * rate;
      const Mat3 actual = C0.transpose() * C_p_i_of(tr, k);
      worst = std::max(
          worst, angle(log_so3(actual.transpose() * exp_so3(Vec3(0, (1 + dK) * cmd_angle, 0)))));
      worst_nominal = std::max(worst_nominal,
                               angle(log_so3(actual.transpose() * exp_so3(Vec3(0, cmd_angle, 0)))));
    }
    BOOST_TEST_MESSAGE("(c) torquer scale " << integ << ": worst err vs (1+dK) angle " << worst
                                            << " rad; vs nominal angle " << worst_nominal
                                            << " rad");
    BOOST_TEST(worst <= 1e-10);         // 1200 exact rotations: rounding ~1e-13
    BOOST_TEST(worst_nominal >= 5e-4);  // dK * 12.0 rad = 1.26e-3 rad at the end
  }
}

BOOST_AUTO_TEST_CASE(d_orthonormal_with_all_errors_on) {
  for (const char* integ : {"factored", "direct"}) {
    json p = all_errors_on();
    p["truth"] = {{"integrator", integ}};
    const Case c = make_case(p);
    const auto t0 = std::chrono::steady_clock::now();
    const RunDraws d = draw_run(c, 11, 0);
    BOOST_TEST_REQUIRE(d.errors.has_f_dependent_drift());
    const Trajectory tr = simulate_truth(c, d);
    BOOST_TEST(tr.truth.C_p_n.size() == 4801u);
    double worst = 0.0;
    for (const Mat3& C : tr.truth.C_p_n) worst = std::max(worst, orthonormality_error(C));
    BOOST_TEST_MESSAGE("(d) all errors on, 480 s " << integ << ": worst orthonormality " << worst
                                                   << " (" << seconds_since(t0) << " s)");
    BOOST_TEST(worst <= 1e-12);  // exact rotations composed; rounding ~K eps at most
  }
}

namespace {
void factored_vs_direct(const char* sample) {
  json p = all_errors_on();
  p["accelerometer"]["sample"] = sample;
  // Larger g-sensitive and cross terms than the paper (0.05 deg/h/g, 0.05 deg/h/g^2) so the
  // f-dependent part is well above the comparison tolerance.
  p["gyro"]["g_sensitive_deg_per_h_per_g"] = on(0.0, 0.05);
  p["gyro"]["cross_terms_deg_per_h_per_g2"] = on(0.0, 0.05);
  p["schedule"] = {
      {"coarse",
       {{"preset", "single_axis"}, {"axis", json::array({1, 0, 1})}, {"rate_deg_per_s", 2.0}}},
      {"fine",
       {{"preset", "multi_axis"},
        {"axes", json::array({"x", "y", "z", json::array({1, -1, 1})})},
        {"rate_deg_per_s", 6.0},
        {"segment_s", 3.0}}}};
  json pf = p, pd = p;
  pf["truth"] = {{"integrator", "factored"}};
  pd["truth"] = {{"integrator", "direct"}};
  const Case cf = make_case(pf), cd = make_case(pd);
  const RunDraws d = draw_run(cf, 21, 7);
  BOOST_TEST_REQUIRE(d.errors.has_f_dependent_drift());

  auto t0 = std::chrono::steady_clock::now();
  const Trajectory tf = simulate_truth(cf, d);
  const double sec_f = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  const Trajectory td = simulate_truth(cd, d);
  const double sec_d = seconds_since(t0);

  // Same draws without the f-dependent drift: how much the CVODE part contributes.
  RunDraws d0 = d;
  d0.errors.K_g1.setZero();
  d0.errors.K_g3.setZero();
  const Trajectory t_nof = simulate_truth(cf, d0);
  const std::vector<Mat3> ref = reference_C_p_n(cf, d, 10);

  double worst_fd = 0.0, worst_f_ref = 0.0, worst_d_ref = 0.0, effect = 0.0, worst_f_meas = 0.0;
  for (int k = 0; k <= tf.periods(); ++k) {
    worst_fd = std::max(worst_fd, angle(attitude_error_n(tf.truth.C_p_n[k], td.truth.C_p_n[k])));
    worst_f_ref = std::max(worst_f_ref, angle(attitude_error_n(tf.truth.C_p_n[k], ref[k])));
    worst_d_ref = std::max(worst_d_ref, angle(attitude_error_n(td.truth.C_p_n[k], ref[k])));
    effect = std::max(effect, angle(attitude_error_n(tf.truth.C_p_n[k], t_nof.truth.C_p_n[k])));
    if (k > 0)
      worst_f_meas =
          std::max(worst_f_meas, (tf.meas.f_meas_p[k - 1] - td.meas.f_meas_p[k - 1]).norm());
  }
  BOOST_TEST_MESSAGE("(e) " << sample << " factored vs direct: worst " << worst_fd
                            << " rad; factored vs midpoint ref " << worst_f_ref
                            << " rad; direct vs ref " << worst_d_ref
                            << " rad; f-dependent drift effect " << effect << " rad; times "
                            << sec_f << " s / " << sec_d << " s");
  BOOST_TEST(worst_fd <= 1e-10);  // brief's bound; both at rtol 1e-12 over ~1e-5 rad of f-drift
  // Independent midpoint reference (h = 0.01 s, error analysis in reference_C_p_n).
  BOOST_TEST(worst_f_ref <= 1e-10);
  BOOST_TEST(worst_d_ref <= 1e-10);
  // The comparison is meaningful: the f-dependent drift moves the platform by >> 1e-10.
  BOOST_TEST(effect >= 1e-7);
  // Samples agree: attitude error 1e-10 rad moves f by <= g * 1e-10.
  BOOST_TEST(worst_f_meas <= 1e-10 * tf.truth.g_mps2 * 2);
  // (g) CVODE statistics are reported.
  for (const Trajectory* t : {&tf, &td}) {
    BOOST_TEST(t->truth.cvode.steps > 0);
    BOOST_TEST(t->truth.cvode.rhs_evals > 0);
    BOOST_TEST(t->truth.cvode.rhs_evals >= t->truth.cvode.steps);
  }
  BOOST_TEST(tf.truth.cvode.solves == 1);                    // factored: one solve over the run
  BOOST_TEST(td.truth.cvode.solves == cd.torque_periods());  // direct: restarted every period
  BOOST_TEST_MESSAGE("(g) CVODE factored: steps "
                     << tf.truth.cvode.steps << ", rhs " << tf.truth.cvode.rhs_evals
                     << "; direct: steps " << td.truth.cvode.steps << ", rhs "
                     << td.truth.cvode.rhs_evals << ", solves " << td.truth.cvode.solves);
}
}  // namespace

BOOST_AUTO_TEST_CASE(e_factored_and_direct_agree_with_g_sensitive_drift) {
  factored_vs_direct("instantaneous");
}
BOOST_AUTO_TEST_CASE(e_factored_and_direct_agree_period_mean) { factored_vs_direct("period_mean"); }

BOOST_AUTO_TEST_CASE(f_same_case_and_seed_is_deterministic) {
  json p = all_errors_on();
  p["timing"] = {{"total_duration_s", 60.0}};
  p["claims"] = json::array();
  const Case c = make_case(p);
  const Trajectory a = run(c, 5, 2), b = run(c, 5, 2);
  BOOST_TEST_REQUIRE(a.truth.C_p_n.size() == b.truth.C_p_n.size());
  bool same = true;
  for (std::size_t k = 0; k < a.truth.C_p_n.size(); ++k)
    same = same && a.truth.C_p_n[k] == b.truth.C_p_n[k];
  for (int k = 0; k < a.periods(); ++k)
    same = same && a.meas.f_meas_p[k] == b.meas.f_meas_p[k] &&
           a.truth.f_true_p[k] == b.truth.f_true_p[k] && a.meas.w_cmd_p[k] == b.meas.w_cmd_p[k];
  BOOST_TEST(same);  // exact equality, bit for bit
  BOOST_TEST(a.truth.cvode.steps == b.truth.cvode.steps);
  // A different run index gives a different trajectory.
  const Trajectory o = run(c, 5, 3);
  BOOST_TEST(!(o.truth.C_p_n.back() == a.truth.C_p_n.back()));
  BOOST_TEST(!(o.meas.f_meas_p.back() == a.meas.f_meas_p.back()));
}

BOOST_AUTO_TEST_CASE(g_cvode_statistics_reported_without_f_drift) {
  const Case c = make_case({{"timing", {{"total_duration_s", 20.0}}}, {"claims", json::array()}});
  const Trajectory t = run(c);
  BOOST_TEST(t.truth.cvode.steps > 0);
  BOOST_TEST(t.truth.cvode.rhs_evals > 0);
  BOOST_TEST(t.truth.cvode.solves >= 1);
}

// Sampling::kRead forms exactly the samples the alignment reads (Timeline::sample_read),
// bit for bit those of Sampling::kEvery, and NaN elsewhere; the CVODE solve is the same.
BOOST_AUTO_TEST_CASE(h_read_sampling_forms_the_read_samples_bit_for_bit) {
  for (const char* integ : {"factored", "direct"})
    for (const char* sample : {"instantaneous", "period_mean"}) {
      json p = all_errors_on();
      p["truth"] = {{"integrator", integ}};
      p["accelerometer"]["sample"] = sample;
      p["timing"] = {{"coarse_duration_s", 5.0}, {"total_duration_s", 25.0}};
      p["claims"] = json::array();
      const Case c = make_case(p);
      const RunDraws de = draw_run(c, 3, 1);
      RunDraws dr;
      draw_run(c, 3, 1, dr, Sampling::kRead);
      const Trajectory te = simulate_truth(c, de);
      Trajectory tr;
      simulate_truth(c, dr, tr, Sampling::kRead);
      const Timeline& tl = te.meas.timeline;
      int read = 0, same = 0, nan = 0;
      for (int k = 1; k <= tl.periods; ++k) {
        if (tl.sample_read(k)) {
          ++read;
          same += tr.truth.C_p_n[k] == te.truth.C_p_n[k] &&
                  tr.meas.f_meas_p[k - 1] == te.meas.f_meas_p[k - 1] &&
                  tr.truth.f_true_p[k - 1] == te.truth.f_true_p[k - 1] &&
                  dr.accel_noise_mps2[k - 1] == de.accel_noise_mps2[k - 1];
        } else {
          nan += tr.truth.C_p_n[k].hasNaN() && tr.meas.f_meas_p[k - 1].hasNaN() &&
                 dr.accel_noise_mps2[k - 1].hasNaN();
        }
      }
      BOOST_TEST_CONTEXT(integ << ", " << sample) {
        BOOST_TEST(read == tl.coarse_periods + tl.fine_epochs);  // 50 + 20
        BOOST_TEST(same == read);
        BOOST_TEST(nan == tl.periods - read);
        BOOST_TEST(tr.truth.cvode.steps == te.truth.cvode.steps);
        BOOST_TEST(dr.gyro_noise_rad_per_s == de.gyro_noise_rad_per_s);
      }
    }
}
