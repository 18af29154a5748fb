#define BOOST_TEST_MODULE coarse
#include <boost/test/unit_test.hpp>
#include <cmath>

#include "coarse.hpp"
#include "support/cases.hpp"
#include "truth.hpp"
#include "units.hpp"

using namespace platalign;
using nlohmann::json;
namespace u = units;

namespace {

/// A uniformly random rotation (Shoemake), from the project's own engine.
Mat3 random_rotation(Rng& rng) {
  const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  const Quat q(
      std::sqrt(u1) * std::cos(2 * u::pi * u3), std::sqrt(1 - u1) * std::sin(2 * u::pi * u2),
      std::sqrt(1 - u1) * std::cos(2 * u::pi * u2), std::sqrt(u1) * std::sin(2 * u::pi * u3));
  return q.normalized().toRotationMatrix();
}

/// Truth + coarse for a case with a given initial attitude.
CoarseResult coarse_for(const Case& c, const Mat3& C_p_n0, Trajectory* traj_out = nullptr) {
  RunDraws d = draw_run(c, 1, 0);
  d.C_p_n0 = C_p_n0;
  const Trajectory tr = simulate_truth(c, d);
  if (traj_out) *traj_out = tr;
  return coarse_align(CoarseSetup::of(c), tr.meas);
}

Vec3 coarse_error(const Case& c, const Mat3& C_p_n0) {
  Trajectory tr;
  const CoarseResult r = coarse_for(c, C_p_n0, &tr);
  return attitude_error_n(r.C_p_n_end, tr.truth.C_p_n[c.coarse_periods()]);
}

}  // namespace

// Exactness: errors off, noise off -> every solver exact at any attitude.
BOOST_AUTO_TEST_CASE(noise_free_all_attitude_every_solver) {
  Rng rng(12345);
  for (const char* solver : {"paper", "triad", "optimal"}) {
    json o = test::errors_off();
    o["coarse"] = {{"solver", solver}};
    const Case c = test::make_case(o);
    double worst = 0.0;
    for (int i = 0; i < 8; ++i) {
      const Vec3 e = coarse_error(c, random_rotation(rng));
      worst = std::max(worst, e.norm() / u::arcsec);
    }
    BOOST_TEST_MESSAGE(solver << ": worst noise-free coarse error " << worst << " arcsec");
    // Required bound: 1e-3 arcsec. The measured error is rounding amplified by the
    // ~1/separation conditioning of the cone geometry (separation 6.4e-4 rad).
    BOOST_TEST(worst <= 1e-3);
  }
}

// Exactness also with the platform rotating during the coarse window (Eq 6-7 used).
BOOST_AUTO_TEST_CASE(noise_free_rotating_window) {
  Rng rng(99);
  json o = test::errors_off();
  o["schedule"]["coarse"] = {{"preset", "multi_axis"},
                             {"axes", {"x", "y", "z"}},
                             {"rate_deg_per_s", 3.0},
                             {"segment_s", 2.0}};
  for (const char* solver : {"paper", "triad", "optimal"}) {
    o["coarse"] = {{"solver", solver}};
    const Case c = test::make_case(o);
    const Vec3 e = coarse_error(c, random_rotation(rng));
    BOOST_TEST_MESSAGE(solver << ": rotating window error " << e.norm() / u::arcsec << " arcsec");
    BOOST_TEST(e.norm() / u::arcsec <= 1e-3);
  }
}

// Static-base limits, one error at a time, still level platform (p = n), TRIAD.
// Derivation (docs/conventions.md "Static-base limits", N-U-E, delta = log(C_est C_true^T)):
//  * bias b (p = n axes): the primary vector is up + b_h/g, so the estimate is rotated by
//    alpha = -b_E/g about N and gamma = +b_N/g about E. An inertially fixed bias shifts
//    both gravity samples alike, so the azimuth gets no b tan(L)/g term.
//  * drift eps: gravity moves relative to the platform about Omega - eps, so the estimated
//    north tilts towards -E by eps_E/(Omega cos L):  beta = -eps_E / (Omega_ie cos L).
BOOST_AUTO_TEST_CASE(triad_static_limits) {
  const double L = 28.2 * u::deg;
  json o = test::errors_off();
  o["coarse"] = {{"solver", "triad"}};
  {
    json ob = o;
    ob["accelerometer"]["bias_ug"] = {
        {"enabled", true}, {"mean", {30.0, 0.0, 0.0}}, {"sigma", 0.0}};
    const Case c = test::make_case(ob);
    const double g = c.gravity.magnitude(c.site);
    const Vec3 e = coarse_error(c, Mat3::Identity());
    const double expect_gamma = 30.0 * u::micro_g / g;
    BOOST_TEST_MESSAGE("bias N 30 ug: gamma " << e(2) / u::arcsec << "\" expected "
                                              << expect_gamma / u::arcsec << "\", beta "
                                              << e(1) / u::arcsec << "\" (textbook tan L term "
                                              << expect_gamma * std::tan(L) / u::arcsec << "\")");
    BOOST_TEST(std::abs(e(2) - expect_gamma) <= 0.02 * expect_gamma);
    BOOST_TEST(std::abs(e(0)) <= 0.02 * expect_gamma);
    // No tan(L) coupling: below 2 % of what the textbook gyrocompass term would give.
    BOOST_TEST(std::abs(e(1)) <= 0.02 * expect_gamma * std::tan(L));
  }
  {
    json ob = o;
    ob["accelerometer"]["bias_ug"] = {
        {"enabled", true}, {"mean", {0.0, 0.0, 30.0}}, {"sigma", 0.0}};
    const Case c = test::make_case(ob);
    const double g = c.gravity.magnitude(c.site);
    const Vec3 e = coarse_error(c, Mat3::Identity());
    const double expect_alpha = -30.0 * u::micro_g / g;
    BOOST_TEST_MESSAGE("bias E 30 ug: alpha " << e(0) / u::arcsec << "\" expected "
                                              << expect_alpha / u::arcsec << "\", beta "
                                              << e(1) / u::arcsec << "\"");
    BOOST_TEST(std::abs(e(0) - expect_alpha) <= 0.02 * std::abs(expect_alpha));
    BOOST_TEST(std::abs(e(1)) <= 0.02 * std::abs(expect_alpha) * std::tan(L));
  }
  {
    json od = o;
    od["gyro"]["drift_bias_deg_per_h"] = {
        {"enabled", true}, {"mean", {0.0, 0.0, 0.01}}, {"sigma", 0.0}};
    const Case c = test::make_case(od);
    const Vec3 e = coarse_error(c, Mat3::Identity());
    const double expect_beta = -0.01 * u::deg_per_h / (kOmegaIe * std::cos(L));
    BOOST_TEST_MESSAGE("drift E 0.01 deg/h: beta " << e(1) / u::arcsec << "\" expected "
                                                   << expect_beta / u::arcsec << "\"");
    BOOST_TEST(std::abs(e(1) - expect_beta) <= 0.02 * std::abs(expect_beta));
  }
  {
    // Drift about N or U does not tilt the estimated north (first order).
    json od = o;
    od["gyro"]["drift_bias_deg_per_h"] = {
        {"enabled", true}, {"mean", {0.01, 0.01, 0.0}}, {"sigma", 0.0}};
    const Case c = test::make_case(od);
    const Vec3 e = coarse_error(c, Mat3::Identity());
    const double scale = 0.01 * u::deg_per_h / (kOmegaIe * std::cos(L));
    BOOST_TEST_MESSAGE("drift N+U 0.01 deg/h: beta " << e(1) / u::arcsec << "\" (E-drift scale "
                                                     << scale / u::arcsec << "\")");
    BOOST_TEST(std::abs(e(1)) <= 0.05 * scale);
  }
}

// Static-base limits of the other solvers: measure what each error source does to them.
// * optimal: same first-order limits as TRIAD (the bias is common to all samples and the
//   drift bends the whole arc alike).
// * paper: C = N M^-1 is not a rotation; its nearest rotation splits the error of the
//   ill-conditioned direction (the arc, along E) between the axes, so a level error about
//   N appears that TRIAD does not have. Measured here, reported in the README.
BOOST_AUTO_TEST_CASE(other_solvers_static_limits) {
  json o = test::errors_off();
  o["accelerometer"]["bias_ug"] = {{"enabled", true}, {"mean", {30.0, 0.0, 0.0}}, {"sigma", 0.0}};
  o["coarse"] = {{"solver", "optimal"}};
  const Case copt = test::make_case(o);
  const double g = copt.gravity.magnitude(copt.site);
  const Vec3 e_opt = coarse_error(copt, Mat3::Identity());
  BOOST_TEST_MESSAGE("optimal, bias N 30 ug: abg " << (e_opt / u::arcsec).transpose());
  BOOST_TEST(std::abs(e_opt(2) - 30.0 * u::micro_g / g) <= 0.02 * 30.0 * u::micro_g / g);
  o["coarse"] = {{"solver", "paper"}};
  const Vec3 e_pap = coarse_error(test::make_case(o), Mat3::Identity());
  BOOST_TEST_MESSAGE("paper, bias N 30 ug: abg " << (e_pap / u::arcsec).transpose());
  // The nearest rotation of N M^-1 keeps the tilt of the primary only approximately.
  BOOST_TEST(std::abs(e_pap(2) - 30.0 * u::micro_g / g) <= 0.5 * 30.0 * u::micro_g / g);

  // Accelerometer noise: paper and TRIAD use two samples, the optimal solver all 100;
  // its azimuth scatter must be clearly smaller (statistics over 40 runs; the expected
  // ratio is ~sqrt(12/100)/sqrt(2)*... ~ 0.25-0.35, we demand < 0.6).
  json on = test::errors_off();
  on["accelerometer"]["noise"] = {{"enabled", true}, {"sigma_ug", 0.1}, {"bandwidth_hz", 10.0}};
  double ss[3] = {0, 0, 0}, sa[3] = {0, 0, 0};
  const char* names[3] = {"paper", "triad", "optimal"};
  for (int s = 0; s < 3; ++s) {
    on["coarse"] = {{"solver", names[s]}};
    const Case c = test::make_case(on);
    for (int run = 0; run < 40; ++run) {
      RunDraws d = draw_run(c, 5, run);
      d.C_p_n0 = Mat3::Identity();
      const Trajectory tr = simulate_truth(c, d);
      const Vec3 e = attitude_error_n(coarse_align(CoarseSetup::of(c), tr.meas).C_p_n_end,
                                      tr.truth.C_p_n[c.coarse_periods()]);
      ss[s] += e(1) * e(1);
      sa[s] += e(0) * e(0);
    }
  }
  const double rms_paper = std::sqrt(ss[0] / 40) / u::arcsec,
               rms_triad = std::sqrt(ss[1] / 40) / u::arcsec,
               rms_opt = std::sqrt(ss[2] / 40) / u::arcsec;
  // Two-sample theory: sigma_beta = sqrt(2) sigma_a / (g Omega cos L dt), dt = 9.9 s.
  const double L = 28.2 * u::deg;
  const double theory =
      std::sqrt(2.0) * 0.1 * u::micro_g / (g * kOmegaIe * std::cos(L) * 9.9) / u::arcsec;
  BOOST_TEST_MESSAGE("noise 0.1 ug: rms beta paper " << rms_paper << "\", triad " << rms_triad
                                                     << "\", optimal " << rms_opt
                                                     << "\"; two-sample theory " << theory << "\"");
  // 40 samples: the rms is within +-35 % of sigma with > 99 % probability (chi2, 40 dof).
  BOOST_TEST(std::abs(rms_triad / theory - 1.0) < 0.35);
  BOOST_TEST(rms_opt < 0.6 * rms_triad);
  // Level about N under noise: TRIAD keeps the primary sample (0.1 ug ~ 0.02"); the
  // nearest rotation of N M^-1 mixes the noisy arc direction (along E) into the tilt
  // about N, at a size comparable to the azimuth error scaled by the polar factor.
  const double a_paper = std::sqrt(sa[0] / 40) / u::arcsec,
               a_triad = std::sqrt(sa[1] / 40) / u::arcsec,
               a_opt = std::sqrt(sa[2] / 40) / u::arcsec;
  BOOST_TEST_MESSAGE("noise 0.1 ug: rms alpha paper " << a_paper << "\", triad " << a_triad
                                                      << "\", optimal " << a_opt << "\"");
  BOOST_TEST(a_triad < 0.1);
  BOOST_TEST(a_paper > 10.0 * a_triad);
}

// Singular geometry gives a clear error, not a garbage attitude.
BOOST_AUTO_TEST_CASE(singular_geometry_is_an_error) {
  // At the pole the loader rejects the site (naming the field) ...
  json pole = test::errors_off();
  pole["site"] = {{"latitude_deg", 90.0}};
  BOOST_CHECK_EXCEPTION(test::make_case(pole), CaseError, [](const CaseError& e) {
    return std::string(e.what()).find("/site/latitude_deg") != std::string::npos;
  });
  // ... and the solver itself refuses it when called directly.
  Case c = test::make_case(test::errors_off());
  c.site.latitude_rad = u::pi / 2;
  for (const CoarseSolverDef& solver : coarse_solvers()) {
    c.coarse.solver = solver.id;
    RunDraws d = draw_run(c, 1, 0);
    const Trajectory tr = simulate_truth(c, d);
    BOOST_CHECK_EXCEPTION(
        coarse_align(CoarseSetup::of(c), tr.meas), AlignmentError, [](const AlignmentError& e) {
          return std::string(e.what()).find("min_separation") != std::string::npos;
        });
  }
  // A window too short to separate two gravity directions: rejected by the loader ...
  json shortw = test::errors_off();
  shortw["timing"] = {{"coarse_duration_s", 0.1}, {"total_duration_s", 50.1}};
  BOOST_CHECK_EXCEPTION(test::make_case(shortw), CaseError, [](const CaseError& e) {
    return std::string(e.what()).find("/timing/coarse_duration_s") != std::string::npos;
  });
  // ... and by the solver.
  Case c2 = test::make_case(test::errors_off());
  c2.coarse.min_separation_rad = 1.0;  // more than the window can give
  const Trajectory tr = simulate_truth(c2, draw_run(c2, 1, 0));
  BOOST_CHECK_THROW(coarse_align(CoarseSetup::of(c2), tr.meas), AlignmentError);
}

// Eq 15 printed as M N^-1 is the transpose-inverse of the consistent N M^-1: check our
// consistent order maps z onto r exactly for noise-free vectors.
BOOST_AUTO_TEST_CASE(eq15_consistent_order) {
  Rng rng(3);
  const Mat3 C = random_rotation(rng);
  VectorPair a, b;
  a.z_ip0 = Vec3(0.3, 0.9, -0.1);
  b.z_ip0 = Vec3(-0.2, 0.7, 0.6);
  a.r_i = C * a.z_ip0;
  b.r_i = C * b.z_ip0;
  BOOST_TEST((solve_paper(a, b) - C).norm() < 1e-14);
  BOOST_TEST((solve_triad(a, b) - C).norm() < 1e-14);
  BOOST_TEST((solve_optimal({a, b}) - C).norm() < 1e-14);
}

// The coarse history starts NaN (too early to separate) and ends at the final answer.
BOOST_AUTO_TEST_CASE(history_ends_at_final_solution) {
  json o = test::errors_off();
  o["accelerometer"]["noise"] = {{"enabled", true}, {"sigma_ug", 0.1}, {"bandwidth_hz", 10.0}};
  const Case c = test::make_case(o);
  const Trajectory tr = simulate_truth(c, draw_run(c, 1, 0));
  const CoarseResult r = coarse_align(CoarseSetup::of(c), tr.meas);
  BOOST_REQUIRE(!r.history_C_p_n.empty());
  BOOST_TEST(std::abs(r.history_t_s.back() - c.timing.coarse_duration_s) < 1e-12);
  BOOST_TEST((r.history_C_p_n.back() - r.C_p_n_end).norm() < 1e-12);
}
