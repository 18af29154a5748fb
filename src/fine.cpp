#include "fine.hpp"

#include <cmath>

namespace platalign {

const PeriodTransition& TransitionCache::period(const Vec3& w, double T) {
  if (!have_period_ || w != w_period_) {
    period_ = period_transition(w, T);
    w_period_ = w;
    have_period_ = true;
  }
  return period_;
}

void ekf_predict(StateVec& x, StateMat& P, const FilterTransition& ft) {
  // Phi = I except its phi rows [A, G, 0] (fine_model.hpp): only the phi rows/columns change.
  x.segment<3>(kPhi) = ft.A * x.segment<3>(kPhi) + ft.G * x.segment<3>(kDrift);
  // Rows: (Phi P)_phi = A P_phi,: + G P_D,:
  const Eigen::Matrix<double, 3, kStates> top =
      ft.A * P.middleRows<3>(kPhi) + ft.G * P.middleRows<3>(kDrift);
  P.middleRows<3>(kPhi) = top;
  // Columns: (Phi P Phi^T)_:,phi = (Phi P)_:,phi A^T + (Phi P)_:,D G^T
  const Eigen::Matrix<double, kStates, 3> left =
      P.middleCols<3>(kPhi) * ft.A.transpose() + P.middleCols<3>(kDrift) * ft.G.transpose();
  P.middleCols<3>(kPhi) = left;
  // + Qd, by its non-zero blocks.
  for (const int r : {kPhi, kDrift})
    for (const int c : {kPhi, kDrift}) P.block<3, 3>(r, c) += ft.Qd().block<3, 3>(r, c);
  P.block<3, 3>(kAccBias, kAccBias) += ft.Qd().block<3, 3>(kAccBias, kAccBias);
  P = 0.5 * (P + P.transpose()).eval();
}

bool ekf_update(StateVec& x, StateMat& P, const Vec3& z, const MeasJacobian& H, const Mat3& R,
                double* nis) {
  const MeasJacobian HP = H.lazyProduct(P);
  const Mat3 S = HP.lazyProduct(H.transpose()) + R;
  Eigen::LLT<Mat3> llt(S);
  if (llt.info() != Eigen::Success) return false;
  // K = P H^T S^-1 = (S^-1 H P)^T, P symmetric.
  const Eigen::Matrix<double, kStates, 3> K = llt.solve(HP).transpose();
  const Vec3 innovation = z - H * x;
  if (nis) *nis = innovation.dot(llt.solve(innovation));
  x += K * innovation;
  // Joseph form P = (I - K H) P (I - K H)^T + K R K^T, evaluated by association:
  // M = (I - K H) P = P - K (H P);  M (I - K H)^T = M - (M H^T) K^T.
  const StateMat M = P - K.lazyProduct(HP);
  const Eigen::Matrix<double, kStates, 3> MHt = M.lazyProduct(H.transpose());
  P = M - MHt.lazyProduct(K.transpose()) + K.lazyProduct(R).eval().lazyProduct(K.transpose());
  P = 0.5 * (P + P.transpose()).eval();
  return true;
}

void Feedback::apply(StateVec& x, Mat3& C_c_i) {
  C_c_i = C_c_i * exp_so3(sign * x.segment<3>(kPhi));
  x.segment<3>(kPhi).setZero();
  if (drift) {
    drift_rad_per_s += x.segment<3>(kDrift);
    x.segment<3>(kDrift).setZero();
  }
}

FineResult fine_align(const FineSetup& setup, const Measurements& meas, const Mat3& C_c_i_start) {
  FineResult res;
  fine_align(setup, meas, C_c_i_start, res);
  return res;
}

namespace {

/// Propagate the computed frame over the torque periods of filter epoch j and compose
/// the filter period's transition. Returns the rate of its last torque period and sets
/// C_c_i_last_start to the computed frame at the start of that period.
Vec3 propagate_filter_period(const Measurements& meas, int j, const Feedback& fb,
                             const ProcessNoise& q, TransitionCache& cache, Mat3& C_c_i,
                             Mat3& C_c_i_last_start, FilterTransition& ft) {
  const Timeline& tl = meas.timeline;
  const double T = tl.torque_period_s;
  const int k1 = tl.fine_epoch_period(j), k0 = k1 - tl.periods_per_filter + 1;
  bool constant = true;  // one rate over the whole filter period?
  const Vec3 w_first = meas.w_cmd_p[k0 - 1] + fb.drift_rad_per_s;
  for (int k = k0; k <= k1; ++k)
    constant = constant && (meas.w_cmd_p[k - 1] + fb.drift_rad_per_s) == w_first;
  const FilterTransition* cached = constant ? cache.filter_period(w_first) : nullptr;
  ft = cached ? *cached : FilterTransition{};
  Vec3 w = w_first;
  for (int k = k0; k <= k1; ++k) {
    w = meas.w_cmd_p[k - 1] + fb.drift_rad_per_s;  // the computed frame's rate (Eq 6-7)
    const PeriodTransition& pt = cache.period(w, T);
    C_c_i_last_start = C_c_i;
    C_c_i = C_c_i * pt.A.transpose();  // exp([w x] T)
    if (!cached) ft.append(pt, q, T);
  }
  if (constant && !cached) cache.store_filter_period(w_first, ft);
  return w;
}

}  // namespace

void fine_align(const FineSetup& setup, const Measurements& meas, const Mat3& C_c_i_start,
                FineResult& res, std::vector<FineStep>* steps) {
  const Timeline& tl = meas.timeline;
  const double T = tl.torque_period_s;
  const Vec3 f_n = f_static_n(setup.nav.g_mps2);
  const Mat3 C_e_n_site = C_e_n(setup.nav.site);
  const ProcessNoise q = ProcessNoise::of(setup.tuning);
  const Mat3 R = measurement_covariance(setup.tuning);

  res.epochs.clear();
  res.diverged = false;
  res.reason.clear();
  res.epochs.reserve(tl.fine_epochs);
  if (steps) {
    steps->clear();
    steps->reserve(tl.fine_epochs);
  }
  Mat3 C_c_i = C_c_i_start;
  StateVec x = StateVec::Zero();  // §4.1: initial estimates 0 (phi from the coarse result)
  StateMat P = initial_covariance(setup.tuning, C_i_n(setup.nav.site, tl.coarse_end_s()) * C_c_i);
  Feedback fb{setup.tuning.feedback_sign, setup.tuning.feedback_drift, Vec3::Zero()};
  TransitionCache cache;
  FilterTransition ft;

  for (int j = 1; j <= tl.fine_epochs; ++j) {
    Mat3 C_c_i_last_start;
    const Vec3 w_last = propagate_filter_period(meas, j, fb, q, cache, C_c_i, C_c_i_last_start, ft);
    ekf_predict(x, P, ft);

    const int k_e = tl.fine_epoch_period(j);
    const double t_e = tl.t(k_e);
    const MeasurementModel m =
        meas.sample == SampleKind::kInstantaneous
            ? instantaneous_measurement((C_e_n_site * C_i_e(t_e)) * C_c_i, f_n)
            : period_mean_measurement(C_e_n_site, C_c_i_last_start, w_last, t_e, T, f_n);
    const Vec3 z = meas.f_meas_p[k_e - 1] - m.f_pred_p;  // Eq 19
    if (steps) steps->push_back({ft, m.H});
    if (!ekf_update(x, P, z, m.H, R)) {
      res.diverged = true;
      res.reason =
          "innovation covariance not positive definite at t = " + std::to_string(t_e) + " s";
      return;
    }
    FineEpoch ep;
    ep.t_s = t_e;
    ep.period = k_e;
    ep.x = x;
    ep.x.segment<3>(kDrift) += fb.drift_rad_per_s;  // total drift estimate
    fb.apply(x, C_c_i);                             // Eq 21
    ep.C_c_n = (C_e_n_site * C_i_e(t_e)) * C_c_i;
    ep.C_c_i = C_c_i;
    ep.P = P;
    res.epochs.push_back(ep);
    if (!x.allFinite() || !P.allFinite()) {
      res.diverged = true;
      res.reason = "state or covariance not finite at t = " + std::to_string(t_e) + " s";
      return;
    }
  }
}

}  // namespace platalign
