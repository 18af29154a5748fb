#include "fine.hpp"

#include <cmath>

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

Mat9 FilterTransition::Phi() const {
  Mat9 F = Mat9::Identity();
  F.block<3, 3>(kPhi, kPhi) = A;
  F.block<3, 3>(kPhi, kDrift) = G;
  return F;
}

Mat9 FilterTransition::Qd() const {
  Mat9 Q = Mat9::Zero();
  Q.block<3, 3>(kPhi, kPhi) = Q_pp;
  Q.block<3, 3>(kPhi, kDrift) = Q_pd;
  Q.block<3, 3>(kDrift, kPhi) = Q_pd.transpose();
  Q.block<3, 3>(kDrift, kDrift) = Q_dd;
  Q.block<3, 3>(kAccBias, kAccBias) = Q_kk;
  return Q;
}

void FilterTransition::append(const PeriodTransition& k, double sigma_g, double q_drift,
                              double q_bias, double T) {
  // Phi_k Qd Phi_k^T by blocks (Phi_k = [[A, Gamma, 0], [0, I, 0], [0, 0, I]]); the
  // phi-D and D-D blocks are identically zero unless the drift is a random walk.
  if (q_drift > 0.0 || Q_dd.any()) {
    const Mat3 AQpd = k.A * Q_pd;
    Q_pp = k.A * Q_pp * k.A.transpose() + AQpd * k.Gamma.transpose() +
           k.Gamma * AQpd.transpose() + k.Gamma * Q_dd * k.Gamma.transpose();
    Q_pd = AQpd + k.Gamma * Q_dd;
    Q_dd += (q_drift * T) * Mat3::Identity();
  } else {
    Q_pp = k.A * Q_pp * k.A.transpose();
  }
  // + Qd_k of this period: held gyro noise enters like the drift, through Gamma.
  Q_pp += (sigma_g * sigma_g) * k.Gamma * k.Gamma.transpose();
  Q_kk += (q_bias * T) * Mat3::Identity();
  G = k.A * G + k.Gamma;
  A = k.A * A;
}

Mat9 initial_covariance(const FineSpec& f, const Mat3& C_c_n) {
  Mat9 P = Mat9::Zero();
  const Vec3 s_n(f.P0_level_sigma_rad, f.P0_azimuth_sigma_rad, f.P0_level_sigma_rad);
  P.block<3, 3>(kPhi, kPhi) = C_c_n.transpose() * Mat3(s_n.cwiseAbs2().asDiagonal()) * C_c_n;
  P.block<3, 3>(kDrift, kDrift) = f.P0_drift_sigma_rad_per_s.cwiseAbs2().asDiagonal();
  P.block<3, 3>(kAccBias, kAccBias) = f.P0_acc_bias_sigma_mps2.cwiseAbs2().asDiagonal();
  return P;
}

Mat39 measurement_jacobian(const Vec3& g_c) {
  Mat39 H = Mat39::Zero();
  H.block<3, 3>(0, kPhi) = skew(g_c);
  H.block<3, 3>(0, kAccBias) = Mat3::Identity();
  return H;
}

void ekf_predict(Vec9& x, Mat9& P, const FilterTransition& ft) {
  // Phi = I except its top block row [A, G, 0]: only the phi rows/columns change.
  x.segment<3>(kPhi) = ft.A * x.segment<3>(kPhi) + ft.G * x.segment<3>(kDrift);
  // Rows: (Phi P)_phi = A P_phi,: + G P_D,:
  const Eigen::Matrix<double, 3, kStates> top =
      ft.A * P.middleRows<3>(kPhi) + ft.G * P.middleRows<3>(kDrift);
  P.middleRows<3>(kPhi) = top;
  // Columns: (Phi P Phi^T)_:,phi = (Phi P)_:,phi A^T + (Phi P)_:,D G^T
  const Eigen::Matrix<double, kStates, 3> left =
      P.middleCols<3>(kPhi) * ft.A.transpose() + P.middleCols<3>(kDrift) * ft.G.transpose();
  P.middleCols<3>(kPhi) = left;
  P.block<3, 3>(kPhi, kPhi) += ft.Q_pp;
  P.block<3, 3>(kPhi, kDrift) += ft.Q_pd;
  P.block<3, 3>(kDrift, kPhi) += ft.Q_pd.transpose();
  P.block<3, 3>(kDrift, kDrift) += ft.Q_dd;
  P.block<3, 3>(kAccBias, kAccBias) += ft.Q_kk;
  P = 0.5 * (P + P.transpose()).eval();
}

bool ekf_update(Vec9& x, Mat9& P, const Eigen::Vector3d& z, const Mat39& H, const Mat3& R,
                double* nis) {
  const Mat39 HP = H.lazyProduct(P);
  const Mat3 S = HP.lazyProduct(H.transpose()) + R;
  Eigen::LLT<Mat3> llt(S);
  if (llt.info() != Eigen::Success) return false;
  // K = P H^T S^-1 = (S^-1 H P)^T, P symmetric.
  const Eigen::Matrix<double, kStates, 3> K = llt.solve(HP).transpose();
  const Eigen::Vector3d innovation = z - H * x;
  if (nis) *nis = innovation.dot(llt.solve(innovation));
  x += K * innovation;
  // Joseph form P = (I - K H) P (I - K H)^T + K R K^T, evaluated by association:
  // M = (I - K H) P = P - K (H P);  M (I - K H)^T = M - (M H^T) K^T.
  const Mat9 M = P - K.lazyProduct(HP);
  const Eigen::Matrix<double, kStates, 3> MHt = M.lazyProduct(H.transpose());
  P = M - MHt.lazyProduct(K.transpose()) + K.lazyProduct(R).eval().lazyProduct(K.transpose());
  P = 0.5 * (P + P.transpose()).eval();
  return true;
}

FineResult fine_align(const Case& c, const Trajectory& traj, const Mat3& C_c_i_start,
                      const RunDraws& truth) {
  FineResult res;
  fine_align(c, traj, C_c_i_start, truth, res);
  return res;
}

void fine_align(const Case& c, const Trajectory& traj, const Mat3& C_c_i_start,
                const RunDraws& truth, FineResult& res) {
  const auto& f = c.fine;
  const double T = c.timing.torque_period_s;
  const int Kc = c.coarse_periods();
  const int per = c.periods_per_filter();
  const int E = c.filter_epochs();
  const Vec3 f_n = f_static_n(traj.g_mps2);
  const bool mean_sample = c.accelerometer.sample == SampleKind::kPeriodMean;

  res.epochs.clear();
  res.diverged = false;
  res.reason.clear();
  res.epochs.reserve(E);
  Mat3 C_c_i = C_c_i_start;
  Vec3 d_fb = Vec3::Zero();  // drift fed back into the computed frame
  Vec9 x = Vec9::Zero();     // §4.1: initial estimates 0 (phi from the coarse result)
  Mat9 P = initial_covariance(f, C_i_n(c.site, c.timing.coarse_duration_s) * C_c_i);
  const Mat3 R = f.R_sigma_mps2 * f.R_sigma_mps2 * Mat3::Identity();
  const Mat3 Cen = C_e_n(c.site);
  Vec3 w_cached = Vec3::Zero();
  PeriodTransition pt_cached;
  Mat3 step_cached = Mat3::Identity();

  // Schedules hold a rate for many periods: the transition of a filter period whose
  // torque periods all have the cached rate is the cached composition.
  FilterTransition ft_cached;
  bool ft_valid = false;
  for (int j = 1; j <= E; ++j) {
    const int k0 = Kc + (j - 1) * per + 1, k1 = Kc + j * per;
    bool constant = true;
    for (int k = k0; k <= k1; ++k) constant = constant && (traj.w_cmd_p[k - 1] + d_fb) == w_cached;
    const bool reuse = ft_valid && constant && j > 1;
    FilterTransition ft;
    Mat3 C_c_i_period_start = C_c_i;
    Vec3 w_last = Vec3::Zero();
    for (int k = k0; k <= k1; ++k) {
      const Vec3 w = traj.w_cmd_p[k - 1] + d_fb;  // the computed frame's rate
      if (k == Kc + 1 || w != w_cached) {
        w_cached = w;
        pt_cached = period_transition(w, T);
        step_cached = pt_cached.A.transpose();  // exp([w x] T)
      }
      C_c_i_period_start = C_c_i;
      C_c_i = C_c_i * step_cached;
      if (!reuse)
        ft.append(pt_cached, f.Q_gyro_noise_sigma_rad_per_s, f.Q_drift_rw_psd,
                  f.Q_acc_bias_rw_psd, T);
      w_last = w;
    }
    if (reuse) {
      ft = ft_cached;
    } else {
      // Valid for reuse only if every torque period had the rate now cached.
      bool all_same = true;
      for (int k = k0; k <= k1; ++k) all_same = all_same && (traj.w_cmd_p[k - 1] + d_fb) == w_cached;
      ft_cached = ft;
      ft_valid = all_same;
    }
    ekf_predict(x, P, ft);

    const int k_e = Kc + j * per;  // sample at the epoch
    const double t_e = k_e * T;
    Vec3 g_c;
    Mat39 H;
    if (!mean_sample) {
      g_c = ((Cen * C_i_e(t_e)) * C_c_i).transpose() * f_n;
      H = measurement_jacobian(g_c);
    } else {
      // Period mean over (t_e - T, t_e]: quadrature of the computer's own model, phi at
      // the nodes expressed through phi(t_e) (docs/algorithm.md §6).
      g_c.setZero();
      H.setZero();
      H.block<3, 3>(0, kAccBias) = Mat3::Identity();
      for (int q = 0; q < 5; ++q) {
        const double tau = kGauss5Nodes[q] * T;
        const double dt = T - tau;
        const Mat3 C = C_c_i_period_start * exp_so3(w_last * tau);
        const Vec3 g_q = ((Cen * C_i_e(t_e - dt)) * C).transpose() * f_n;
        const Mat3 back = exp_so3(w_last * dt);  // A(tau -> t_e)^-1
        const PeriodTransition pq = period_transition(w_last, dt);
        g_c += kGauss5Weights[q] * g_q;
        H.block<3, 3>(0, kPhi) += kGauss5Weights[q] * skew(g_q) * back;
        H.block<3, 3>(0, kDrift) -= kGauss5Weights[q] * skew(g_q) * back * pq.Gamma;
      }
    }
    const Vec3 z = traj.f_meas_p[k_e - 1] - g_c;  // Eq 19
    FineEpoch ep;
    ep.t_s = t_e;
    if (!ekf_update(x, P, z, H, R)) {
      res.diverged = true;
      res.reason = "innovation covariance not positive definite at t = " + std::to_string(t_e) + " s";
      break;
    }
    ep.x = x;
    ep.x.segment<3>(kDrift) += d_fb;
    // Closed loop (Eq 21 in its consistent p-side form): C_c_i <- C_c_i exp([phi x]).
    C_c_i = C_c_i * exp_so3(f.feedback_sign * x.segment<3>(kPhi));
    x.segment<3>(kPhi).setZero();
    if (f.feedback_drift) {
      d_fb += x.segment<3>(kDrift);
      x.segment<3>(kDrift).setZero();
    }

    ep.C_c_n = (Cen * C_i_e(t_e)) * C_c_i;
    ep.sigma = P.diagonal().cwiseMax(0.0).cwiseSqrt();
    const Mat3 P_n = ep.C_c_n * P.block<3, 3>(kPhi, kPhi) * ep.C_c_n.transpose();
    ep.abg_sigma = P_n.diagonal().cwiseMax(0.0).cwiseSqrt();
    // Errors against the truth (never used by the filter).
    const Mat3& C_p_n_true = traj.C_p_n[k_e];
    ep.abg = attitude_error_n(ep.C_c_n, C_p_n_true);
    ep.drift_error = truth.errors.k_g0 - ep.x.segment<3>(kDrift);
    ep.bias_error = truth.errors.K_a0 - ep.x.segment<3>(kAccBias);
    Vec9 e;
    e.segment<3>(kPhi) = log_so3(C_c_i.transpose() * (Cen * C_i_e(t_e)).transpose() * C_p_n_true);
    e.segment<3>(kDrift) = ep.drift_error;
    e.segment<3>(kAccBias) = ep.bias_error;
    Eigen::LLT<Mat9> llt(P);
    ep.nees = e.dot(llt.solve(e));
    res.epochs.push_back(ep);
    if (!x.allFinite() || !P.allFinite() || !ep.abg.allFinite() ||
        ep.abg.cwiseAbs().maxCoeff() > 0.1) {
      res.diverged = true;
      res.reason = "attitude error beyond 0.1 rad (small-angle model broken) at t = " +
                   std::to_string(t_e) + " s";
      break;
    }
  }
}

}  // namespace platalign
