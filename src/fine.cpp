#include "fine.hpp"

#include <cmath>
#include <stdexcept>

#include "fine_augmented.hpp"
#include "fine_kernel.hpp"

namespace platalign {

const PeriodTransition& TransitionCache::period(const Vec3& w, double T) {
  if (!have_period_ || w != w_period_) {
    period_ = period_transition(w, T);
    w_period_ = w;
    have_period_ = true;
  }
  return period_;
}

namespace {

static_assert(fine_kernel::N == kStates && kPhi == 0 && kDrift == 3 && kAccBias == 6,
              "fine_kernel.hpp is written for the layout [phi, D_F, K_a0]");

/// A 3x3 block row by row.
template <class M>
void rows_of(const M& m, double* out) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[3 * i + j] = m(i, j);
}

}  // namespace

void ekf_predict(StateVec& x, StateMat& P, const FilterTransition& ft) {
  fine_kernel::Transition<double> t;
  rows_of(ft.A, t.A);
  rows_of(ft.G, t.G);
  rows_of(ft.Qd().block<3, 3>(kPhi, kPhi), t.Q_pp);
  rows_of(ft.Qd().block<3, 3>(kPhi, kDrift), t.Q_pd);
  rows_of(ft.Qd().block<3, 3>(kDrift, kDrift), t.Q_dd);
  rows_of(ft.Qd().block<3, 3>(kAccBias, kAccBias), t.Q_kk);
  // P is symmetric: its column-major storage is also its row-major one.
  fine_kernel::predict(x.data(), P.data(), t);
}

bool ekf_update(StateVec& x, StateMat& P, const Vec3& z, const MeasJacobian& H, const Mat3& R,
                double* nis) {
  if (H.block<3, 3>(0, kAccBias) != Mat3::Identity())
    throw std::invalid_argument("ekf_update: H's accelerometer-bias block must be I (Eq 19)");
  fine_kernel::Measurement<double> m;
  rows_of(H.block<3, 3>(0, kPhi), m.H_phi);
  rows_of(H.block<3, 3>(0, kDrift), m.H_D);
  m.has_H_D = H.block<3, 3>(0, kDrift).any();
  for (int i = 0; i < 3; ++i) m.z[i] = z(i);
  rows_of(R, m.R);
  fine_kernel::Gain<double> g;
  fine_kernel::innovation_covariance(P.data(), m, g);
  if (!(g.d[0] > 0.0 && g.d[1] > 0.0 && g.d[2] > 0.0)) return false;  // S not positive
  fine_kernel::apply_update(x.data(), P.data(), m, g, nis);
  return true;
}

void Feedback::apply(Eigen::Ref<Eigen::VectorXd> x, Mat3& C_c_i) {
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
/// the filter period's transition (the cache's, or composed into `ft`); returns it. Sets
/// w_last to the rate of its last torque period and C_c_i_last_start to the computed
/// frame at the start of that period.
const FilterTransition& propagate_filter_period(const Measurements& meas, int j, const Feedback& fb,
                                                const ProcessNoise& q, TransitionCache& cache,
                                                Mat3& C_c_i, Mat3& C_c_i_last_start,
                                                FilterTransition& ft, Vec3& w_last) {
  const Timeline& tl = meas.timeline;
  const double T = tl.torque_period_s;
  const int k1 = tl.fine_epoch_period(j), k0 = k1 - tl.periods_per_filter + 1;
  bool constant = true;  // one rate over the whole filter period?
  const Vec3 w_first = meas.w_cmd_p[k0 - 1] + fb.drift_rad_per_s;
  for (int k = k0; k <= k1; ++k)
    constant = constant && (meas.w_cmd_p[k - 1] + fb.drift_rad_per_s) == w_first;
  const FilterTransition* cached = constant ? cache.filter_period(w_first) : nullptr;
  if (cached) {
    // One rate over the period: the computed frame turns by the composed rotation,
    // C_c_i exp([w x] T)^P = C_c_i A^T (A = A_P ... A_1, fine_model.hpp), in one product.
    C_c_i = C_c_i * cached->A.transpose();
    C_c_i_last_start = C_c_i * cache.period(w_first, T).A;  // undo the last period's turn
    w_last = w_first;
    return *cached;
  }
  ft = FilterTransition{};
  Vec3 w = w_first;
  for (int k = k0; k <= k1; ++k) {
    w = meas.w_cmd_p[k - 1] + fb.drift_rad_per_s;  // the computed frame's rate (Eq 6-7)
    const PeriodTransition& pt = cache.period(w, T);
    C_c_i_last_start = C_c_i;
    C_c_i = C_c_i * pt.A.transpose();  // exp([w x] T)
    ft.append(pt, q, T);
  }
  if (constant) cache.store_filter_period(w_first, ft);
  w_last = w;
  return ft;
}

}  // namespace

void fine_align(const FineSetup& setup, const Measurements& meas, const Mat3& C_c_i_start,
                FineResult& res, std::vector<FineStep>* steps) {
  if (!setup.tuning.augment.empty()) {
    if (steps)
      throw std::logic_error("fine_align: the covariance replay models the 9-state filter only");
    fine_align_augmented(setup, meas, C_c_i_start, res);
    return;
  }
  const Timeline& tl = meas.timeline;
  const double T = tl.torque_period_s;
  const Vec3 f_n = f_static_n(setup.nav.g_mps2);
  const Mat3 C_e_n_site = C_e_n(setup.nav.site);
  const ProcessNoise q = ProcessNoise::of(setup.tuning);
  const Mat3 R = measurement_covariance(setup.tuning);

  res.epochs.clear();
  res.diverged = false;
  res.reason.clear();
  res.augmented_kinds.clear();
  res.epochs.reserve(tl.fine_epochs);
  if (steps) {
    steps->clear();
    steps->reserve(tl.fine_epochs);
  }
  Mat3 C_c_i = C_c_i_start;
  StateVec x = StateVec::Zero();  // §4.1: initial estimates 0 (phi from the coarse result)
  StateMat P = initial_covariance(setup.tuning, C_i_n(setup.nav.site, tl.coarse_end_s()) * C_c_i);
  P = 0.5 * (P + P.transpose()).eval();  // exactly symmetric: the filter keeps it so
  Feedback fb{setup.tuning.feedback_sign, setup.tuning.feedback_drift, Vec3::Zero()};
  TransitionCache cache;
  FilterTransition ft;

  for (int j = 1; j <= tl.fine_epochs; ++j) {
    Mat3 C_c_i_last_start;
    Vec3 w_last;
    const FilterTransition& ft_j =
        propagate_filter_period(meas, j, fb, q, cache, C_c_i, C_c_i_last_start, ft, w_last);
    ekf_predict(x, P, ft_j);

    const int k_e = tl.fine_epoch_period(j);
    const double t_e = tl.t(k_e);
    const Mat3 C_i_n_e = C_e_n_site * C_i_e(t_e);  // C_i_n(t_e), Eq 4
    const MeasurementModel m =
        meas.sample == SampleKind::kInstantaneous
            ? instantaneous_measurement(C_i_n_e * C_c_i, f_n)
            : period_mean_measurement(C_e_n_site, C_c_i_last_start, w_last, t_e, T, f_n);
    const Vec3 z = meas.f_meas_p[k_e - 1] - m.f_pred_p;  // Eq 19
    if (steps) steps->push_back({ft_j, m.H});
    if (!ekf_update(x, P, z, m.H, R)) {
      res.diverged = true;
      res.reason =
          "innovation covariance not positive definite at t = " + std::to_string(t_e) + " s";
      return;
    }
    FineEpoch& ep = res.epochs.emplace_back();  // in place: no copy of its P
    ep.t_s = t_e;
    ep.period = k_e;
    ep.x = x;
    ep.x.segment<3>(kDrift) += fb.drift_rad_per_s;  // total drift estimate
    fb.apply(x, C_c_i);                             // Eq 21
    ep.C_c_n = C_i_n_e * C_c_i;
    ep.C_c_i = C_c_i;
    ep.P = P;
    if (!x.allFinite() || !P.allFinite()) {
      res.diverged = true;
      res.reason = "state or covariance not finite at t = " + std::to_string(t_e) + " s";
      return;
    }
  }
}

}  // namespace platalign
