#include "fine_model.hpp"

#include <cmath>

#include "earth.hpp"
#include "quadrature.hpp"

namespace platalign {

PeriodTransition period_transition(const Vec3& w, double T) {
  PeriodTransition t;
  const Mat3 W = skew(w);
  t.A = exp_so3(-w * T);
  const double wn = w.norm();
  const double th = wn * T;
  if (th < 1e-4) {
    // Series of the closed form below (error < 1e-17 T).
    t.Gamma = T * Mat3::Identity() - (T * T / 2.0) * W + (T * T * T / 6.0) * W * W;
  } else {
    // int_0^T exp(-[w x] s) ds = T I - (1 - cos th)/|w|^2 [w x] + (th - sin th)/|w|^3 [w x]^2
    t.Gamma = T * Mat3::Identity() - ((1.0 - std::cos(th)) / (wn * wn)) * W +
              ((th - std::sin(th)) / (wn * wn * wn)) * W * W;
  }
  return t;
}

ProcessNoise ProcessNoise::of(const FineSpec& f) {
  return {f.Q_gyro_noise_sigma_rad_per_s, f.Q_drift_rw_psd, f.Q_acc_bias_rw_psd};
}

StateMat period_phi(const PeriodTransition& k) {
  StateMat F = StateMat::Identity();
  F.block<3, 3>(kPhi, kPhi) = k.A;
  F.block<3, 3>(kPhi, kDrift) = k.Gamma;
  return F;
}

StateMat period_noise(const PeriodTransition& k, const ProcessNoise& q, double T) {
  StateMat Q = StateMat::Zero();
  // Held gyro noise enters like the drift, through Gamma.
  Q.block<3, 3>(kPhi, kPhi) = (q.sigma_g * q.sigma_g) * k.Gamma * k.Gamma.transpose();
  Q.block<3, 3>(kDrift, kDrift) = (q.q_drift * T) * Mat3::Identity();
  Q.block<3, 3>(kAccBias, kAccBias) = (q.q_bias * T) * Mat3::Identity();
  return Q;
}

StateMat FilterTransition::Phi() const {
  StateMat F = StateMat::Identity();
  F.block<3, 3>(kPhi, kPhi) = A;
  F.block<3, 3>(kPhi, kDrift) = G;
  return F;
}

void FilterTransition::append(const PeriodTransition& k, const ProcessNoise& q, double T) {
  auto Q_pp = Qd_.block<3, 3>(kPhi, kPhi);
  auto Q_pd = Qd_.block<3, 3>(kPhi, kDrift);
  auto Q_dp = Qd_.block<3, 3>(kDrift, kPhi);
  auto Q_dd = Qd_.block<3, 3>(kDrift, kDrift);
  auto Q_kk = Qd_.block<3, 3>(kAccBias, kAccBias);
  // Phi_k Qd Phi_k^T by blocks (Phi_k = [[A, Gamma, 0], [0, I, 0], [0, 0, I]]); the
  // phi-D and D-D blocks are identically zero unless the drift is a random walk.
  if (q.q_drift > 0.0 || Q_dd.any()) {
    const Mat3 AQpd = k.A * Q_pd;
    const Mat3 pp = k.A * Q_pp * k.A.transpose() + AQpd * k.Gamma.transpose() +
                    k.Gamma * AQpd.transpose() + k.Gamma * Q_dd * k.Gamma.transpose();
    const Mat3 pd = AQpd + k.Gamma * Q_dd;
    Q_pp = pp;
    Q_pd = pd;
    Q_dp = pd.transpose();
    Q_dd += (q.q_drift * T) * Mat3::Identity();
  } else {
    const Mat3 pp = k.A * Q_pp * k.A.transpose();
    Q_pp = pp;
  }
  // + Qd_k of this period: held gyro noise enters like the drift, through Gamma.
  Q_pp += (q.sigma_g * q.sigma_g) * k.Gamma * k.Gamma.transpose();
  Q_kk += (q.q_bias * T) * Mat3::Identity();
  G = k.A * G + k.Gamma;
  A = k.A * A;
}

MeasJacobian measurement_jacobian(const Vec3& g_c) {
  MeasJacobian H = MeasJacobian::Zero();
  H.block<3, 3>(0, kPhi) = skew(g_c);
  H.block<3, 3>(0, kAccBias) = Mat3::Identity();
  return H;
}

MeasurementModel instantaneous_measurement(const Mat3& C_c_n, const Vec3& f_n) {
  MeasurementModel m;
  m.f_pred_p = C_c_n.transpose() * f_n;
  m.H = measurement_jacobian(m.f_pred_p);
  return m;
}

MeasurementModel period_mean_measurement(const Mat3& C_e_n, const Mat3& C_c_i_start, const Vec3& w,
                                         double t_e, double T, const Vec3& f_n) {
  MeasurementModel m;
  m.H.block<3, 3>(0, kAccBias) = Mat3::Identity();
  for (std::size_t q = 0; q < kGauss5Nodes.size(); ++q) {
    const double tau = kGauss5Nodes[q] * T;
    const double dt = T - tau;
    const Mat3 C = C_c_i_start * exp_so3(w * tau);
    const Vec3 g_q = ((C_e_n * C_i_e(t_e - dt)) * C).transpose() * f_n;
    const Mat3 back = exp_so3(w * dt);  // A(tau -> t_e)^-1
    const PeriodTransition pq = period_transition(w, dt);
    m.f_pred_p += kGauss5Weights[q] * g_q;
    m.H.block<3, 3>(0, kPhi) += kGauss5Weights[q] * skew(g_q) * back;
    m.H.block<3, 3>(0, kDrift) -= kGauss5Weights[q] * skew(g_q) * back * pq.Gamma;
  }
  return m;
}

StateMat initial_covariance(const FineSpec& f, const Mat3& C_c_n) {
  StateMat P = StateMat::Zero();
  const Vec3 s_n(f.P0_level_sigma_rad, f.P0_azimuth_sigma_rad, f.P0_level_sigma_rad);
  P.block<3, 3>(kPhi, kPhi) = C_c_n.transpose() * Mat3(s_n.cwiseAbs2().asDiagonal()) * C_c_n;
  P.block<3, 3>(kDrift, kDrift) = f.P0_drift_sigma_rad_per_s.cwiseAbs2().asDiagonal();
  P.block<3, 3>(kAccBias, kAccBias) = f.P0_acc_bias_sigma_mps2.cwiseAbs2().asDiagonal();
  return P;
}

Mat3 measurement_covariance(const FineSpec& f) {
  return f.R_sigma_mps2 * f.R_sigma_mps2 * Mat3::Identity();
}

}  // namespace platalign
