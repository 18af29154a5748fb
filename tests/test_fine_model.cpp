#define BOOST_TEST_MODULE fine_model
// Unit tests of src/fine_model.hpp: the error-state layout, the exact discretisation,
// the measurement models and P0/R, against closed forms, independent recursions and
// numerical differences.
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <set>
#include <string>

#include "earth.hpp"
#include "fine_model.hpp"
#include "rng.hpp"
#include "units.hpp"

using namespace platalign;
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

}  // namespace

// The layout is contiguous, covers the state, names each block once, has one
// attitude block.
BOOST_AUTO_TEST_CASE(state_layout_is_consistent) {
  int next = 0, attitude = 0;
  std::set<std::string> ids;
  for (const StateBlock& b : kStateLayout) {
    BOOST_TEST(b.offset == next);
    BOOST_TEST(b.size >= 1);
    BOOST_TEST(b.size <= static_cast<int>(kAxisNames.size()));
    BOOST_TEST(b.unit_si > 0.0);
    BOOST_TEST(ids.insert(b.id).second, "block id " << b.id << " used twice");
    next += b.size;
    attitude += b.attitude ? 1 : 0;
  }
  BOOST_TEST(next == kStates);
  BOOST_TEST(attitude == 1);
}

// The discretisation equals the matrix exponential of Eq 20's system.
BOOST_AUTO_TEST_CASE(transition_equals_matrix_exponential) {
  for (const Vec3& w : std::vector<Vec3>{Vec3(0.0, 0.1047, 0.0), Vec3(0.3, -0.2, 0.5),
                                         Vec3(1e-7, 0.0, 2e-7), Vec3(0.0, 0.0, 0.0)}) {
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

// Composing N torque periods of one rate equals one period of N T (Phi exactly), and
// the recursive Qd equals the explicit sum over the periods of Phi(k..N) Qd_k Phi(k..N)^T.
BOOST_AUTO_TEST_CASE(filter_period_composition) {
  const Vec3 w(0.02, 0.1047, -0.01);
  const double T = 0.1;
  const int N = 10;
  const ProcessNoise q{1e-8, 1e-14, 1e-12};
  FilterTransition ft;
  for (int k = 0; k < N; ++k) ft.append(period_transition(w, T), q, T);
  const StateMat Phi_NT = period_phi(period_transition(w, N * T));
  BOOST_TEST((ft.Phi() - Phi_NT).cwiseAbs().maxCoeff() < 1e-13);
  const StateMat F = period_phi(period_transition(w, T));
  const StateMat Qk = period_noise(period_transition(w, T), q, T);
  StateMat sum = StateMat::Zero();
  for (int k = 1; k <= N; ++k) {
    StateMat after = StateMat::Identity();  // Phi of the periods after k
    for (int i = k + 1; i <= N; ++i) after = F * after;
    sum += after * Qk * after.transpose();
  }
  BOOST_TEST((ft.Qd() - sum).cwiseAbs().maxCoeff() < 1e-12 * sum.cwiseAbs().maxCoeff());
  BOOST_TEST(ft.Qd()(kDrift, kDrift) == N * q.q_drift * T, boost::test_tools::tolerance(1e-12));
}

// The period-mean model of a still computed frame equals the instantaneous one up to the
// earth's turn within the period, and its Jacobian has the same phi and K_a0 columns to
// first order in w T; with rotation its D_F column is -[g x] Gamma-weighted (non-zero).
BOOST_AUTO_TEST_CASE(period_mean_measurement_limits) {
  Site site;
  site.latitude_rad = 28.2 * u::deg;
  const Mat3 Cen = C_e_n(site);
  const Vec3 f_n = f_static_n(9.79);
  const Mat3 C_c_i = (Cen * C_i_e(9.9)).transpose() * exp_so3(Vec3(0.1, 0.2, -0.3));
  const double t_e = 10.0, T = 0.1;
  const MeasurementModel still = period_mean_measurement(Cen, C_c_i, Vec3::Zero(), t_e, T, f_n);
  const MeasurementModel inst = instantaneous_measurement(Cen * C_i_e(t_e) * C_c_i, f_n);
  // Earth rate over 0.1 s moves g_c by ~ g Omega T / 2 ~ 3.6e-5 m/s^2.
  BOOST_TEST((still.f_pred_p - inst.f_pred_p).norm() < 1e-4);
  BOOST_TEST((still.H.block<3, 3>(0, kPhi) - inst.H.block<3, 3>(0, kPhi)).cwiseAbs().maxCoeff() <
             1e-4);
  BOOST_TEST((still.H.block<3, 3>(0, kAccBias) - Mat3::Identity()).norm() == 0.0);
  // D_F column: -mean over the period of [g x] Gamma(t_e - tau) ~ -[g x] T/2.
  const Mat3 expected = -skew(inst.f_pred_p) * (T / 2.0);
  BOOST_TEST((still.H.block<3, 3>(0, kDrift) - expected).cwiseAbs().maxCoeff() <
             1e-3 * expected.cwiseAbs().maxCoeff());
}

// P0: the level and azimuth sigmas are given in n axes and rotated into c.
BOOST_AUTO_TEST_CASE(initial_covariance_in_n_axes) {
  FineSpec f;
  f.P0_level_sigma_rad = 10 * u::arcsec;
  f.P0_azimuth_sigma_rad = 100 * u::arcsec;
  f.P0_drift_sigma_rad_per_s = Vec3::Constant(0.003 * u::deg_per_h);
  f.P0_acc_bias_sigma_mps2 = Vec3(10, 20, 30) * u::micro_g;
  f.R_sigma_mps2 = 0.1 * u::micro_g;
  const Mat3 C_c_n = exp_so3(Vec3(0.4, -1.2, 0.3));
  const StateMat P = initial_covariance(f, C_c_n);
  const Mat3 P_n = C_c_n * P.block<3, 3>(kPhi, kPhi) * C_c_n.transpose();
  BOOST_TEST(std::sqrt(P_n(0, 0)) / u::arcsec == 10.0, boost::test_tools::tolerance(1e-10));
  BOOST_TEST(std::sqrt(P_n(1, 1)) / u::arcsec == 100.0, boost::test_tools::tolerance(1e-10));
  BOOST_TEST(std::abs(P_n(0, 1)) < 1e-12 * P_n(1, 1));
  BOOST_TEST(std::sqrt(P(kAccBias + 2, kAccBias + 2)) / u::micro_g == 30.0,
             boost::test_tools::tolerance(1e-12));
  BOOST_TEST((P.block<3, 3>(kPhi, kDrift).norm() == 0.0));
  BOOST_TEST(measurement_covariance(f)(1, 1) == f.R_sigma_mps2 * f.R_sigma_mps2);
}
