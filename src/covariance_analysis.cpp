#include "covariance_analysis.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "coarse.hpp"
#include "fine.hpp"
#include "quadrature.hpp"
#include "rng.hpp"
#include "truth.hpp"

namespace platalign {

namespace {

using MatX = Eigen::MatrixXd;
using VecX = Eigen::VectorXd;
using Gain = Eigen::Matrix<double, kStates, 3>;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The random constants of the sensor model as one parameter vector p: the enabled terms
/// of sensors.hpp in a fixed order, each with its columns and per-component sigma.
struct Parameters {
  std::vector<CovarianceSource> sources;
  std::vector<double> sigma;  ///< per column
  int acc_bias = -1, acc_scale = -1, acc_asym = -1, acc_mis = -1;
  int drift = -1, g_sens = -1, cross = -1, tq_mis = -1, tq_scale = -1;
  int n() const { return static_cast<int>(sigma.size()); }

  template <int N>
  void add(const RandomTerm<N>& t, const char* id, const char* title, int& offset) {
    if (!t.enabled || !(t.sigma.cwiseAbs().maxCoeff() > 0.0)) return;
    offset = n();
    sources.push_back({id, title, false, offset, N});
    for (int i = 0; i < N; ++i) sigma.push_back(t.sigma(i));
  }

  explicit Parameters(const Case& c) {
    const auto& a = c.accelerometer;
    const auto& g = c.gyro;
    add(a.bias, "/accelerometer/bias_ug", "accelerometer bias K_a0", acc_bias);
    add(a.scale_factor, "/accelerometer/scale_factor_ppm", "accelerometer scale factor K_a1",
        acc_scale);
    add(a.asymmetry, "/accelerometer/asymmetry_ppm", "accelerometer asymmetry K_a1*", acc_asym);
    add(a.misalignment, "/accelerometer/misalignment_arcsec", "accelerometer installation C_p_sa",
        acc_mis);
    add(g.drift_bias, "/gyro/drift_bias_deg_per_h", "gyro drift bias k_g0", drift);
    add(g.g_sensitive, "/gyro/g_sensitive_deg_per_h_per_g", "g-sensitive drift K_g1", g_sens);
    add(g.cross_terms, "/gyro/cross_terms_deg_per_h_per_g2", "drift cross terms K_g3", cross);
    add(g.torquer_misalignment, "/gyro/torquer_misalignment_arcsec", "torquer installation C_sg_p",
        tq_mis);
    add(g.torquer_scale_factor, "/gyro/torquer_scale_factor_ppm", "torquer scale factor dK_G",
        tq_scale);
  }
  bool f_dependent_drift() const { return g_sens >= 0 || cross >= 0; }
};

/// d(E v)/dm for the installation matrix I + E of sensors.hpp (xy, xz, yx, yz, zx, zy).
Eigen::Matrix<double, 3, 6> installation_jacobian(const Vec3& v) {
  Eigen::Matrix<double, 3, 6> J = Eigen::Matrix<double, 3, 6>::Zero();
  J(0, 0) = v(1);
  J(0, 1) = v(2);
  J(1, 2) = v(0);
  J(1, 3) = v(2);
  J(2, 4) = v(0);
  J(2, 5) = v(1);
  return J;
}

/// First-order accelerometer output error (Eq 8-9) about the nominal specific force f:
/// dZ = K_a0 + E_a f + diag(f) K_a1 + diag(|f|) K_a1*, as a 3 x n(p) matrix. The bias
/// column is left out when it is part of the filter state (fine phase).
MatX accelerometer_jacobian(const Parameters& p, const Vec3& f, bool with_bias) {
  MatX J = MatX::Zero(3, p.n());
  if (with_bias && p.acc_bias >= 0) J.block<3, 3>(0, p.acc_bias) = Mat3::Identity();
  if (p.acc_scale >= 0) J.block<3, 3>(0, p.acc_scale) = f.asDiagonal();
  if (p.acc_asym >= 0) J.block<3, 3>(0, p.acc_asym) = f.cwiseAbs().asDiagonal();
  if (p.acc_mis >= 0) J.block<3, 6>(0, p.acc_mis) = installation_jacobian(f);
  return J;
}

/// The rate error of the platform (Eq 16-17) that is constant over a torque period of
/// command w: k_g0 (unless it is a filter state), (C_sg_p - I) w, diag(w) dK_G.
MatX constant_rate_jacobian(const Parameters& p, const Vec3& w, bool with_drift) {
  MatX J = MatX::Zero(3, p.n());
  if (with_drift && p.drift >= 0) J.block<3, 3>(0, p.drift) = Mat3::Identity();
  if (p.tq_mis >= 0) J.block<3, 6>(0, p.tq_mis) = installation_jacobian(w);
  if (p.tq_scale >= 0) J.block<3, 3>(0, p.tq_scale) = w.asDiagonal();
  return J;
}

/// The specific-force-dependent drift of Eq 17 at f: K_g1 f + K_g3 [fx fy, fx fz, fy fz].
MatX f_rate_jacobian(const Parameters& p, const Vec3& f) {
  MatX J = MatX::Zero(3, p.n());
  const Vec3 cross(f.x() * f.y(), f.x() * f.z(), f.y() * f.z());
  for (int r = 0; r < 3; ++r)
    for (int m = 0; m < 3; ++m) {
      if (p.g_sens >= 0) J(r, p.g_sens + 3 * r + m) = f(m);
      if (p.cross >= 0) J(r, p.cross + 3 * r + m) = cross(m);
    }
  return J;
}

/// The nominal run: the centre of the initial-attitude dispersion, no sensor error, no
/// noise; its measurements, the coarse solution and the filter's steps on them.
struct NominalRun {
  Trajectory sim;
  CoarseResult coarse;
  std::vector<Mat3> C_p_ip0;  ///< the computer's C_p_ip0 at t_k, k = 0..Kc
  FineResult fine;
  std::vector<FineStep> steps;
  StateMat P0 = StateMat::Zero();
};

NominalRun nominal_run(const Case& c, const Mat3& C_p_n0) {
  if (c.accelerometer.sample != SampleKind::kInstantaneous)
    throw std::invalid_argument(
        "covariance analysis: /accelerometer/sample \"period_mean\" is not supported (the "
        "linearisation is written for instantaneous samples, docs/algorithm.md §9)");
  if (!c.fine.augment.empty())
    throw std::invalid_argument(
        "covariance analysis: /fine/augment: the linear covariance analysis replays the 9-state "
        "filter only; an augmented filter (docs/algorithm.md §11) is judged by its Monte Carlo");
  NominalRun n;
  RunDraws d;
  d.C_p_n0 = C_p_n0;
  const int K = c.torque_periods();
  d.gyro_noise_rad_per_s.assign(K, Vec3::Zero());
  d.accel_noise_mps2.assign(K, Vec3::Zero());
  simulate_truth(c, d, n.sim);
  const CoarseSetup cs = CoarseSetup::of(c);
  n.coarse = coarse_align(cs, n.sim.meas);
  coarse_pairs(cs.nav, n.sim.meas, &n.C_p_ip0);
  fine_align(FineSetup::of(c), n.sim.meas, n.coarse.C_c_i_end, n.fine, &n.steps);
  if (n.fine.diverged)
    throw std::runtime_error("covariance analysis: the filter fails on the nominal run: " +
                             n.fine.reason);
  const Timeline& tl = n.sim.meas.timeline;
  n.P0 = initial_covariance(c.fine, C_i_n(c.site, tl.coarse_end_s()) * n.coarse.C_c_i_end);
  return n;
}

}  // namespace

NominalFilter nominal_filter(const Case& c, const Mat3& C_p_n0) {
  NominalRun n = nominal_run(c, C_p_n0);
  NominalFilter f;
  f.t0_s = n.sim.meas.timeline.coarse_end_s();
  f.t_s = n.sim.meas.timeline.fine_epoch_times();
  f.steps = std::move(n.steps);
  f.P0 = n.P0;
  f.R = measurement_covariance(c.fine);
  const Mat3 C_c_n0 = C_i_n(c.site, f.t0_s) * n.coarse.C_c_i_end;
  f.g_c0 = C_c_n0.transpose() * f_static_n(NavSite::of(c).g_mps2);
  return f;
}

namespace {

/// The filter's gain sequence and covariance replayed from its steps (the recursion of
/// fine.cpp in dense form): P- = Phi P Phi^T + Qd, K = P- H^T S^-1, Joseph update.
struct FilterReplay {
  std::vector<Gain> K;
  std::vector<StateMat> P;  ///< after each update
};

/// a b, coefficient by coefficient. For the 9 x 9 (and 9 x n) products of this file
/// Eigen's operator* takes its blocked matrix-matrix path (sizes past its
/// coefficient-based threshold), which was about half of the analysis' time.
template <class A, class B>
auto mul(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  return a.lazyProduct(b).eval();
}
/// a p a^T.
template <class A, class P>
auto sandwich(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<P>& p) {
  return mul(mul(a, p), a.transpose());
}

Gain kalman_gain(const StateMat& P, const MeasJacobian& H, const Mat3& R) {
  const MeasJacobian HP = mul(H, P);
  const Mat3 S = HP * H.transpose() + R;
  Eigen::LLT<Mat3> llt(S);
  if (llt.info() != Eigen::Success)
    throw std::runtime_error("covariance analysis: innovation covariance not positive");
  return llt.solve(HP).transpose();
}

FilterReplay replay_filter(const NominalRun& n, const Mat3& R) {
  FilterReplay r;
  StateMat P = n.P0;
  for (const FineStep& s : n.steps) {
    const StateMat Phi = s.ft.Phi();
    P = sandwich(Phi, P) + s.ft.Qd();
    const Gain K = kalman_gain(P, s.H, R);
    const StateMat IKH = StateMat::Identity() - mul(K, s.H);
    P = sandwich(IKH, P) + sandwich(K, R);
    P = 0.5 * (P + P.transpose()).eval();
    r.K.push_back(K);
    r.P.push_back(P);
  }
  return r;
}

/// Variance of the rows of M p with p ~ N(0, diag(sigma^2)) over the columns of `src`.
VecX source_variance(const MatX& M, const Parameters& p, const CovarianceSource& src) {
  VecX v = VecX::Zero(M.rows());
  for (int i = 0; i < src.size; ++i) {
    const int col = src.offset + i;
    v += (M.col(col) * p.sigma[col]).cwiseAbs2();
  }
  return v;
}

MatX parameter_covariance(const MatX& M, const Parameters& p) {
  const VecX s = Eigen::Map<const VecX>(p.sigma.data(), p.n());
  const MatX Ms = M * s.asDiagonal();
  return mul(Ms, Ms.transpose());
}

/// The rate error's effect over one torque period: int exp(-[w x](T - s)) u(s) ds for the
/// unmodelled rate u = constant part + specific-force-dependent part (Gauss-5 nodes on the
/// nominal attitude within the period).
MatX period_input(const Parameters& p, const PeriodTransition& pt, const Vec3& w, double T,
                  bool with_drift, const Mat3& C_p_i_start, const Case& c, const Vec3& f_n,
                  double t_start) {
  MatX B = mul(pt.Gamma, constant_rate_jacobian(p, w, with_drift));
  if (p.f_dependent_drift()) {
    for (std::size_t q = 0; q < kGauss5Nodes.size(); ++q) {
      const double tau = kGauss5Nodes[q] * T;
      const Mat3 C = C_p_i_start * exp_so3(w * tau);
      const Vec3 f = C.transpose() * (C_i_n(c.site, t_start + tau).transpose() * f_n);
      B += (kGauss5Weights[q] * T) * exp_so3(-w * (T - tau)) * f_rate_jacobian(p, f);
    }
  }
  return B;
}

/// The coarse solver's first-order sensitivity to the samples it reads on pairs[0..last]:
/// delta_i = sum_k G[k] df_k, with delta_i the solution's error as a rotation in i axes
/// (C_ip0_i,est = exp([delta_i x]) C_ip0_i) and df_k the error of sample k (p axes).
/// Returns false when the solver cannot solve this window (degenerate geometry).
bool coarse_sensitivity(const CoarseSetup& cs, int solver, std::vector<VectorPair>& pairs,
                        std::size_t last, double T, const std::vector<Mat3>& C_p_ip0,
                        std::vector<std::size_t>& used, std::vector<Mat3>& G) {
  const CoarseSolverDef& def = coarse_solvers()[solver];
  double sep = 0.0;
  Mat3 C0;
  try {
    C0 = def.solve(cs.spec, pairs, last, T, &sep);
  } catch (const AlignmentError&) {
    return false;
  }
  used = coarse_solver_samples(cs.spec, solver, last, T);
  G.assign(used.size(), Mat3::Zero());
  if (def.two_epoch) {
    // Central differences of the solver itself (smooth in its two samples).
    for (std::size_t u = 0; u < used.size(); ++u) {
      VectorPair& pr = pairs[used[u]];
      const Vec3 z0 = pr.z_ip0;
      const double h = 1e-6 * z0.norm();
      for (int m = 0; m < 3; ++m) {
        const Vec3 dz = C_p_ip0[used[u] + 1].col(m) * h;  // dz_ip0 = C_p_ip0 df
        pr.z_ip0 = z0 + dz;
        const Mat3 Cp = def.solve(cs.spec, pairs, last, T, &sep);
        pr.z_ip0 = z0 - dz;
        const Mat3 Cm = def.solve(cs.spec, pairs, last, T, &sep);
        pr.z_ip0 = z0;
        G[u].col(m) = (log_so3(Cp * C0.transpose()) - log_so3(Cm * C0.transpose())) / (2.0 * h);
      }
    }
  } else {
    // The optimal fit's normal equations at its solution (coarse.cpp, Gauss-Newton):
    // (sum J^T J) delta = sum J^T (r_k - C z_k), J_k = -[y_k x], y_k = C z_k (unit vectors);
    // a change dz_k of one unit vector changes the residual by -C dz_k.
    Mat3 JtJ = Mat3::Zero();
    for (const std::size_t i : used) {
      const Mat3 J = -skew(C0 * pairs[i].z_ip0.normalized());
      JtJ += J.transpose() * J;
    }
    const Mat3 JtJ_inv = JtJ.inverse();
    for (std::size_t u = 0; u < used.size(); ++u) {
      const Vec3& z = pairs[used[u]].z_ip0;
      const Vec3 zh = z.normalized();
      const Mat3 J = -skew(C0 * zh);
      const Mat3 unit = (Mat3::Identity() - zh * zh.transpose()) / z.norm();
      G[u] = -JtJ_inv * J.transpose() * C0 * unit * C_p_ip0[used[u] + 1];
    }
  }
  return true;
}

/// The true alpha, beta, gamma covariance of one coarse solve over samples 1..k_end, and
/// (for the window end) the platform's attitude error phi handed to the fine phase.
struct CoarseEpoch {
  bool ok = false;
  MatX abg_p;                    ///< 3 x n(p): alpha, beta, gamma per unit parameter
  Mat3 abg_gyro = Mat3::Zero();  ///< covariance from the gyro noise
  Mat3 abg_acc = Mat3::Zero();   ///< covariance from the accelerometer noise
  MatX phi_p;                    ///< 3 x n(p): phi per unit parameter
  Mat3 phi_gyro = Mat3::Zero(), phi_acc = Mat3::Zero();
};

struct CoarseModel {
  const Case& c;
  const Parameters& p;
  const NominalRun& n;
  CoarseSetup cs;
  int solver;
  double T, sg, sa;
  std::vector<PeriodTransition> pt;  ///< [k], k = 1..Kc
  std::vector<MatX> theta;           ///< [k]: platform error phi at t_k per unit parameter
  std::vector<VectorPair> pairs;

  CoarseModel(const Case& cc, const Parameters& pp, const NominalRun& nn)
      : c(cc),
        p(pp),
        n(nn),
        cs(CoarseSetup::of(cc)),
        solver(coarse_solver_index(cc.coarse.solver)) {
    const Timeline& tl = n.sim.meas.timeline;
    T = tl.torque_period_s;
    sg = c.gyro.noise_enabled ? c.gyro.noise_sigma_rad_per_s : 0.0;
    sa = c.accelerometer.noise_enabled ? c.accelerometer.noise_sigma_mps2 : 0.0;
    pairs = n.coarse.pairs;
    const int Kc = tl.coarse_periods;
    const Vec3 f_n = f_static_n(n.sim.truth.g_mps2);
    pt.resize(Kc + 1);
    theta.assign(Kc + 1, MatX::Zero(3, p.n()));
    for (int k = 1; k <= Kc; ++k) {
      const Vec3& w = n.sim.meas.w_cmd_p[k - 1];
      pt[k] = period_transition(w, T);
      const double t0 = tl.t(k - 1);
      const Mat3 C_p_i0 = C_i_n(c.site, t0).transpose() * n.sim.truth.C_p_n[k - 1];
      theta[k] = pt[k].A * theta[k - 1] + period_input(p, pt[k], w, T, true, C_p_i0, c, f_n, t0);
    }
  }

  CoarseEpoch epoch(int k_end, bool with_phi) {
    CoarseEpoch e;
    std::vector<std::size_t> used;
    std::vector<Mat3> G;
    const Timeline& tl = n.sim.meas.timeline;
    if (!coarse_sensitivity(cs, solver, pairs, static_cast<std::size_t>(k_end - 1), T, n.C_p_ip0,
                            used, G))
      return e;
    e.ok = true;
    const double t = tl.t(k_end);
    const Mat3 Cin = C_i_n(c.site, t);
    const Mat3& Cpn = n.sim.truth.C_p_n[k_end];
    const Mat3 Cip = Cpn.transpose() * Cin;  // C_i_p = (C_n_i C_p_n)^T
    // delta_i = sum_k G_k ([f_k x] theta_k + dZ_k p + v_k);
    // alpha beta gamma = C_i_n delta_i - C_p_n theta(t); phi = theta(t) - C_i_p delta_i.
    MatX delta_p = MatX::Zero(3, p.n());
    std::vector<const Mat3*> G_at(k_end + 1, nullptr);  // by sample k
    for (std::size_t u = 0; u < used.size(); ++u) {
      const int k = static_cast<int>(used[u]) + 1;
      const Vec3& f = n.sim.truth.f_true_p[k - 1];
      delta_p += G[u] * (skew(f) * theta[k] + accelerometer_jacobian(p, f, true));
      G_at[k] = &G[u];
      const Mat3 Ga = Cin * G[u];
      e.abg_acc += (sa * sa) * Ga * Ga.transpose();
      if (with_phi) {
        const Mat3 Gp = Cip * G[u];
        e.phi_acc += (sa * sa) * Gp * Gp.transpose();
      }
    }
    e.abg_p = Cin * delta_p - Cpn * theta[k_end];
    if (with_phi) e.phi_p = theta[k_end] - Cip * delta_p;
    // Gyro noise n_i held over period i: theta_k = sum_{i<=k} Phi(k, i) Gamma_i n_i, so
    // delta_i = sum_i S_i Gamma_i n_i with S_i = sum_{k>=i} G_k [f_k x] Phi(k, i), built
    // backwards: S_i = G_i [f_i x] + S_{i+1} A_{i+1}; Phi(k_end, i) = Phi(k_end, i+1) A_{i+1}.
    if (sg > 0.0) {
      Mat3 S = Mat3::Zero(), Tm = Mat3::Identity();
      for (int i = k_end; i >= 1; --i) {
        if (i < k_end) {
          S = (S * pt[i + 1].A).eval();
          Tm = (Tm * pt[i + 1].A).eval();
        }
        if (G_at[i]) S += *G_at[i] * skew(n.sim.truth.f_true_p[i - 1]);
        const Mat3 B = (Cin * S - Cpn * Tm) * pt[i].Gamma;
        e.abg_gyro += (sg * sg) * B * B.transpose();
        if (with_phi) {
          const Mat3 Bp = (Tm - Cip * S) * pt[i].Gamma;
          e.phi_gyro += (sg * sg) * Bp * Bp.transpose();
        }
      }
    }
    return e;
  }
};

Vec3 diag3(const Mat3& M) { return M.diagonal(); }

/// Fills the coarse part of the result for one epoch.
void record_coarse(const CoarseEpoch& e, const Parameters& p, std::size_t n_sources, Mat3& total,
                   std::vector<Vec3>& by_source) {
  by_source.assign(n_sources, Vec3::Constant(kNaN));
  if (!e.ok) {
    total = Mat3::Constant(kNaN);
    return;
  }
  total = parameter_covariance(e.abg_p, p) + e.abg_gyro + e.abg_acc;
  for (std::size_t s = 0; s < p.sources.size(); ++s)
    by_source[s] = source_variance(e.abg_p, p, p.sources[s]);
  by_source[p.sources.size()] = diag3(e.abg_gyro);
  by_source[p.sources.size() + 1] = diag3(e.abg_acc);
}

Summary point_summary(double variance, double se) {
  Summary s;
  s.n = 0;
  s.std = std::sqrt(variance);
  s.three_sigma = 3.0 * s.std;
  s.three_sigma_ci_lo = 3.0 * std::sqrt(std::max(0.0, variance - 1.96 * se));
  s.three_sigma_ci_hi = 3.0 * std::sqrt(variance + 1.96 * se);
  return s;
}

void push_envelopes(CovarianceEnvelopes& e, double t, const Mat3& abg, const Vec3& se) {
  Envelope* env[3] = {&e.alpha, &e.beta, &e.gamma};
  for (int a = 0; a < 3; ++a) {
    env[a]->t_s.push_back(t);
    env[a]->stats.push_back(point_summary(abg(a, a), se(a)));
  }
}

/// The analysis on the nominal trajectory from one initial attitude.
CovarianceResult analyse_at(const Case& c, const Parameters& p, const Mat3& C_p_n0) {
  CovarianceResult r;
  const NominalRun n = nominal_run(c, C_p_n0);
  const Timeline& tl = n.sim.meas.timeline;
  const double T = tl.torque_period_s;
  const double sg = c.gyro.noise_enabled ? c.gyro.noise_sigma_rad_per_s : 0.0;
  const double sa = c.accelerometer.noise_enabled ? c.accelerometer.noise_sigma_mps2 : 0.0;

  r.sources = p.sources;
  r.sources.push_back({"/gyro/noise", "gyro rate noise", true, 0, 0});
  r.sources.push_back({"/accelerometer/noise", "accelerometer noise", true, 0, 0});
  const std::size_t ns = r.sources.size();
  r.assumptions = {
      "nominal trajectories: no sensor error, no noise, from the initial attitudes of the "
      "Monte Carlo's first runs (same seed and stream); the covariance is the mean of their "
      "covariances (the mixture over the attitudes: the errors have zero mean at every "
      "attitude), with its standard error over the attitude sample",
      "first order in every error: products of errors (e.g. the attitude error times a scale "
      "factor) are dropped; the filter's gains are those of the nominal run",
      "parameter means shift the nominal values and are not propagated: the covariance is about "
      "the mean (the Monte Carlo's 3 sigma is also about its mean)",
      "accelerometer asymmetry K_a1* |a| is linearised as diag(|f_p|) K_a1* on the nominal "
      "specific force (exact to first order except within an attitude error of a zero crossing "
      "of f_p)",
      "failed runs (diverged filters, degenerate coarse geometry) are not modelled",
  };

  // Coarse phase.
  CoarseModel cm(c, p, n);
  for (const int k : tl.coarse_history_periods()) {
    const CoarseEpoch e = cm.epoch(k, false);
    r.coarse.t_s.push_back(tl.t(k));
    Mat3 total;
    std::vector<Vec3> by;
    record_coarse(e, p, ns, total, by);
    r.coarse.abg.push_back(total);
    r.coarse.abg_by_source.resize(ns);
    for (std::size_t s = 0; s < ns; ++s) r.coarse.abg_by_source[s].push_back(by[s]);
  }
  const CoarseEpoch end = cm.epoch(tl.coarse_periods, true);
  if (!end.ok) throw AlignmentError("covariance analysis: the nominal coarse solve is degenerate");
  r.coarse_end_s = tl.coarse_end_s();
  record_coarse(end, p, ns, r.coarse_end_abg, r.coarse_end_by_source);

  // Fine phase: e = [phi, D_F, K_a0] - estimate; e = Psi p + (gyro part) + (acc part).
  MatX Psi = MatX::Zero(kStates, p.n());
  Psi.topRows(3) = end.phi_p;
  if (p.drift >= 0) Psi.block<3, 3>(kDrift, p.drift) = Mat3::Identity();
  if (p.acc_bias >= 0) Psi.block<3, 3>(kAccBias, p.acc_bias) = Mat3::Identity();
  StateMat Pg = StateMat::Zero(), Pa = StateMat::Zero();
  Pg.block<3, 3>(kPhi, kPhi) = end.phi_gyro;
  Pa.block<3, 3>(kPhi, kPhi) = end.phi_acc;
  StateMat Pf = n.P0;
  const Mat3 R = measurement_covariance(c.fine);
  const Vec3 f_n = f_static_n(n.sim.truth.g_mps2);
  const bool unmodelled_rate = p.tq_mis >= 0 || p.tq_scale >= 0 || p.f_dependent_drift();
  TransitionCache cache;
  auto& fine = r.fine;
  const std::size_t E = n.steps.size();
  fine.abg_by_source.assign(ns, {});
  fine.error_by_source.assign(ns, {});
  for (auto& v : fine.abg_by_source) v.reserve(E);
  for (auto& v : fine.error_by_source) v.reserve(E);
  for (auto* v : {&fine.error, &fine.filter_P}) v->reserve(E);
  for (auto* v : {&fine.abg, &fine.filter_abg}) v->reserve(E);
  fine.t_s.reserve(E);
  fine.expected_nees.reserve(E);
  for (int j = 1; j <= static_cast<int>(n.steps.size()); ++j) {
    const FineStep& step = n.steps[j - 1];
    // Prediction with the truth's error dynamics over the filter period.
    FilterTransition ft;
    MatX Bu = MatX::Zero(3, p.n());
    const int k1 = tl.fine_epoch_period(j), k0 = k1 - tl.periods_per_filter + 1;
    for (int k = k0; k <= k1; ++k) {
      const Vec3& w = n.sim.meas.w_cmd_p[k - 1];
      const PeriodTransition& pt = cache.period(w, T);
      ft.append(pt, ProcessNoise{sg, 0.0, 0.0}, T);
      if (unmodelled_rate) {
        const double t0 = tl.t(k - 1);
        const Mat3 C_p_i0 = C_i_n(c.site, t0).transpose() * n.sim.truth.C_p_n[k - 1];
        Bu = mul(pt.A, Bu) + period_input(p, pt, w, T, false, C_p_i0, c, f_n, t0);
      }
    }
    const StateMat Phi = ft.Phi();
    Psi.topRows(3) = (mul(ft.A, Psi.topRows(3)) + mul(ft.G, Psi.middleRows(kDrift, 3)) + Bu).eval();
    Pg = sandwich(Phi, Pg) + ft.Qd();
    Pa = sandwich(Phi, Pa);
    const StateMat Phi_f = step.ft.Phi();
    Pf = sandwich(Phi_f, Pf) + step.ft.Qd();
    // Update with the filter's gain: e+ = (I - K H) e - K (H_p p + v).
    const Gain K = kalman_gain(Pf, step.H, R);
    const StateMat IKH = StateMat::Identity() - mul(K, step.H);
    Pf = sandwich(IKH, Pf) + sandwich(K, R);
    Pf = 0.5 * (Pf + Pf.transpose()).eval();
    const Vec3& f = n.sim.truth.f_true_p[k1 - 1];
    Psi = (mul(IKH, Psi) - mul(K, accelerometer_jacobian(p, f, false))).eval();
    Pg = sandwich(IKH, Pg);
    Pa = sandwich(IKH, Pa) + (sa * sa) * mul(K, K.transpose());
    Pg = 0.5 * (Pg + Pg.transpose()).eval();
    Pa = 0.5 * (Pa + Pa.transpose()).eval();

    const Mat3& Ccn = n.fine.epochs[j - 1].C_c_n;
    const StateMat Ct = parameter_covariance(Psi, p) + Pg + Pa;
    auto abg_of = [&](const StateMat& M) -> Mat3 {
      return Ccn * M.block<3, 3>(kPhi, kPhi) * Ccn.transpose();
    };
    fine.t_s.push_back(tl.t(k1));
    fine.error.push_back(Ct);
    fine.abg.push_back(abg_of(Ct));
    fine.filter_P.push_back(Pf);
    fine.filter_abg.push_back(abg_of(Pf));
    fine.expected_nees.push_back(Pf.ldlt().solve(Ct).trace());
    const MatX PsiN = [&] {
      MatX M = Psi;
      M.topRows(3) = mul(Ccn, Psi.topRows(3));
      return M;
    }();
    for (std::size_t s = 0; s < p.sources.size(); ++s) {
      fine.abg_by_source[s].push_back(source_variance(PsiN, p, p.sources[s]).head<3>());
      fine.error_by_source[s].push_back(source_variance(Psi, p, p.sources[s]));
    }
    fine.abg_by_source[ns - 2].push_back(diag3(abg_of(Pg)));
    fine.abg_by_source[ns - 1].push_back(diag3(abg_of(Pa)));
    fine.error_by_source[ns - 2].push_back(Pg.diagonal());
    fine.error_by_source[ns - 1].push_back(Pa.diagonal());
  }
  return r;
}

/// acc += w r, field by field (the mixture over the initial attitudes).
template <class T>
void add_scaled(std::vector<T>& acc, const std::vector<T>& v, double w) {
  if (acc.empty()) acc.assign(v.size(), T::Zero());
  for (std::size_t i = 0; i < v.size(); ++i) acc[i] += w * v[i];
}
template <class T>
void add_scaled(std::vector<std::vector<T>>& acc, const std::vector<std::vector<T>>& v, double w) {
  acc.resize(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) add_scaled(acc[i], v[i], w);
}
void add_scaled(CovarianceResult& acc, const CovarianceResult& r, double w) {
  add_scaled(acc.coarse.abg, r.coarse.abg, w);
  add_scaled(acc.coarse.abg_by_source, r.coarse.abg_by_source, w);
  acc.coarse_end_abg += w * r.coarse_end_abg;
  add_scaled(acc.coarse_end_by_source, r.coarse_end_by_source, w);
  add_scaled(acc.fine.abg, r.fine.abg, w);
  add_scaled(acc.fine.abg_by_source, r.fine.abg_by_source, w);
  add_scaled(acc.fine.error, r.fine.error, w);
  add_scaled(acc.fine.filter_P, r.fine.filter_P, w);
  add_scaled(acc.fine.filter_abg, r.fine.filter_abg, w);
  add_scaled(acc.fine.error_by_source, r.fine.error_by_source, w);
  if (acc.fine.expected_nees.empty())
    acc.fine.expected_nees.assign(r.fine.expected_nees.size(), 0.0);
  for (std::size_t i = 0; i < r.fine.expected_nees.size(); ++i)
    acc.fine.expected_nees[i] += w * r.fine.expected_nees[i];
}

}  // namespace

std::vector<AttitudeNode> attitude_nodes(const Case& c, const CovarianceOptions& o) {
  if (o.attitude_samples < 1 || o.attitude_samples > kMaxAttitudeSamples)
    throw std::invalid_argument("covariance analysis: 1 to " + std::to_string(kMaxAttitudeSamples) +
                                " attitude samples");
  const auto& ia = c.initial_attitude;
  const bool dispersed = ia.level_half_range_rad > 0.0 || ia.azimuth_half_range_rad > 0.0;
  std::vector<AttitudeNode> nodes;
  if (!dispersed || o.attitude_samples == 1) {
    nodes.push_back(
        {initial_attitude(ia.roll_center_rad, ia.pitch_center_rad, ia.azimuth_center_rad), 1.0});
    return nodes;
  }
  // The initial attitudes of the case's Monte Carlo runs 0 ... N-1 (same seed, same
  // stream): common random numbers with the Monte Carlo.
  RunDraws d;
  for (int r = 0; r < o.attitude_samples; ++r) {
    Rng rng(c.monte_carlo.seed, static_cast<std::uint64_t>(r), NoiseSource::kInitialAttitude);
    const double roll = ia.roll_center_rad + rng.uniform(-1.0, 1.0) * ia.level_half_range_rad;
    const double pitch = ia.pitch_center_rad + rng.uniform(-1.0, 1.0) * ia.level_half_range_rad;
    const double az = ia.azimuth_center_rad + rng.uniform(-1.0, 1.0) * ia.azimuth_half_range_rad;
    nodes.push_back({initial_attitude(roll, pitch, az), 1.0 / o.attitude_samples});
  }
  return nodes;
}

CovarianceOptions covariance_options_for(const Case& c, int threads) {
  CovarianceOptions o;
  o.attitude_samples = std::max(1, std::min(o.attitude_samples, c.monte_carlo.runs));
  o.threads = threads;
  return o;
}

namespace {

/// analyse_at() for nodes[from, from + out.size()), one per thread (the first on the
/// caller's). A failure is rethrown after the join: the lowest node's, whatever the
/// thread timing.
void analyse_batch(const Case& c, const Parameters& p, const std::vector<AttitudeNode>& nodes,
                   std::size_t from, std::vector<CovarianceResult>& out) {
  std::vector<std::exception_ptr> failure(out.size());
  auto one = [&](std::size_t j) {
    try {
      out[j] = analyse_at(c, p, nodes[from + j].C_p_n0);
    } catch (...) {
      failure[j] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  std::size_t started = 1;
  try {
    for (; started < out.size(); ++started) pool.emplace_back(one, started);
  } catch (const std::system_error&) {  // fewer threads: the rest on this one
  }
  one(0);
  for (std::size_t j = started; j < out.size(); ++j) one(j);
  for (auto& t : pool) t.join();
  for (const auto& f : failure)
    if (f) std::rethrow_exception(f);
}

}  // namespace

CovarianceResult covariance_analysis(const Case& c, const CovarianceOptions& o) {
  const auto t_begin = std::chrono::steady_clock::now();
  const Parameters p(c);
  const std::vector<AttitudeNode> nodes = attitude_nodes(c, o);
  CovarianceResult r;
  const int hw = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const auto T = static_cast<std::size_t>(std::clamp(o.threads > 0 ? o.threads : hw, 1, 64));
  std::vector<CovarianceResult> batch;  // at most T results held at once
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const AttitudeNode& a = nodes[i];
    if (i % T == 0) {
      batch.assign(std::min(T, nodes.size() - i), CovarianceResult{});
      analyse_batch(c, p, nodes, i, batch);
    }
    const CovarianceResult& one = batch[i % T];
    if (i == 0) {
      r.sources = one.sources;
      r.assumptions = one.assumptions;
      r.coarse.t_s = one.coarse.t_s;
      r.coarse_end_s = one.coarse_end_s;
      r.fine.t_s = one.fine.t_s;
    }
    add_scaled(r, one, a.weight);
    // Second moments of the nodes' variances, for the attitude sampling's standard error.
    auto sq = [](const std::vector<Mat3>& m) {
      std::vector<Vec3> v;
      for (const Mat3& x : m) v.push_back(x.diagonal().cwiseAbs2());
      return v;
    };
    std::vector<StateVec> e2;
    for (const StateMat& x : one.fine.error) e2.push_back(x.diagonal().cwiseAbs2());
    add_scaled(r.coarse.abg_se, sq(one.coarse.abg), a.weight);
    add_scaled(r.fine.abg_se, sq(one.fine.abg), a.weight);
    add_scaled(r.fine.error_se, e2, a.weight);
    r.coarse_end_se += a.weight * one.coarse_end_abg.diagonal().cwiseAbs2();
  }
  // se = sqrt((E[v^2] - E[v]^2) / (N - 1)): the standard error of the mean over N samples.
  const double N = static_cast<double>(nodes.size());
  auto se = [N](auto& m2, const auto& mean) {
    using V = std::decay_t<decltype(m2)>;
    m2 = N > 1 ? V(((m2 - mean.cwiseAbs2()).cwiseMax(0.0) / (N - 1.0)).cwiseSqrt()) : V(V::Zero());
  };
  for (std::size_t j = 0; j < r.coarse.abg_se.size(); ++j)
    se(r.coarse.abg_se[j], Vec3(r.coarse.abg[j].diagonal()));
  for (std::size_t j = 0; j < r.fine.abg_se.size(); ++j) {
    se(r.fine.abg_se[j], Vec3(r.fine.abg[j].diagonal()));
    se(r.fine.error_se[j], StateVec(r.fine.error[j].diagonal()));
  }
  se(r.coarse_end_se, Vec3(r.coarse_end_abg.diagonal()));
  r.attitude_nodes = static_cast<int>(nodes.size());
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_begin).count();
  return r;
}

CovarianceEnvelopes covariance_envelopes(const PhaseCovariance& p) {
  CovarianceEnvelopes e;
  for (std::size_t j = 0; j < p.t_s.size(); ++j)
    push_envelopes(e, p.t_s[j], p.abg[j], j < p.abg_se.size() ? p.abg_se[j] : Vec3::Zero());
  return e;
}

CovarianceEnvelopes coarse_covariance_envelopes(const CovarianceResult& r) {
  CovarianceEnvelopes e = covariance_envelopes(r.coarse);
  // The solution handed on, unless the history already ends at the window end (the same
  // solve there).
  if (e.beta.t_s.empty() || std::abs(e.beta.t_s.back() - r.coarse_end_s) > 1e-9)
    push_envelopes(e, r.coarse_end_s, r.coarse_end_abg, r.coarse_end_se);
  return e;
}

std::vector<ClaimResult> covariance_claims(const Case& c, const CovarianceResult& r) {
  const CovarianceEnvelopes coarse = coarse_covariance_envelopes(r);
  const CovarianceEnvelopes fine = covariance_envelopes(r.fine);
  NeesSeries nees;
  nees.t_s = r.fine.t_s;
  nees.mean = r.fine.expected_nees;
  nees.runs.assign(r.fine.t_s.size(), c.monte_carlo.runs);
  nees.dof = kStates;
  const RunFailures none{c.monte_carlo.runs, 0, c.monte_carlo.failed_run_allowance};
  std::vector<ClaimResult> out;
  for (const Claim& cl : c.claims) {
    const bool is_coarse = cl.phase == "coarse";
    const CovarianceEnvelopes& e = is_coarse ? coarse : fine;
    ConsistencyRule rule;
    rule.accept_inconsistent = c.requirements.accept_inconsistent_filter;
    if (!is_coarse) rule.nees = &nees;
    ClaimResult cr = evaluate_claim(cl, e.alpha, e.beta, e.gamma, none, rule);
    cr.reason =
        "covariance analysis (the interval is the attitude sample's, not a Monte Carlo's): " +
        cr.reason;
    out.push_back(cr);
  }
  return out;
}

namespace {

/// The filter budget on the nominal run from one initial attitude.
FilterCovarianceBudget filter_budget_at(const Case& c, const std::vector<double>& at_times_s,
                                        const Mat3& C_p_n0) {
  const NominalRun n = nominal_run(c, C_p_n0);
  const Timeline& tl = n.sim.meas.timeline;
  const double T = tl.torque_period_s;
  const Mat3 R = measurement_covariance(c.fine);
  const ProcessNoise q = ProcessNoise::of(c.fine);
  // The epochs asked for: the last fine epoch at or before each time.
  std::vector<int> at;
  FilterCovarianceBudget b;
  for (const double t : at_times_s) {
    int j = -1;
    for (std::size_t i = 0; i < n.fine.epochs.size(); ++i)
      if (n.fine.epochs[i].t_s <= t + 1e-9) j = static_cast<int>(i);
    if (j < 0)
      throw std::invalid_argument("filter covariance budget: no fine epoch at or before " +
                                  std::to_string(t) + " s");
    at.push_back(j);
    b.t_s.push_back(n.fine.epochs[j].t_s);
  }
  struct Term {
    const char* id;
    const char* title;
    StateMat P0;
    ProcessNoise q;
    bool r;
  };
  StateMat P0_att = StateMat::Zero(), P0_drift = StateMat::Zero(), P0_bias = StateMat::Zero();
  P0_att.block<3, 3>(kPhi, kPhi) = n.P0.block<3, 3>(kPhi, kPhi);
  P0_drift.block<3, 3>(kDrift, kDrift) = n.P0.block<3, 3>(kDrift, kDrift);
  P0_bias.block<3, 3>(kAccBias, kAccBias) = n.P0.block<3, 3>(kAccBias, kAccBias);
  const StateMat Z = StateMat::Zero();
  const std::vector<Term> terms = {
      {"/fine/P0/attitude", "P0 attitude (level, azimuth)", P0_att, {}, false},
      {"/fine/P0/drift", "P0 drift D_F", P0_drift, {}, false},
      {"/fine/P0/acc_bias", "P0 accelerometer bias K_a0", P0_bias, {}, false},
      {"/fine/Q/gyro_noise", "Q gyro rate noise", Z, {q.sigma_g, 0.0, 0.0}, false},
      {"/fine/Q/drift_random_walk", "Q drift random walk", Z, {0.0, q.q_drift, 0.0}, false},
      {"/fine/Q/acc_bias_random_walk",
       "Q accelerometer-bias random walk",
       Z,
       {0.0, 0.0, q.q_bias},
       false},
      {"/fine/R", "R accelerometer noise", Z, {}, true},
  };
  std::vector<StateMat> P(terms.size());
  for (std::size_t s = 0; s < terms.size(); ++s) P[s] = terms[s].P0;
  b.terms.resize(terms.size());
  for (std::size_t s = 0; s < terms.size(); ++s) {
    b.terms[s].id = terms[s].id;
    b.terms[s].title = terms[s].title;
    b.terms[s].abg.resize(at.size());
    b.terms[s].state.resize(at.size());
  }
  b.total_abg.resize(at.size());
  b.total_state.resize(at.size());
  // The gains of the filter's own recursion, then each source alone through them.
  const FilterReplay replay = replay_filter(n, R);
  TransitionCache cache;
  for (std::size_t j = 0; j < n.steps.size(); ++j) {
    const FineStep& step = n.steps[j];
    const StateMat Phi = step.ft.Phi();
    std::vector<FilterTransition> ft(terms.size());
    const int k1 = tl.fine_epoch_period(static_cast<int>(j) + 1),
              k0 = k1 - tl.periods_per_filter + 1;
    for (int k = k0; k <= k1; ++k) {
      const PeriodTransition& pt = cache.period(n.sim.meas.w_cmd_p[k - 1], T);
      for (std::size_t s = 0; s < terms.size(); ++s) ft[s].append(pt, terms[s].q, T);
    }
    const Gain& K = replay.K[j];
    const StateMat IKH = StateMat::Identity() - mul(K, step.H);
    for (std::size_t s = 0; s < terms.size(); ++s) {
      P[s] = sandwich(Phi, P[s]) + ft[s].Qd();
      P[s] = sandwich(IKH, P[s]);
      if (terms[s].r) P[s] += sandwich(K, R);
      P[s] = 0.5 * (P[s] + P[s].transpose()).eval();
    }
    for (std::size_t i = 0; i < at.size(); ++i) {
      if (at[i] != static_cast<int>(j)) continue;
      const Mat3& Ccn = n.fine.epochs[j].C_c_n;
      for (std::size_t s = 0; s < terms.size(); ++s) {
        b.terms[s].abg[i] = (Ccn * P[s].block<3, 3>(kPhi, kPhi) * Ccn.transpose()).diagonal();
        b.terms[s].state[i] = P[s].diagonal();
      }
      const StateMat& Pt = replay.P[j];
      b.total_abg[i] = (Ccn * Pt.block<3, 3>(kPhi, kPhi) * Ccn.transpose()).diagonal();
      b.total_state[i] = Pt.diagonal();
    }
  }
  return b;
}

}  // namespace

FilterCovarianceBudget filter_covariance_budget(const Case& c, std::vector<double> at_times_s,
                                                const CovarianceOptions& o) {
  FilterCovarianceBudget b;
  const std::vector<AttitudeNode> nodes = attitude_nodes(c, o);
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const AttitudeNode& a = nodes[i];
    const FilterCovarianceBudget one = filter_budget_at(c, at_times_s, a.C_p_n0);
    if (i == 0) {
      b.t_s = one.t_s;
      b.terms = one.terms;
      for (auto& t : b.terms) {
        for (auto& v : t.abg) v.setZero();
        for (auto& v : t.state) v.setZero();
      }
    }
    for (std::size_t s = 0; s < one.terms.size(); ++s) {
      add_scaled(b.terms[s].abg, one.terms[s].abg, a.weight);
      add_scaled(b.terms[s].state, one.terms[s].state, a.weight);
    }
    add_scaled(b.total_abg, one.total_abg, a.weight);
    add_scaled(b.total_state, one.total_state, a.weight);
  }
  return b;
}

}  // namespace platalign
