#include "observability.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "coarse.hpp"
#include "covariance_analysis.hpp"
#include "fine_augmented.hpp"
#include "io/format.hpp"
#include "truth.hpp"
#include "units.hpp"

namespace platalign {

namespace {

/// The generalised eigenproblem W v = lambda P0^-1 v in prior-sigma units u = S^-1 v
/// (S = sqrt diag P0, C0 = S^-1 P0 S^-1 = L L^T): M = L^T (S W S) L, u = L y.
struct Normalised {
  VecX S;  ///< prior sigmas
  MatX L;  ///< Cholesky factor of the prior correlation C0
};

Normalised normalise_prior(const MatX& P0) {
  Normalised n;
  n.S = P0.diagonal().cwiseSqrt();
  if (!(n.S.array() > 0.0).all() || !n.S.allFinite())
    throw std::invalid_argument("observability: every prior variance must be positive");
  const MatX C0 = n.S.cwiseInverse().asDiagonal() * P0 * n.S.cwiseInverse().asDiagonal();
  Eigen::LLT<MatX> llt(C0);
  if (llt.info() != Eigen::Success)
    throw std::invalid_argument("observability: the prior covariance is not positive definite");
  n.L = llt.matrixL();
  return n;
}

/// The sign of a direction is arbitrary: its largest component positive.
Vec3 sign_fixed(const Vec3& u) {
  int k = 0;
  u.cwiseAbs().maxCoeff(&k);
  return u(k) < 0 ? Vec3(-u) : u;
}

std::string percent(double w) { return format_number(100.0 * w, 2) + " %"; }

/// "platform y" for a platform axis, else its components.
std::string platform_direction(const Vec3& u) {
  for (int k = 0; k < 3; ++k)
    if (std::abs(std::abs(u(k)) - 1.0) < 1e-9)
      return std::string(u(k) < 0 ? "-" : "") + "platform " + kAxisNames[k];
  return "platform (" + format_number(u.x(), 3) + ", " + format_number(u.y(), 3) + ", " +
         format_number(u.z(), 3) + ")";
}

/// "along <axis>" for a 3-vector (any scale): the named axes within 8 deg (|cos| >= 0.99),
/// joined with " = " (a platform axis only when no other axis matches); else "across" the
/// first named axis it is perpendicular to (within 3 deg), else its platform direction.
std::string along(const Vec3& v, const std::vector<NamedAxis>& axes) {
  const Vec3 u = v.normalized();
  std::string named, platform;
  for (const NamedAxis& a : axes) {
    if (std::abs(u.dot(a.u_p)) < 0.99) continue;
    std::string& s = a.name.rfind("platform ", 0) == 0 ? platform : named;
    s += (s.empty() ? "" : " = ") + a.name;
  }
  if (!named.empty()) return "along " + named;
  if (!platform.empty()) return "along " + platform;
  for (const NamedAxis& a : axes)
    if (a.name.rfind("platform ", 0) != 0 && std::abs(u.dot(a.u_p)) <= 0.05)
      return "across " + a.name + ", direction " + platform_direction(sign_fixed(u));
  return "along " + platform_direction(sign_fixed(u));
}

/// The null space of the Gramian (in prior-sigma units) in a basis aligned with the
/// states: the state with the largest component in the remaining null space first, so that
/// an exactly unobservable state is named alone rather than mixed with the others of a
/// degenerate eigenspace. K: orthonormal columns spanning the null space.
std::vector<VecX> state_aligned_basis(const MatX& K) {
  MatX P = K * K.transpose();
  std::vector<VecX> basis;
  for (int r = 0; r < K.cols(); ++r) {
    int i = 0;
    P.diagonal().maxCoeff(&i);
    const VecX v = P.col(i).normalized();
    basis.push_back(v);
    P -= v * v.transpose();
  }
  return basis;
}

}  // namespace

std::string name_direction(const VecX& u_in, const std::vector<StateBlock>& blocks,
                           const std::vector<NamedAxis>& axes, const VecX& prior_sigma) {
  const VecX u = u_in.normalized();
  // The shares in prior-sigma units; the direction within a block in its physical units
  // (the attitude's 10" level and 100" azimuth priors must not bend the geometry).
  const VecX x = prior_sigma.size() == u.size() ? VecX(prior_sigma.cwiseProduct(u)) : u;
  struct Part {
    const StateBlock* b;
    double w;
  };
  std::vector<Part> parts;
  for (const StateBlock& b : blocks)
    parts.push_back({&b, u.segment(b.offset, b.size).squaredNorm()});
  std::stable_sort(parts.begin(), parts.end(),
                   [](const Part& a, const Part& b) { return a.w > b.w; });
  auto part_name = [&](const Part& p) {
    std::string s = p.b->title;
    if (p.b->size == 3) s += " " + along(x.segment<3>(p.b->offset), axes);
    return s;
  };
  if (parts.front().w >= 0.8) return part_name(parts.front());
  std::string s;
  for (const Part& p : parts)
    if (p.w >= 0.1) s += (s.empty() ? "" : " + ") + part_name(p) + " " + percent(p.w);
  return s;
}

ObservabilityResult analyse_observability(const ObservabilityModel& m) {
  const int n = m.states();
  const std::size_t E = m.t_s.size();
  if (m.P0.cols() != n || m.Phi.size() != E || m.H.size() != E || m.R.rows() != m.R.cols())
    throw std::invalid_argument("observability: inconsistent model sizes");
  const Normalised nz = normalise_prior(m.P0);
  Eigen::LLT<MatX> r_llt(m.R);
  if (r_llt.info() != Eigen::Success)
    throw std::invalid_argument("observability: R is not positive definite");

  ObservabilityResult r;
  r.t_s = m.t_s;
  r.t_observable_s.assign(n, std::numeric_limits<double>::quiet_NaN());
  MatX Psi = MatX::Identity(n, n);  // x_0 -> x_j
  MatX W_hat = MatX::Zero(n, n);    // S W S
  Eigen::SelfAdjointEigenSolver<MatX> es;
  for (std::size_t j = 0; j < E; ++j) {
    if (m.Phi[j].rows() != n || m.Phi[j].cols() != n || m.H[j].cols() != n ||
        m.H[j].rows() != m.R.rows())
      throw std::invalid_argument("observability: inconsistent sizes at epoch " +
                                  std::to_string(j + 1));
    if (!m.Phi[j].allFinite() || !m.H[j].allFinite())
      throw std::invalid_argument("observability: a non-finite Phi or H at epoch " +
                                  std::to_string(j + 1));
    Psi = m.Phi[j] * Psi;
    // R^-1/2 H Psi S: this epoch's information in prior-sigma units.
    const MatX G = r_llt.matrixL().solve(m.H[j] * Psi * nz.S.asDiagonal());
    W_hat += G.transpose() * G;
    const MatX M = nz.L.transpose() * W_hat * nz.L;
    es.compute(0.5 * (M + M.transpose()));
    if (es.info() != Eigen::Success)
      throw std::runtime_error("observability: the eigen-decomposition failed at epoch " +
                               std::to_string(j + 1));
    const VecX lam = es.eigenvalues().cwiseMax(0.0);
    // Normalised posterior L (I + M)^-1 L^T; its diagonal against the prior's (1).
    const MatX LV = nz.L * es.eigenvectors();
    VecX post = VecX::Zero(n);
    for (int k = 0; k < n; ++k) post += LV.col(k).cwiseAbs2() / (1.0 + lam(k));
    const VecX d = (VecX::Ones(n) - post).cwiseMax(0.0);
    for (int i = 0; i < n; ++i)
      if (std::isnan(r.t_observable_s[i]) && d(i) >= 0.5) r.t_observable_s[i] = m.t_s[j];
    r.degree.push_back(d);
    r.lambda.push_back(lam.reverse());
    if (j + 1 == E) {
      const double lmax = lam.maxCoeff();
      int null = 0;  // lambda ascending: the first `null` are the structural null space
      while (null < n && !(lam(null) > kRankTolerance * lmax)) ++null;
      std::vector<VecX> null_basis;
      if (null > 0) {
        const MatX U = nz.L * es.eigenvectors().leftCols(null);
        null_basis = state_aligned_basis(Eigen::HouseholderQR<MatX>(U).householderQ() *
                                         MatX::Identity(n, null));
      }
      for (int k = n - 1; k >= 0; --k) {
        ObservabilityDirection dir;
        dir.u = k < null ? null_basis[null - 1 - k]
                         : VecX((nz.L * es.eigenvectors().col(k)).normalized());
        // The sign of a direction is arbitrary: its largest component positive.
        Eigen::Index big = 0;
        dir.u.cwiseAbs().maxCoeff(&big);
        if (dir.u(big) < 0) dir.u = -dir.u;
        // A null vector rotated into the state-aligned basis carries its own information
        // ratio (the Rayleigh quotient u'W u / u'C0^-1 u, ~0), not the eigenvalue it replaced.
        const double info = dir.u.dot(W_hat * dir.u);
        const double prior = nz.L.triangularView<Eigen::Lower>().solve(dir.u).squaredNorm();
        dir.lambda = k < null ? std::max(0.0, info / prior) : lam(k);
        dir.sigma_ratio = 1.0 / std::sqrt(1.0 + dir.lambda);
        dir.name = name_direction(dir.u, m.blocks, m.axes, nz.S);
        if (k >= null) ++r.structural_rank;
        if (dir.lambda >= kObservableInformationRatio) ++r.observable_directions;
        r.directions.push_back(std::move(dir));
      }
      for (auto it = r.directions.rbegin(); it != r.directions.rend(); ++it)
        if (it->lambda < kObservableInformationRatio) r.unobservable.push_back(it->name);
    }
  }
  return r;
}

std::string describe_schedule(const Schedule& s) {
  std::vector<Vec3> axes;
  double rate = 0.0;
  for (const Segment& g : s.segments) {
    if (g.w_cmd_p.norm() == 0.0) continue;
    rate = std::max(rate, g.w_cmd_p.norm());
    const Vec3 u = g.w_cmd_p.normalized();
    if (std::none_of(axes.begin(), axes.end(),
                     [&](const Vec3& a) { return std::abs(a.dot(u)) > 1 - 1e-12; }))
      axes.push_back(u);
  }
  if (axes.empty()) return "static (the platform held inertially still)";
  std::string a;
  for (const Vec3& u : axes) a += (a.empty() ? "" : ", ") + platform_direction(u);
  return std::string(axes.size() == 1 ? "single-axis about " : "multi-axis about ") + a +
         ", up to " + format_number(rate / units::deg_per_s, 4) + " deg/s";
}

namespace {

/// The augmented filter (docs/algorithm.md §11) on the nominal run, as nominal_filter()
/// runs the 9-state one: the centre of the initial-attitude dispersion, no sensor error,
/// no noise; its Phi and H recorded at every epoch.
ObservabilityModel augmented_model(const Case& c, const Mat3& C_p_n0, Vec3& g_c0) {
  RunDraws d;
  d.C_p_n0 = C_p_n0;
  const int K = c.torque_periods();
  d.gyro_noise_rad_per_s.assign(K, Vec3::Zero());
  d.accel_noise_mps2.assign(K, Vec3::Zero());
  Trajectory sim;
  simulate_truth(c, d, sim);
  const CoarseResult coarse = coarse_align(CoarseSetup::of(c), sim.meas);
  FineResult fine;
  std::vector<AugmentedStep> steps;
  fine_align_augmented(FineSetup::of(c), sim.meas, coarse.C_c_i_end, fine, &steps);
  ObservabilityModel m;
  m.t0_s = sim.meas.timeline.coarse_end_s();
  m.t_s = sim.meas.timeline.fine_epoch_times();
  for (AugmentedStep& s : steps) {
    m.Phi.push_back(std::move(s.Phi));
    m.H.push_back(std::move(s.H));
  }
  if (m.Phi.size() != m.t_s.size())
    throw std::runtime_error("observability: the nominal augmented filter diverged");
  m.R = measurement_covariance(c.fine);
  const Mat3 C_c_n0 = C_i_n(c.site, m.t0_s) * coarse.C_c_i_end;
  m.P0 = augmented_initial_covariance(c.fine, C_c_n0);
  m.blocks = FilterLayout::of(c.fine).blocks;
  g_c0 = C_c_n0.transpose() * f_static_n(NavSite::of(c).g_mps2);
  return m;
}

}  // namespace

ObservabilityModel observability_model(const Case& c) {
  const auto& ia = c.initial_attitude;
  const Mat3 C_p_n0 =
      initial_attitude(ia.roll_center_rad, ia.pitch_center_rad, ia.azimuth_center_rad);
  ObservabilityModel m;
  Vec3 g_c0 = Vec3::Zero();
  if (!c.fine.augment.empty()) {
    m = augmented_model(c, C_p_n0, g_c0);
  } else {
    const NominalFilter f = nominal_filter(c, C_p_n0);
    m.t0_s = f.t0_s;
    m.t_s = f.t_s;
    for (const FineStep& s : f.steps) {
      m.Phi.emplace_back(s.ft.Phi());
      m.H.emplace_back(s.H);
    }
    m.R = f.R;
    m.P0 = f.P0;
    m.blocks.assign(kStateLayout.begin(), kStateLayout.end());
    g_c0 = f.g_c0;
  }
  // The rotation axes of the fine schedule (platform axes), then the vertical (the
  // specific force in computed axes at t_0, the start of the fine phase).
  std::vector<Vec3> rot;
  for (const Segment& g : c.fine_schedule.segments) {
    if (g.w_cmd_p.norm() == 0.0) continue;
    const Vec3 u = g.w_cmd_p.normalized();
    if (std::none_of(rot.begin(), rot.end(),
                     [&](const Vec3& a) { return std::abs(a.dot(u)) > 1 - 1e-12; }))
      rot.push_back(u);
  }
  for (std::size_t k = 0; k < rot.size(); ++k)
    m.axes.push_back({(rot.size() == 1 ? std::string("the rotation axis")
                                       : "rotation axis " + std::to_string(k + 1)) +
                          " (" + platform_direction(rot[k]) + ")",
                      rot[k]});
  if (g_c0.norm() > 0) m.axes.push_back({"the vertical", g_c0.normalized()});
  for (int k = 0; k < 3; ++k)
    m.axes.push_back({std::string("platform ") + kAxisNames[k], Vec3::Unit(k)});
  return m;
}

}  // namespace platalign
