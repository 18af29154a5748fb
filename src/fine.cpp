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

/// The filter's two ways to stop, worded once for fine_align and fine_align_lanes.
std::string not_positive_reason(double t_e) {
  return "innovation covariance not positive definite at t = " + std::to_string(t_e) + " s";
}
std::string not_finite_reason(double t_e) {
  return "state or covariance not finite at t = " + std::to_string(t_e) + " s";
}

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
/// frame at the start of that period (for a period-mean sample: an instantaneous one's
/// model does not read it, and on a constant-rate period it is then left unset).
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
    if (meas.sample == SampleKind::kPeriodMean)               // only its measurement model reads it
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
    const Mat3 C_i_n_e = C_i_n_at_period(setup.nav.site, T, k_e);  // C_i_n(t_e), Eq 4
    const MeasurementModel m =
        meas.sample == SampleKind::kInstantaneous
            ? instantaneous_measurement(C_i_n_e * C_c_i, f_n)
            : period_mean_measurement(C_e_n_site, C_c_i_last_start, w_last, t_e, T, f_n);
    const Vec3 z = meas.f_meas_p[k_e - 1] - m.f_pred_p;  // Eq 19
    if (steps) steps->push_back({ft_j, m.H});
    double nis = 0.0;
    if (!ekf_update(x, P, z, m.H, R, &nis)) {
      res.diverged = true;
      res.reason = not_positive_reason(t_e);
      return;
    }
    FineEpoch& ep = res.epochs.emplace_back();  // in place: no copy of its P
    ep.t_s = t_e;
    ep.period = k_e;
    ep.nis = nis;
    ep.x = x;
    ep.x.segment<3>(kDrift) += fb.drift_rad_per_s;  // total drift estimate
    fb.apply(x, C_c_i);                             // Eq 21
    ep.C_c_n = C_i_n_e * C_c_i;
    ep.C_c_i = C_c_i;
    ep.P = P;
    if (!x.allFinite() || !P.allFinite()) {
      res.diverged = true;
      res.reason = not_finite_reason(t_e);
      return;
    }
  }
}

namespace {

/// A 3x3 block row by row into lane l.
template <class V, class M>
void rows_to_lane(const M& m, V* out, int l) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[3 * i + j][l] = m(i, j);
}

/// The update's arithmetic of one lane on its own (fine_kernel.hpp on doubles): for the
/// epoch where the lanes' H_D structure differs (the kernel skips a zero H_D's products).
template <class V>
bool update_one_lane(V* x, V* P, V& nis, const fine_kernel::Measurement<V>& m, bool has_H_D,
                     int l) {
  double xs[fine_kernel::N], Ps[fine_kernel::N * fine_kernel::N];
  for (int i = 0; i < fine_kernel::N; ++i) xs[i] = x[i][l];
  for (int i = 0; i < fine_kernel::N * fine_kernel::N; ++i) Ps[i] = P[i][l];
  fine_kernel::Measurement<double> ms;
  for (int i = 0; i < 9; ++i) {
    ms.H_phi[i] = m.H_phi[i][l];
    ms.H_D[i] = m.H_D[i][l];
    ms.R[i] = m.R[i][l];
  }
  for (int i = 0; i < 3; ++i) ms.z[i] = m.z[i][l];
  ms.has_H_D = has_H_D;
  fine_kernel::Gain<double> g;
  fine_kernel::innovation_covariance(Ps, ms, g);
  if (!(g.d[0] > 0.0 && g.d[1] > 0.0 && g.d[2] > 0.0)) return false;
  double nis_l = 0.0;
  fine_kernel::apply_update(xs, Ps, ms, g, &nis_l);
  nis[l] = nis_l;
  for (int i = 0; i < fine_kernel::N; ++i) x[i][l] = xs[i];
  for (int i = 0; i < fine_kernel::N * fine_kernel::N; ++i) P[i][l] = Ps[i];
  return true;
}

template <int L>
void fine_align_lanes_impl(const FineSetup& setup, const Measurements* const meas[L],
                           const Mat3 C_c_i_start[L], FineResult* const res[L]) {
  using V = typename fine_kernel::LaneVector<L>::type;
  constexpr int N = fine_kernel::N;
  if (!setup.tuning.augment.empty())
    throw std::logic_error("fine_align_lanes: for the 9-state filter only");
  const Timeline& tl = meas[0]->timeline;
  for (int l = 1; l < L; ++l)
    if (!(meas[l]->timeline == tl))
      throw std::logic_error("fine_align_lanes: the runs must share the timeline");
  const double T = tl.torque_period_s;
  const Vec3 f_n = f_static_n(setup.nav.g_mps2);
  const Mat3 C_e_n_site = C_e_n(setup.nav.site);
  const ProcessNoise q = ProcessNoise::of(setup.tuning);
  const Mat3 R = measurement_covariance(setup.tuning);
  const Mat3 C_i_n_start = C_i_n(setup.nav.site, tl.coarse_end_s());

  // Each lane's state as fine_align keeps it; x and P packed, lane l being run l.
  Mat3 C_c_i[L];
  Feedback fb[L];
  TransitionCache cache[L];
  FilterTransition ft[L];
  bool live[L];
  std::size_t used[L];  // epochs recorded per lane
  V x[N], P[N * N];
  for (int l = 0; l < L; ++l) {
    FineResult& r = *res[l];
    r.diverged = false;
    r.reason.clear();
    r.augmented_kinds.clear();
    r.epochs.reserve(tl.fine_epochs);
    used[l] = 0;  // the workspace's epochs are overwritten, then the rest dropped
    C_c_i[l] = C_c_i_start[l];
    fb[l] = Feedback{setup.tuning.feedback_sign, setup.tuning.feedback_drift, Vec3::Zero()};
    live[l] = true;
    StateMat P0 = initial_covariance(setup.tuning, C_i_n_start * C_c_i[l]);
    P0 = 0.5 * (P0 + P0.transpose()).eval();
    for (int i = 0; i < N; ++i) x[i][l] = 0.0;
    for (int i = 0; i < N * N; ++i) P[i][l] = P0.data()[i];
  }
  fine_kernel::Transition<V> t{};
  fine_kernel::Measurement<V> m{};
  for (int l = 0; l < L; ++l) rows_to_lane(R, m.R, l);
  fine_kernel::Gain<V> g;
  // The lanes of `t` hold a lane's cached filter period as long as the cache stores no
  // other: a constant-rate schedule packs it at the epoch that composes it and at the first
  // that reuses it, not at every epoch. (A store hands back the lane's own `ft`, which
  // clears `packed`; the store count guards the cached copy all the same.)
  bool packed[L] = {};
  unsigned long packed_at[L] = {};
  const auto fail = [&](int l, std::string reason) {
    res[l]->diverged = true;
    res[l]->reason = std::move(reason);
    live[l] = false;
  };

  // On every way out, exceptions included, each lane holds exactly the epochs it recorded.
  struct Trim {
    FineResult* const* res;
    const std::size_t* used;
    ~Trim() {
      for (int l = 0; l < L; ++l) res[l]->epochs.resize(used[l]);
    }
  } trim{res, used};
  for (int j = 1; j <= tl.fine_epochs; ++j) {
    Mat3 C_c_i_last_start[L];
    Vec3 w_last[L];
    for (int l = 0; l < L; ++l) {
      if (!live[l]) continue;  // its lanes keep the last values: computed, never read
      const FilterTransition& ft_j = propagate_filter_period(
          *meas[l], j, fb[l], q, cache[l], C_c_i[l], C_c_i_last_start[l], ft[l], w_last[l]);
      if (packed[l] && cache[l].is_stored(&ft_j, packed_at[l])) continue;
      packed[l] = cache[l].is_stored(&ft_j, cache[l].stores());
      packed_at[l] = cache[l].stores();
      rows_to_lane(ft_j.A, t.A, l);
      rows_to_lane(ft_j.G, t.G, l);
      rows_to_lane(ft_j.Qd().block<3, 3>(kPhi, kPhi), t.Q_pp, l);
      rows_to_lane(ft_j.Qd().block<3, 3>(kPhi, kDrift), t.Q_pd, l);
      rows_to_lane(ft_j.Qd().block<3, 3>(kDrift, kDrift), t.Q_dd, l);
      rows_to_lane(ft_j.Qd().block<3, 3>(kAccBias, kAccBias), t.Q_kk, l);
    }
    fine_kernel::predict(x, P, t);

    const int k_e = tl.fine_epoch_period(j);
    const double t_e = tl.t(k_e);
    const Mat3 C_i_n_e = C_i_n_at_period(setup.nav.site, T, k_e);  // C_i_n(t_e), Eq 4
    bool has_H_D[L];
    for (int l = 0; l < L; ++l) {
      has_H_D[l] = false;
      if (!live[l]) continue;
      const MeasurementModel mm =
          meas[l]->sample == SampleKind::kInstantaneous
              ? instantaneous_measurement(C_i_n_e * C_c_i[l], f_n)
              : period_mean_measurement(C_e_n_site, C_c_i_last_start[l], w_last[l], t_e, T, f_n);
      if (mm.H.block<3, 3>(0, kAccBias) != Mat3::Identity())
        throw std::invalid_argument("ekf_update: H's accelerometer-bias block must be I (Eq 19)");
      const Vec3 z = meas[l]->f_meas_p[k_e - 1] - mm.f_pred_p;  // Eq 19
      rows_to_lane(mm.H.block<3, 3>(0, kPhi), m.H_phi, l);
      rows_to_lane(mm.H.block<3, 3>(0, kDrift), m.H_D, l);
      has_H_D[l] = mm.H.block<3, 3>(0, kDrift).any();
      for (int i = 0; i < 3; ++i) m.z[i][l] = z(i);
    }
    V nis{};
    bool uniform = true, any_H_D = false;
    for (int l = 0; l < L; ++l)
      if (live[l]) any_H_D = any_H_D || has_H_D[l];
    for (int l = 0; l < L; ++l) uniform = uniform && (!live[l] || has_H_D[l] == any_H_D);
    if (uniform) {
      m.has_H_D = any_H_D;
      fine_kernel::innovation_covariance(P, m, g);
      fine_kernel::apply_update(x, P, m, g, &nis);  // a lane that failed is never read again
      for (int l = 0; l < L; ++l)
        if (live[l] && !(g.d[0][l] > 0.0 && g.d[1][l] > 0.0 && g.d[2][l] > 0.0))
          fail(l, not_positive_reason(t_e));
    } else {
      for (int l = 0; l < L; ++l)
        if (live[l] && !update_one_lane(x, P, nis, m, has_H_D[l], l))
          fail(l, not_positive_reason(t_e));
    }
    // P finite in every lane, the lanes at once: x - x is 0 for a finite x and NaN for an
    // infinite or NaN one, and a sum of zeros is 0 (as P.allFinite() per lane).
    static_assert((N * N - 1) % 4 == 0);
    V P_nan[4] = {};
    for (int i = 0; i < N * N - 1; i += 4)
      for (int a = 0; a < 4; ++a) P_nan[a] += P[i + a] - P[i + a];
    P_nan[0] += P[N * N - 1] - P[N * N - 1];
    const V P_check = (P_nan[0] + P_nan[1]) + (P_nan[2] + P_nan[3]);
    for (int l = 0; l < L; ++l) {
      if (!live[l]) continue;
      StateVec xl;
      for (int i = 0; i < N; ++i) xl(i) = x[i][l];
      // The workspace's epoch is overwritten field by field (a new one would first be
      // zeroed and set to the identity).
      std::vector<FineEpoch>& eps = res[l]->epochs;
      FineEpoch& ep = used[l] < eps.size() ? eps[used[l]] : eps.emplace_back();
      ++used[l];
      ep.x_aug.resize(0);
      ep.P_full.resize(0, 0);
      ep.t_s = t_e;
      ep.period = k_e;
      ep.nis = nis[l];
      ep.x = xl;
      ep.x.segment<3>(kDrift) += fb[l].drift_rad_per_s;  // total drift estimate
      fb[l].apply(xl, C_c_i[l]);                         // Eq 21
      for (int i = 0; i < N; ++i) x[i][l] = xl(i);
      ep.C_c_n = C_i_n_e * C_c_i[l];
      ep.C_c_i = C_c_i[l];
      for (int i = 0; i < N * N; ++i) ep.P.data()[i] = P[i][l];
      if (!xl.allFinite() || !(P_check[l] == 0.0)) fail(l, not_finite_reason(t_e));
    }
    bool any_live = false;
    for (int l = 0; l < L; ++l) any_live = any_live || live[l];
    if (!any_live) break;
  }
}

}  // namespace

void fine_align_lanes(const FineSetup& setup, const Measurements* const meas[kFineLanes],
                      const Mat3 C_c_i_start[kFineLanes], FineResult* const out[kFineLanes]) {
  fine_align_lanes_impl<kFineLanes>(setup, meas, C_c_i_start, out);
}

}  // namespace platalign
