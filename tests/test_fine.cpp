#define BOOST_TEST_MODULE fine
#include <boost/test/unit_test.hpp>

#include <cmath>

#include "alignment.hpp"
#include "support/cases.hpp"
#include "units.hpp"

using namespace platalign;
using nlohmann::json;
namespace u = units;

namespace {

/// exp of a general matrix by scaling and squaring of the Taylor series (for tests).
template <typename M>
M expm(const M& A) {
  int s = 0;
  double n = A.cwiseAbs().rowwise().sum().maxCoeff();
  while (n > 0.5) {
    n /= 2;
    ++s;
  }
  const M B = A / std::pow(2.0, s);
  M term = M::Identity(), sum = M::Identity();
  for (int k = 1; k < 30; ++k) {
    term = term * B / static_cast<double>(k);
    sum += term;
  }
  for (int i = 0; i < s; ++i) sum = sum * sum;
  return sum;
}

/// Baseline physics on a level platform (p = n at t0) with chosen D_F, K_a0; no noise.
json deterministic(const Vec3& drift_deg_per_h, const Vec3& bias_ug, const json& fine_schedule) {
  json o = test::errors_off();
  o["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 310.0}};
  o["accelerometer"]["bias_ug"] = {{"enabled", true}, {"mean", {bias_ug(0), bias_ug(1), bias_ug(2)}}, {"sigma", 0.0}};
  o["gyro"]["drift_bias_deg_per_h"] = {{"enabled", true}, {"mean", {drift_deg_per_h(0), drift_deg_per_h(1), drift_deg_per_h(2)}}, {"sigma", 0.0}};
  o["schedule"]["fine"] = fine_schedule;
  o["initial_attitude"] = {{"level_half_range_deg", 0.0}, {"azimuth_half_range_deg", 0.0}};
  o["coarse"] = {{"solver", "triad"}};
  return o;
}

}  // namespace

// The discretisation equals the matrix exponential of Eq 20's system.
BOOST_AUTO_TEST_CASE(transition_equals_matrix_exponential) {
  for (const Vec3& w : std::vector<Vec3>{Vec3(0.0, 0.1047, 0.0), Vec3(0.3, -0.2, 0.5), Vec3(1e-7, 0.0, 2e-7), Vec3(0.0, 0.0, 0.0)}) {
    const double T = 0.1;
    Eigen::Matrix<double, 6, 6> F = Eigen::Matrix<double, 6, 6>::Zero();
    F.block<3, 3>(0, 0) = -skew(w);  // Eq 18: phi' = -[w x] phi + D_F
    F.block<3, 3>(0, 3) = Mat3::Identity();
    const Eigen::Matrix<double, 6, 6> E = expm(Eigen::Matrix<double, 6, 6>(F * T));
    const PeriodTransition pt = period_transition(w, T);
    BOOST_TEST((pt.A - E.block<3, 3>(0, 0)).cwiseAbs().maxCoeff() < 1e-14);
    BOOST_TEST((pt.Gamma - E.block<3, 3>(0, 3)).cwiseAbs().maxCoeff() < 1e-15);
  }
}

// The linear model against the nonlinear kinematics it linearises.
// C_c turns at w, C_p at w + D; phi(T) = log(C_c^T C_p) must equal A phi0 + Gamma D to
// second order in the small quantities.
BOOST_AUTO_TEST_CASE(transition_matches_nonlinear_kinematics) {
  const Vec3 w(0.02, 0.1, -0.05);
  const double T = 0.1;
  const Vec3 phi0(2e-5, -1e-5, 3e-5);
  const Vec3 D(1e-6, -2e-6, 5e-7);  // large drifts so that the check has teeth
  const Mat3 C_c0 = exp_so3(Vec3(0.3, 0.2, 0.1));
  const Mat3 C_p0 = C_c0 * exp_so3(phi0);
  const Mat3 C_c1 = C_c0 * exp_so3(w * T);
  const Mat3 C_p1 = C_p0 * exp_so3((w + D) * T);
  const Vec3 phi1 = log_so3(C_c1.transpose() * C_p1);
  const PeriodTransition pt = period_transition(w, T);
  const Vec3 lin = pt.A * phi0 + pt.Gamma * D;
  // Second-order terms ~ |phi0| |D| T + |D T|^2 ~ 1e-11; demand 1e-10.
  BOOST_TEST((phi1 - lin).norm() < 1e-10);
  BOOST_TEST((phi1 - phi0).norm() > 1e-7);  // the map does something
}

// Analytic measurement Jacobian vs central differences of the
// nonlinear measurement z(phi, K) = exp(-[phi x]) g_c + K - g_c.
BOOST_AUTO_TEST_CASE(measurement_jacobian_numerical) {
  const Vec3 g_c = 9.79 * Vec3(0.1, 0.98, -0.17).normalized();
  const MeasJacobian H = measurement_jacobian(g_c);
  MeasJacobian Hn = MeasJacobian::Zero();
  const double h = 1e-6;
  auto z = [&](const StateVec& x) -> Vec3 {
    return exp_so3(-x.segment<3>(kPhi)) * g_c + x.segment<3>(kAccBias) - g_c;
  };
  for (int i = 0; i < kStates; ++i) {
    StateVec xp = StateVec::Zero(), xm = StateVec::Zero();
    xp(i) = h;
    xm(i) = -h;
    Hn.col(i) = (z(xp) - z(xm)) / (2 * h);
  }
  // Central differences: truncation ~ g h^2 ~ 1e-11, rounding ~ g eps / h ~ 1e-9.
  BOOST_TEST((H - Hn).cwiseAbs().maxCoeff() < 1e-8);
}

// The Joseph update equals the textbook update for the optimal gain, and keeps P symmetric.
BOOST_AUTO_TEST_CASE(joseph_update_equals_standard_form) {
  Rng rng(8);
  Eigen::Matrix<double, 9, 9> L = Eigen::Matrix<double, 9, 9>::Zero();
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j <= i; ++j) L(i, j) = rng.normal() + (i == j ? 3.0 : 0.0);
  StateMat P = L * L.transpose();
  const MeasJacobian H = measurement_jacobian(Vec3(0.5, 9.7, 0.3));
  const Mat3 R = 0.04 * Mat3::Identity();
  StateVec x = StateVec::Zero();
  const Vec3 z(0.1, -0.2, 0.05);
  StateMat P_std = P;
  {
    const Mat3 S = H * P * H.transpose() + R;
    const Eigen::Matrix<double, 9, 3> K = P * H.transpose() * S.inverse();
    P_std = (StateMat::Identity() - K * H) * P;
  }
  StateVec x1 = x;
  BOOST_REQUIRE(ekf_update(x1, P, z, H, R));
  BOOST_TEST((P - P_std).cwiseAbs().maxCoeff() < 1e-10 * P_std.cwiseAbs().maxCoeff());
  BOOST_TEST((P - P.transpose()).cwiseAbs().maxCoeff() == 0.0);
}

// Predict by blocks equals the dense Phi P Phi^T + Qd.
BOOST_AUTO_TEST_CASE(block_predict_equals_dense) {
  FilterTransition ft;
  for (int k = 0; k < 10; ++k)
    ft.append(period_transition(Vec3(0.01 * k, 0.1, -0.02), 0.1), 1e-8, 1e-14, 1e-12, 0.1);
  Rng rng(4);
  Eigen::Matrix<double, 9, 9> L;
  for (int i = 0; i < 81; ++i) L(i) = rng.normal();
  StateMat P = L * L.transpose();
  StateVec x;
  for (int i = 0; i < 9; ++i) x(i) = rng.normal();
  const StateMat P_dense = ft.Phi() * P * ft.Phi().transpose() + ft.Qd();
  const StateVec x_dense = ft.Phi() * x;
  ekf_predict(x, P, ft);
  BOOST_TEST((P - P_dense).cwiseAbs().maxCoeff() < 1e-12 * P_dense.cwiseAbs().maxCoeff());
  BOOST_TEST((x - x_dense).cwiseAbs().maxCoeff() < 1e-14);
}

// A static fine phase leaves the azimuth at the drift limit; torquing
// drives it below 20".
BOOST_AUTO_TEST_CASE(static_schedule_is_drift_limited_rotation_is_not) {
  const double L = 28.2 * u::deg;
  const Vec3 drift(0.0, 0.0, 0.01);  // east drift (p = n)
  const double limit = -0.01 * u::deg_per_h / (kOmegaIe * std::cos(L));  // -155.6"
  const Case cs = test::make_case(deterministic(drift, Vec3(20, 0, -20), {{"preset", "static"}}));
  const RunResult rs = run_alignment(cs, 1, 0);
  BOOST_REQUIRE(rs.ok);
  const double beta_static = rs.score.fine.back().abg(1);
  BOOST_TEST_MESSAGE("static: beta coarse " << rs.score.coarse_abg(1) / u::arcsec << "\", fine end "
                     << beta_static / u::arcsec << "\", drift limit " << limit / u::arcsec << "\"");
  // The filter cannot separate the drift from the azimuth: the error stays at the limit
  // (within 10 %: the slow earth-rate modulation over 300 s barely helps).
  BOOST_TEST(std::abs(beta_static / limit - 1.0) < 0.10);

  const Case cr = test::make_case(deterministic(drift, Vec3(20, 0, -20),
                                                {{"preset", "single_axis"}, {"axis", "y"}, {"rate_deg_per_s", 6.0}}));
  const RunResult rr = run_alignment(cr, 1, 0);
  BOOST_REQUIRE(rr.ok);
  const double beta_rot = rr.score.fine.back().abg(1);
  BOOST_TEST_MESSAGE("rotating: beta fine end " << beta_rot / u::arcsec << "\"");
  BOOST_TEST(std::abs(beta_rot) < 20.0 * u::arcsec);
  BOOST_TEST(std::abs(beta_rot) < 0.05 * std::abs(beta_static));
  // Rotation about (near) up leaves the horizontal drift unobservable: in steady state it
  // holds a constant phi = -(w x D)/|w|^2 in p axes (0.1" here), which the accelerometer
  // bias state mimics exactly. Its attitude effect stays bounded by |D|/|w|.
  const double dz_single = rr.score.fine.back().error(kDrift + 2);
  BOOST_TEST_MESSAGE("single axis y: east drift error " << dz_single / u::deg_per_h << " deg/h of 0.01");
  BOOST_TEST(std::abs(dz_single) > 0.5 * 0.01 * u::deg_per_h);
  BOOST_TEST(rr.score.fine.back().abg.norm() < 2.0 * 0.01 * u::deg_per_h / (6.0 * u::deg_per_s));
  // A three-axis sequence modulates every component: the drift becomes observable.
  const Case cm = test::make_case(deterministic(drift, Vec3(20, 0, -20),
                                                {{"preset", "multi_axis"}, {"axes", {"y", "x", "z"}},
                                                 {"rate_deg_per_s", 6.0}, {"segment_s", 60.0}}));
  const RunResult rm = run_alignment(cm, 1, 0);
  BOOST_REQUIRE(rm.ok);
  const double dz_multi = rm.score.fine.back().error(kDrift + 2);
  BOOST_TEST_MESSAGE("multi axis: east drift error " << dz_multi / u::deg_per_h << " deg/h of 0.01");
  BOOST_TEST(std::abs(dz_multi) < 0.1 * 0.01 * u::deg_per_h);
}

// Feedback sign convention (docs/conventions.md, Eq 21): the consistent feedback (Eq 21 on
// the p side) shrinks the truth error; the flipped sign makes it grow.
BOOST_AUTO_TEST_CASE(feedback_sign_convention) {
  json o = deterministic(Vec3(0.003, -0.002, 0.004), Vec3(10, -5, 8),
                         {{"preset", "single_axis"}, {"axis", "y"}, {"rate_deg_per_s", 6.0}});
  o["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 70.0}};
  const Case good = test::make_case(o);
  o["fine"] = {{"feedback_sign", -1}};
  const Case flipped = test::make_case(o);
  const RunResult rg = run_alignment(good, 1, 0);
  const RunResult rf = run_alignment(flipped, 1, 0);
  BOOST_REQUIRE(rg.ok);
  const double e0 = rg.score.coarse_abg.norm();
  const double eg = rg.score.fine.back().abg.norm();
  // The flipped loop diverges (recorded as a failed run) or ends far worse.
  const double ef = rf.score.fine.empty() ? 1.0 : rf.score.fine.back().abg.norm();
  BOOST_TEST_MESSAGE("coarse " << e0 / u::arcsec << "\"; consistent feedback " << eg / u::arcsec
                     << "\"; flipped " << ef / u::arcsec << "\" (" << (rf.ok ? "ran" : rf.failure) << ")");
  BOOST_TEST(eg < 0.1 * e0);
  BOOST_TEST(ef > e0);
}

// Drift feedback into the computed frame is equivalent to keeping it in the state.
BOOST_AUTO_TEST_CASE(drift_feedback_equivalent) {
  json o = deterministic(Vec3(0.003, -0.002, 0.004), Vec3(10, -5, 8),
                         {{"preset", "single_axis"}, {"axis", "y"}, {"rate_deg_per_s", 6.0}});
  const Case a = test::make_case(o);
  o["fine"] = {{"feedback_drift", true}};
  const Case b = test::make_case(o);
  const RunResult ra = run_alignment(a, 1, 0), rb = run_alignment(b, 1, 0);
  BOOST_REQUIRE(ra.ok);
  BOOST_REQUIRE(rb.ok);
  const Vec3 da = ra.score.fine.back().abg, db = rb.score.fine.back().abg;
  BOOST_TEST_MESSAGE("final error, drift kept " << (da / u::arcsec).transpose() << "\", fed back "
                     << (db / u::arcsec).transpose() << "\"");
  // Equivalent to first order; both small. Differences of second order (< 0.05").
  BOOST_TEST((da - db).norm() < 0.05 * u::arcsec);
}

// The period-mean measurement model: H against central differences of the nonlinear
// mean of exp(-[phi(tau) x]) g_c(tau) over the last torque period.
BOOST_AUTO_TEST_CASE(period_mean_measurement_consistent) {
  json o = deterministic(Vec3(0.003, -0.002, 0.004), Vec3(10, -5, 8),
                         {{"preset", "single_axis"}, {"axis", "y"}, {"rate_deg_per_s", 20.0}});
  o["accelerometer"]["sample"] = "period_mean";
  const Case c = test::make_case(o);
  const RunResult r = run_alignment(c, 1, 0);
  BOOST_REQUIRE(r.ok);
  // Noise-free with a fast rotation: the filter still converges as with instantaneous
  // samples (a wrong H for the mean would leave errors of (w T)^2/24 g ~ 1e-5 rad).
  const Vec3 e = r.score.fine.back().abg;
  BOOST_TEST_MESSAGE("period_mean, 20 deg/s: final error " << (e / u::arcsec).transpose() << "\"");
  BOOST_TEST(e.norm() < 1.0 * u::arcsec);
}
