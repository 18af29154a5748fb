#include "truth.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "quadrature.hpp"

namespace platalign {

long truth_step_budget(const TruthSpec& t) { return t.max_steps; }

Mat3 initial_attitude(double roll_rad, double pitch_rad, double azimuth_rad) {
  // n axes: 0 = N, 1 = U, 2 = E.
  return axis_rotation(1, azimuth_rad) * axis_rotation(2, pitch_rad) * axis_rotation(0, roll_rad);
}

RunDraws draw_run(const Case& c, std::uint64_t seed, std::uint64_t run_index) {
  RunDraws d;
  draw_run(c, seed, run_index, d);
  return d;
}

void draw_run(const Case& c, std::uint64_t seed, std::uint64_t run_index, RunDraws& d,
              Sampling sampling) {
  {
    Rng rng(seed, run_index, NoiseSource::kInitialAttitude);
    const auto& ia = c.initial_attitude;
    const double roll = ia.roll_center_rad + rng.uniform(-1.0, 1.0) * ia.level_half_range_rad;
    const double pitch = ia.pitch_center_rad + rng.uniform(-1.0, 1.0) * ia.level_half_range_rad;
    const double azimuth =
        ia.azimuth_center_rad + rng.uniform(-1.0, 1.0) * ia.azimuth_half_range_rad;
    d.C_p_n0 = initial_attitude(roll, pitch, azimuth);
  }
  {
    Rng rng(seed, run_index, NoiseSource::kSensorErrors);
    d.errors = draw_sensor_errors(c, rng);
  }
  const int K = c.torque_periods();
  d.gyro_noise_rad_per_s.resize(K);
  d.accel_noise_mps2.resize(K);
  {
    Rng rng(seed, run_index, NoiseSource::kGyroNoise);
    const double s = d.errors.sigma_g_rad_per_s;
    static_assert(sizeof(Vec3) == 3 * sizeof(double));
    double* x = d.gyro_noise_rad_per_s.front().data();
    rng.fill_normals(x, 3 * static_cast<std::size_t>(K));
    for (std::size_t i = 0; i < 3 * static_cast<std::size_t>(K); ++i) x[i] *= s;
  }
  {
    // Sample k's noise from its own counter-based stream: only the samples formed are
    // drawn, and each has the values it would have if every sample were formed.
    const CounterNormals accel(seed, run_index, NoiseSource::kAccelNoise);
    const double s = d.errors.sigma_a_mps2;
    const Timeline tl = c.timeline();
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    for (int k = 1; k <= K; ++k) {
      Vec3& v = d.accel_noise_mps2[k - 1];
      if (forms(sampling, tl, k)) {
        accel.draw(static_cast<std::uint64_t>(k), v.data(), 3);
        v *= s;
      } else {
        v.setConstant(nan);
      }
    }
  }
}

namespace truth_detail {

// A single chain waits at every period for the product before it (its latency, not its
// arithmetic, sets the time), so the periods are split into kSegments runs of periods
// multiplied side by side, each in a register; then each later segment is turned by the
// product of all before it, Ub[k] = Ub[start] (dq_start+1 ... dq_k). Exact to rounding
// like the single chain (the grouping of the products differs).
void chain_boundaries(std::vector<Quat>& Ub) {
  constexpr int kSegments = 4;
  const int K = static_cast<int>(Ub.size()) - 1;
  Ub[0] = Quat::Identity();
  const int len = K / kSegments;  // segment s: periods s len + 1 .. (s + 1) len, the last to K
  if (len < 16) {
    Quat q = Quat::Identity();
    for (int k = 1; k <= K; ++k) Ub[k] = q = q * Ub[k];
    return;
  }
  Quat q[kSegments];
  for (Quat& qs : q) qs = Quat::Identity();
  for (int i = 1; i <= len; ++i)
    for (int s = 0; s < kSegments; ++s) {
      Quat& x = Ub[s * len + i];
      x = q[s] = q[s] * x;
    }
  for (int k = kSegments * len + 1; k <= K; ++k)
    Ub[k] = q[kSegments - 1] = q[kSegments - 1] * Ub[k];
  for (int s = 1; s < kSegments; ++s) {
    const Quat start = Ub[s * len];  // whole: segment s - 1 is turned already
    const int end = s + 1 == kSegments ? K : (s + 1) * len;
    for (int k = s * len + 1; k <= end; ++k) Ub[k] = start * Ub[k];
  }
}

}  // namespace truth_detail

namespace {

/// Shared pieces of both integrators.
struct TruthContext {
  const Case& c;
  const RunDraws& d;
  double T;
  double g;
  Mat3 C_n_i0;           // C_n_i(0)
  Vec3 f_n;              // [0, g, 0]
  std::vector<Vec3>& u;  // [k-1]: constant part of the rate over period k
  static std::vector<Vec3>& scratch() {
    static thread_local std::vector<Vec3> s;  // workspace, reused across runs
    return s;
  }
  Mat3 Cen;

  TruthContext(const Case& cs, const RunDraws& ds)
      : c(cs), d(ds), T(cs.timing.torque_period_s), g(cs.gravity.magnitude(cs.site)), u(scratch()) {
    Cen = C_e_n(c.site);
    C_n_i0 = Cen.transpose();
    f_n = f_static_n(g);
    const int K = c.torque_periods();
    u.resize(K);
    const Mat3 torquer = d.errors.torquer_matrix();
    for (int k = 1; k <= K; ++k) {
      u[k - 1] = torquer * c.commands[k - 1] + d.errors.k_g0 + d.gyro_noise_rad_per_s[k - 1];
    }
  }
  /// Specific force in i at t: C_n_i(t) f_n (Eq 4; the cone of Fig 1).
  Vec3 f_i(double t) const { return (Cen * C_i_e(t)).transpose() * f_n; }
  /// Period k containing t (1..K), with t in ((k-1)T, kT].
  int period_of(double t) const {
    int k = static_cast<int>(std::ceil(t / T - 1e-12));
    const int K = static_cast<int>(u.size());
    return std::min(std::max(k, 1), K);
  }
};

/// dq[k] = quat_from_rotvec(u[k-1] T) for k = 1..K (dq[0] untouched), with the very
/// operations of quat_from_rotvec, so the same bits: the series branch for every period
/// at once, structure of arrays so that the compiler vectorises it across periods, then
/// sin and cos for the periods turning by 0.5 rad or more (none in a real schedule).
void period_increments(const std::vector<Vec3>& u, double T, std::vector<Quat>& dq) {
  using namespace rotation_detail;
  const std::size_t K = u.size();
  if (dq.size() < K + 1) throw std::logic_error("period_increments: dq holds fewer than K + 1");
  static thread_local std::vector<double> soa;  // x, y, z, theta^2: K each
  soa.resize(4 * K);
  double* px = soa.data();
  double* py = px + K;
  double* pz = py + K;
  double* th2 = pz + K;
  for (std::size_t k = 0; k < K; ++k) {
    px[k] = u[k].x() * T;
    py[k] = u[k].y() * T;
    pz[k] = u[k].z() * T;
    th2[k] = px[k] * px[k] + py[k] * py[k] + pz[k] * pz[k];  // Eigen's squaredNorm order
  }
  for (std::size_t k = 0; k < K; ++k) {
    const double half2 = 0.25 * th2[k];
    const double c = horner(kCos, half2);
    const double s = 0.5 * horner(kSinc, half2);
    double* q = dq[k + 1].coeffs().data();  // x, y, z, w
    q[0] = s * px[k];
    q[1] = s * py[k];
    q[2] = s * pz[k];
    q[3] = c;
  }
  for (std::size_t k = 0; k < K; ++k)
    if (!(th2[k] < kSeriesTheta2)) dq[k + 1] = quat_from_rotvec(Vec3(px[k], py[k], pz[k]));
}

/// Sample-time bookkeeping common to both integrators.
class Sampler {
 public:
  Sampler(const TruthContext& tc, Trajectory& out) : tc_(tc), out_(out) {}
  /// Times at which C_p_i is needed for sample k (period_mean: Gauss nodes; always t_k last).
  const std::vector<double>& times_for(int k) {
    ts_.clear();
    const double t0 = (k - 1) * tc_.T;
    if (tc_.c.accelerometer.sample == SampleKind::kPeriodMean)
      for (double x : kGauss5Nodes) ts_.push_back(t0 + x * tc_.T);
    ts_.push_back(k * tc_.T);
    return ts_;
  }
  /// Record sample k from C_p_i at times_for(k).
  void record(int k, const std::vector<Mat3>& C_p_i_at) {
    const auto& e = tc_.d.errors;
    const auto& ts = ts_;  // set by times_for(k) just before
    Vec3 f_true = Vec3::Zero(), f_meas = Vec3::Zero();
    if (tc_.c.accelerometer.sample == SampleKind::kPeriodMean) {
      f_true.setZero();
      f_meas.setZero();
      for (int j = 0; j < 5; ++j) {
        const Vec3 f_p = C_p_i_at[j].transpose() * tc_.f_i(ts[j]);
        f_true += kGauss5Weights[j] * f_p;
        f_meas += kGauss5Weights[j] * accelerometer_output(e, f_p);
      }
    }
    // C_i_n(t_k) C_p_i(t_k), t_k = ts.back() = k T (Eq 1, 4)
    out_.truth.C_p_n[k] = C_i_n_at_period(tc_.c.site, tc_.T, k) * C_p_i_at.back();
    if (tc_.c.accelerometer.sample == SampleKind::kInstantaneous) {
      // f_p = C_n_p f_n = g * (row U of C_p_n)^T
      f_true = tc_.g * out_.truth.C_p_n[k].row(1).transpose();
      f_meas = accelerometer_output(e, f_true);
    }
    f_meas += tc_.d.accel_noise_mps2[k - 1];
    out_.truth.f_true_p[k - 1] = f_true;
    out_.meas.f_meas_p[k - 1] = f_meas;
  }

 private:
  const TruthContext& tc_;
  Trajectory& out_;
  std::vector<double> ts_;
};

/// Factored form: drho/dt = Jr^-1(rho) U(t) eps_f(f_p(t)).
class FactoredSystem : public OdeSystem {
 public:
  FactoredSystem(const TruthContext& tc, const std::vector<Quat>& U_at_boundary, const Mat3& D0)
      : tc_(tc), Ub_(U_at_boundary), D0_(D0), D0_rest_(D0 * exp_so3(Vec3::Zero())) {}
  Mat3 U(double t) const {
    const int k = tc_.period_of(t);
    const double tau = t - (k - 1) * tc_.T;
    if (tau == tc_.T) return Ub_[k].normalized().toRotationMatrix();  // a sample boundary
    return (Ub_[k - 1] * quat_from_rotvec(tc_.u[k - 1] * tau)).normalized().toRotationMatrix();
  }
  /// U at the end of period k, t = k T: the chain's own product. (U(k T) would compose
  /// exp(u_k tau) onto the start of period k when the rounded tau = k T - (k-1) T is not T.)
  Mat3 U_at_end(int k) const { return Ub_[k].normalized().toRotationMatrix(); }
  Mat3 C_p_i(double t, const Vec3& rho) const { return D0_ * exp_so3(rho) * U(t); }
  Mat3 C_p_i_at_end(int k, const Vec3& rho) const { return D0_ * exp_so3(rho) * U_at_end(k); }
  /// C_p_i(t, 0) and C_p_i(k T, 0), the first product formed once (the same bits).
  Mat3 C_p_i_at_rest(double t) const { return D0_rest_ * U(t); }
  Mat3 C_p_i_at_rest_end(int k) const { return D0_rest_ * U_at_end(k); }
  void rhs(double t, const double* y, double* ydot) override {
    const Vec3 rho(y[0], y[1], y[2]);
    const Mat3 Ut = U(t);
    const Mat3 C = D0_ * exp_so3(rho) * Ut;
    const Vec3 f_p = C.transpose() * tc_.f_i(t);
    const Vec3 r = rotvec_rate(rho, Ut * drift_f_dependent(tc_.d.errors, f_p));
    ydot[0] = r.x();
    ydot[1] = r.y();
    ydot[2] = r.z();
  }

 private:
  const TruthContext& tc_;
  const std::vector<Quat>& Ub_;
  Mat3 D0_;
  Mat3 D0_rest_;  // D0 exp(0)
};

/// Direct form over one period: drho/dt = Jr^-1(rho) (u_k + eps_f(f_p(t))),
/// C_p_i(t) = C_p_i(t_{k-1}) exp(rho).
class DirectSystem : public OdeSystem {
 public:
  explicit DirectSystem(const TruthContext& tc) : tc_(tc) {}
  void start_period(int k, const Mat3& C_start) {
    k_ = k;
    C_start_ = C_start;
  }
  Mat3 C_p_i(const Vec3& rho) const { return C_start_ * exp_so3(rho); }
  void rhs(double t, const double* y, double* ydot) override {
    const Vec3 rho(y[0], y[1], y[2]);
    const Mat3 C = C_p_i(rho);
    const Vec3 f_p = C.transpose() * tc_.f_i(t);
    const Vec3 w = tc_.u[k_ - 1] + drift_f_dependent(tc_.d.errors, f_p);
    const Vec3 r = rotvec_rate(rho, w);
    ydot[0] = r.x();
    ydot[1] = r.y();
    ydot[2] = r.z();
  }

 private:
  const TruthContext& tc_;
  int k_ = 1;
  Mat3 C_start_ = Mat3::Identity();
};

}  // namespace

Trajectory simulate_truth(const Case& c, const RunDraws& d) {
  Trajectory out;
  simulate_truth(c, d, out);
  return out;
}

void simulate_truth(const Case& c, const RunDraws& d, Trajectory& out, Sampling sampling) {
  const TruthContext tc(c, d);
  const int K = c.torque_periods();
  out.meas.timeline = Timeline::of(c.timing, c.coarse.history_step_s);
  out.meas.sample = c.accelerometer.sample;
  out.meas.w_cmd_p.assign(c.commands.begin(), c.commands.begin() + K);
  out.meas.f_meas_p.resize(K);
  out.truth.cvode = CvodeStats{};
  out.truth.g_mps2 = tc.g;
  out.truth.C_p_n.resize(K + 1);
  out.truth.f_true_p.resize(K);
  out.truth.C_p_n[0] = d.C_p_n0;
  const Timeline& tl = out.meas.timeline;
  const auto formed = [&](int k) { return forms(sampling, tl, k); };
  // The samples not formed are NaN. A reused buffer whose last run had the same timeline
  // and sampling has them NaN already (nothing writes them): filled once per workspace.
  const bool refill =
      sampling == Sampling::kRead && !(out.truth.unformed_nan && out.truth.formed_for == tl);
  out.truth.unformed_nan = sampling == Sampling::kRead;
  out.truth.formed_for = tl;
  if (refill) {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    for (int k = 1; k <= K; ++k)
      if (!formed(k)) {
        out.truth.C_p_n[k].setConstant(nan);
        out.truth.f_true_p[k - 1].setConstant(nan);
        out.meas.f_meas_p[k - 1].setConstant(nan);
      }
  }
  const Mat3 C_p_i0 = tc.C_n_i0 * d.C_p_n0;  // Eq 1 at t0, C_i_n(0) = C_e_n
  Sampler sampler(tc, out);
  const double T_end = K * tc.T;
  static thread_local std::vector<Mat3> C_at;

  if (c.truth.integrator == TruthIntegrator::kFactored) {
    // U at the period boundaries, a product of exact (unit to rounding) exponentials. It
    // is normalised where it is read, not in the chain: the norm's rounding drift (1e-13
    // in 10^4 periods) does not touch the rotation, and a sqrt and a division per period
    // on the chain's critical path are what this loop would otherwise wait for.
    static thread_local std::vector<Quat> Ub;  // workspace, reused across runs
    Ub.resize(K + 1);
    period_increments(tc.u, tc.T, Ub);   // Ub[k] = exp(u_k T), k = 1..K
    truth_detail::chain_boundaries(Ub);  // Ub[k] = exp(u_1 T) ... exp(u_k T)
    FactoredSystem sys(tc, Ub, C_p_i0);
    Cvode cv(sys, 3, c.truth.rtol, c.truth.atol_rad, c.truth.max_steps);
    cv.set_step_budget(truth_step_budget(c.truth));
    const double y0[3] = {0.0, 0.0, 0.0};
    cv.reset(0.0, y0);
    cv.set_stop_time(T_end);
    double t_n = 0.0;
    double rho[3] = {0.0, 0.0, 0.0};
    // Without specific-force-dependent drift the right-hand side is exactly zero, CVODE
    // keeps rho == 0 bit for bit, and reading its dense output at every sample would only
    // return zeros: the solve still runs (its statistics are reported), the reads are
    // skipped.
    const bool residual = d.errors.has_f_dependent_drift();
    for (int k = 1; k <= K; ++k) {
      if (!formed(k)) continue;
      const auto& ts = sampler.times_for(k);
      C_at.clear();
      for (std::size_t j = 0; j < ts.size(); ++j) {
        const double tau = ts[j];
        const bool end = j + 1 == ts.size();  // times_for(k)'s last time is k T
        if (residual) {
          while (t_n < tau) t_n = cv.step(T_end);
          cv.dense(tau, rho);
          const Vec3 r(rho[0], rho[1], rho[2]);
          C_at.push_back(end ? sys.C_p_i_at_end(k, r) : sys.C_p_i(tau, r));
        } else {
          C_at.push_back(end ? sys.C_p_i_at_rest_end(k) : sys.C_p_i_at_rest(tau));
        }
      }
      sampler.record(k, C_at);
    }
    while (t_n < T_end) t_n = cv.step(T_end);  // finish the solve
    out.truth.cvode = cv.stats();
  } else {
    DirectSystem sys(tc);
    Cvode cv(sys, 3, c.truth.rtol, c.truth.atol_rad, c.truth.max_steps);
    cv.set_step_budget(truth_step_budget(c.truth));
    Quat q = Quat(C_p_i0).normalized();
    const double y0[3] = {0.0, 0.0, 0.0};
    double rho[3];
    for (int k = 1; k <= K; ++k) {
      const Mat3 C_start = q.toRotationMatrix();
      sys.start_period(k, C_start);
      cv.reset((k - 1) * tc.T, y0);
      cv.set_stop_time(k * tc.T);
      const auto& ts = sampler.times_for(k);
      C_at.clear();
      for (double tau : ts) {
        cv.advance(tau, rho);
        C_at.push_back(sys.C_p_i(Vec3(rho[0], rho[1], rho[2])));
      }
      q = (q * quat_from_rotvec(Vec3(rho[0], rho[1], rho[2]))).normalized();
      C_at.back() = q.toRotationMatrix();
      if (formed(k)) sampler.record(k, C_at);
    }
    out.truth.cvode = cv.stats();
  }
}

}  // namespace platalign
