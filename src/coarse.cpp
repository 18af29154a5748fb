#include "coarse.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "units.hpp"

namespace platalign {

double angle_between(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

Mat3 solve_paper(const VectorPair& a, const VectorPair& b) {
  Mat3 M, N;
  M << a.z_ip0, b.z_ip0, a.z_ip0.cross(b.z_ip0);  // Eq 14-15: columns
  N << a.r_i, b.r_i, a.r_i.cross(b.r_i);
  Eigen::FullPivLU<Mat3> lu(M);
  if (!lu.isInvertible()) throw AlignmentError("coarse (paper): M of Eq 15 is singular");
  // Eq 14 reads C_ip0_i M = N, so C_ip0_i = N M^-1 (the paper prints M N^-1).
  return nearest_rotation(N * lu.inverse());
}

Mat3 solve_triad(const VectorPair& a, const VectorPair& b) {
  auto triad = [](const Vec3& v1, const Vec3& v2) {
    Mat3 T;
    const Vec3 t1 = v1.normalized();
    const Vec3 t2 = v1.cross(v2).normalized();
    T << t1, t2, t1.cross(t2);
    return T;
  };
  return triad(a.r_i, b.r_i) * triad(a.z_ip0, b.z_ip0).transpose();
}

Mat3 solve_optimal(const std::vector<VectorPair>& pairs) {
  Mat3 B = Mat3::Zero();
  for (const auto& p : pairs) B += p.r_i.normalized() * p.z_ip0.normalized().transpose();
  Eigen::JacobiSVD<Mat3> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = svd.matrixU().determinant() * svd.matrixV().determinant();
  Mat3 C = svd.matrixU() * D * svd.matrixV().transpose();
  // B's second singular value is ~K sep^2 / 12 for gravity directions spread over sep
  // (6.4e-4 rad in 10 s), so the SVD alone is good to ~eps/sep^2 ~ 1e-9 rad. Gauss-Newton
  // on the same cost, from small residuals, restores the intrinsic accuracy.
  for (int it = 0; it < 2; ++it) {
    Mat3 JtJ = Mat3::Zero();
    Vec3 Jtr = Vec3::Zero();
    for (const auto& p : pairs) {
      const Vec3 y = C * p.z_ip0.normalized();
      const Vec3 res = p.r_i.normalized() - y;
      const Mat3 J = -skew(y);  // d(exp([d x]) y)/dd = -[y x]
      JtJ += J.transpose() * J;
      Jtr += J.transpose() * res;
    }
    C = exp_so3(JtJ.ldlt().solve(Jtr)) * C;
  }
  return C;
}

std::vector<VectorPair> coarse_pairs(const NavSite& nav, const Measurements& meas,
                                     std::vector<Mat3>* C_p_ip0_at) {
  const int Kc = meas.timeline.coarse_periods;
  const double T = meas.timeline.torque_period_s;
  const Vec3 f_n = f_static_n(nav.g_mps2);
  const bool mean = meas.sample == SampleKind::kPeriodMean;
  std::vector<VectorPair> pairs;
  pairs.reserve(Kc);
  Mat3 C_p_ip0 = Mat3::Identity();  // Eq 6-7: from the commands only
  if (C_p_ip0_at) C_p_ip0_at->assign(1, C_p_ip0);
  for (int k = 1; k <= Kc; ++k) {
    const Vec3& w = meas.w_cmd_p[k - 1];
    VectorPair p;
    if (mean) {
      // A period mean belongs to the period mid-point (exact to O((w T)^2)).
      p.t_s = (k - 0.5) * T;
      p.z_ip0 = C_p_ip0 * exp_so3(w * (0.5 * T)) * meas.f_meas_p[k - 1];
    }
    C_p_ip0 = C_p_ip0 * exp_so3(w * T);
    if (C_p_ip0_at) C_p_ip0_at->push_back(C_p_ip0);
    if (!mean) {
      p.t_s = k * T;
      p.z_ip0 = C_p_ip0 * meas.f_meas_p[k - 1];  // Z_a^ip0 = C_p_ip0 Z_a
    }
    const Mat3 C_i_n_t = mean ? C_i_n(nav.site, p.t_s) : C_i_n_at_period(nav.site, T, k);
    p.r_i = C_i_n_t.transpose() * f_n;  // Eq 13: C_n_i (-g_n)
    pairs.push_back(p);
  }
  return pairs;
}

namespace {

[[noreturn]] void too_close(const char* solver, double separation_rad, const char* what,
                            const char* after) {
  throw AlignmentError(std::string("coarse (") + solver + "): the gravity directions " + what +
                       " " + std::to_string(separation_rad / units::arcsec) + " arcsec" + after +
                       ", below coarse.min_separation_arcsec (window too short or site at a pole)");
}

/// Pair index of epoch t_s (a multiple of T), or `fallback` when the epoch is unset (< 0).
std::size_t pair_index(double t_s, double T, std::size_t fallback) {
  if (t_s < 0.0) return fallback;
  return static_cast<std::size_t>(std::lround(t_s / T)) - 1;
}

/// The indices of the two epochs of a two-epoch solver among pairs[0..last].
std::pair<std::size_t, std::size_t> two_epoch_indices(const CoarseSpec& cs, std::size_t last,
                                                      double T) {
  return {std::min(pair_index(cs.epoch_a_s, T, 0), last),
          std::min(pair_index(cs.epoch_b_s, T, last), last)};
}

/// The indices the optimal fit uses among pairs[0..last]: every stride-th, and the last.
std::vector<std::size_t> optimal_indices(const CoarseSpec& cs, std::size_t last) {
  std::vector<std::size_t> used;
  for (std::size_t i = 0; i <= last; i += static_cast<std::size_t>(cs.stride)) used.push_back(i);
  if (used.back() != last) used.push_back(last);
  return used;
}

/// The two epochs of a two-epoch solver among pairs[0..last].
std::pair<std::size_t, std::size_t> two_epochs(const CoarseSpec& cs,
                                               const std::vector<VectorPair>& pairs,
                                               std::size_t last, double T, const char* solver,
                                               double* separation) {
  const auto [a, b] = two_epoch_indices(cs, last, T);
  *separation = angle_between(pairs[a].r_i, pairs[b].r_i);
  if (b <= a || *separation < cs.min_separation_rad)
    too_close(solver, *separation, "at the two epochs are", " apart");
  return {a, b};
}

Mat3 paper_upto(const CoarseSpec& cs, const std::vector<VectorPair>& pairs, std::size_t last,
                double T, double* separation) {
  const auto [a, b] = two_epochs(cs, pairs, last, T, "paper", separation);
  return solve_paper(pairs[a], pairs[b]);
}

Mat3 triad_upto(const CoarseSpec& cs, const std::vector<VectorPair>& pairs, std::size_t last,
                double T, double* separation) {
  const auto [a, b] = two_epochs(cs, pairs, last, T, "triad", separation);
  return solve_triad(pairs[a], pairs[b]);
}

Mat3 optimal_upto(const CoarseSpec& cs, const std::vector<VectorPair>& pairs, std::size_t last,
                  double, double* separation) {
  std::vector<VectorPair> used;
  for (const std::size_t i : optimal_indices(cs, last)) used.push_back(pairs[i]);
  *separation = angle_between(used.front().r_i, used.back().r_i);
  if (used.size() < 2 || *separation < cs.min_separation_rad)
    too_close("optimal", *separation, "span only", "");
  return solve_optimal(used);
}

constexpr CoarseSolverDef kSolvers[] = {
    {"paper", "paper Eq 14\u201315", true, &paper_upto},
    {"triad", "TRIAD", true, &triad_upto},
    {"optimal", "optimal fit", false, &optimal_upto},
};

const CoarseSolverDef& solver_of(const CoarseSpec& cs) {
  const int i = coarse_solver_index(cs.solver);
  if (i < 0) throw AlignmentError("coarse: unknown solver \"" + cs.solver + "\"");
  return kSolvers[i];
}

}  // namespace

std::span<const CoarseSolverDef> coarse_solvers() { return kSolvers; }

std::vector<std::size_t> coarse_solver_samples(const CoarseSpec& spec, int solver_index,
                                               std::size_t last, double torque_period_s) {
  if (!kSolvers[solver_index].two_epoch) return optimal_indices(spec, last);
  const auto [a, b] = two_epoch_indices(spec, last, torque_period_s);
  return {a, b};
}

int coarse_solver_index(const std::string& id) {
  for (std::size_t i = 0; i < std::size(kSolvers); ++i)
    if (id == kSolvers[i].id) return static_cast<int>(i);
  return -1;
}

std::vector<std::string> coarse_solver_ids() {
  std::vector<std::string> ids;
  for (const auto& s : kSolvers) ids.emplace_back(s.id);
  return ids;
}

Mat3 coarse_solve_C_p_n(const CoarseSetup& setup, const CoarseResult& r, const Timeline& tl,
                        int solver_index) {
  if (r.pairs.empty()) throw AlignmentError("coarse: no samples in the window");
  double sep = 0.0;
  const Mat3 C_ip0_i = kSolvers[solver_index].solve(setup.spec, r.pairs, r.pairs.size() - 1,
                                                    tl.torque_period_s, &sep);
  return C_i_n_at_period(setup.nav.site, tl.torque_period_s, tl.coarse_periods) * C_ip0_i *
         r.C_p_ip0_end;
}

CoarseResult coarse_align(const CoarseSetup& setup, const Measurements& meas) {
  const Timeline& tl = meas.timeline;
  const CoarseSolverDef& solver = solver_of(setup.spec);
  CoarseResult res;
  std::vector<Mat3> C_p_ip0;  // the computer's C_p_ip0 at each sample boundary (Eq 6-7)
  res.pairs = coarse_pairs(setup.nav, meas, &C_p_ip0);
  const auto& pairs = res.pairs;
  if (pairs.size() < 2) throw AlignmentError("coarse: fewer than two samples in the window");

  // History: the same solver on the samples up to each history epoch.
  for (int k : tl.coarse_history_periods()) {
    const double t = tl.t(k);
    Mat3 C_p_n = Mat3::Constant(std::numeric_limits<double>::quiet_NaN());
    try {
      double sep = 0.0;
      const Mat3 C_ip0_i = solver.solve(setup.spec, pairs, static_cast<std::size_t>(k - 1),
                                        tl.torque_period_s, &sep);
      C_p_n = C_i_n_at_period(setup.nav.site, tl.torque_period_s, k) * C_ip0_i * C_p_ip0[k];
    } catch (const AlignmentError&) {
      // too early in the window to separate two gravity directions: left NaN
    }
    res.history_t_s.push_back(t);
    res.history_C_p_n.push_back(C_p_n);
  }

  res.C_ip0_i =
      solver.solve(setup.spec, pairs, pairs.size() - 1, tl.torque_period_s, &res.separation_rad);
  res.C_p_ip0_end = C_p_ip0.back();
  res.C_c_i_end = res.C_ip0_i * res.C_p_ip0_end;  // Eq 5
  res.C_p_n_end = C_i_n_at_period(setup.nav.site, tl.torque_period_s, tl.coarse_periods) *
                  res.C_c_i_end;  // Eq 1
  return res;
}

}  // namespace platalign
