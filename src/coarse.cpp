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

std::vector<VectorPair> coarse_pairs(const Case& c, const Trajectory& traj,
                                     std::vector<Mat3>* C_p_ip0_at) {
  const int Kc = c.coarse_periods();
  const double T = c.timing.torque_period_s;
  const Vec3 f_n = f_static_n(traj.g_mps2);
  const bool mean = c.accelerometer.sample == SampleKind::kPeriodMean;
  std::vector<VectorPair> pairs;
  pairs.reserve(Kc);
  Mat3 C_p_ip0 = Mat3::Identity();  // Eq 6-7: from the commands only
  if (C_p_ip0_at) C_p_ip0_at->assign(1, C_p_ip0);
  for (int k = 1; k <= Kc; ++k) {
    const Vec3& w = traj.w_cmd_p[k - 1];
    VectorPair p;
    if (mean) {
      // A period mean belongs to the period mid-point (exact to O((w T)^2)).
      p.t_s = (k - 0.5) * T;
      p.z_ip0 = C_p_ip0 * exp_so3(w * (0.5 * T)) * traj.f_meas_p[k - 1];
    }
    C_p_ip0 = C_p_ip0 * exp_so3(w * T);
    if (C_p_ip0_at) C_p_ip0_at->push_back(C_p_ip0);
    if (!mean) {
      p.t_s = k * T;
      p.z_ip0 = C_p_ip0 * traj.f_meas_p[k - 1];  // Z_a^ip0 = C_p_ip0 Z_a
    }
    p.r_i = C_i_n(c.site, p.t_s).transpose() * f_n;  // Eq 13: C_n_i (-g_n)
    pairs.push_back(p);
  }
  return pairs;
}

namespace {

/// Solve with the pairs [0, last] (inclusive); throws AlignmentError when degenerate.
Mat3 solve_upto(const Case& c, const CoarseSpec& cs, const std::vector<VectorPair>& pairs,
                std::size_t last, double* separation) {
  const double T = c.timing.torque_period_s;
  auto index_of = [&](double t_s, std::size_t fallback) {
    if (t_s < 0.0) return fallback;
    return static_cast<std::size_t>(std::lround(t_s / T)) - 1;
  };
  if (cs.solver == CoarseSolver::kOptimal) {
    std::vector<VectorPair> used;
    for (std::size_t i = 0; i <= last; i += static_cast<std::size_t>(cs.stride)) used.push_back(pairs[i]);
    if (used.back().t_s != pairs[last].t_s) used.push_back(pairs[last]);
    *separation = angle_between(used.front().r_i, used.back().r_i);
    if (used.size() < 2 || *separation < cs.min_separation_rad)
      throw AlignmentError("coarse (optimal): the gravity directions span only " +
                           std::to_string(*separation / units::arcsec) +
                           " arcsec, below coarse.min_separation_arcsec (window too short or "
                           "site at a pole)");
    return solve_optimal(used);
  }
  const std::size_t a = std::min(index_of(cs.epoch_a_s, 0), last);
  const std::size_t b = std::min(index_of(cs.epoch_b_s, last), last);
  *separation = angle_between(pairs[a].r_i, pairs[b].r_i);
  if (b <= a || *separation < cs.min_separation_rad)
    throw AlignmentError(std::string("coarse (") + to_string(cs.solver) +
                         "): the gravity directions at the two epochs are " +
                         std::to_string(*separation / units::arcsec) +
                         " arcsec apart, below coarse.min_separation_arcsec (window too short "
                         "or site at a pole)");
  return cs.solver == CoarseSolver::kPaper ? solve_paper(pairs[a], pairs[b])
                                           : solve_triad(pairs[a], pairs[b]);
}

}  // namespace

Mat3 coarse_solve(const Case& c, const std::vector<VectorPair>& pairs, CoarseSolver solver) {
  CoarseSpec cs = c.coarse;
  cs.solver = solver;
  double sep = 0.0;
  if (pairs.empty()) throw AlignmentError("coarse: no samples in the window");
  return solve_upto(c, cs, pairs, pairs.size() - 1, &sep);
}

CoarseResult coarse_align(const Case& c, const Trajectory& traj) {
  CoarseResult res;
  std::vector<Mat3> C_p_ip0;  // the computer's C_p_ip0 at each sample boundary (Eq 6-7)
  res.pairs = coarse_pairs(c, traj, &C_p_ip0);
  const auto& pairs = res.pairs;
  if (pairs.size() < 2) throw AlignmentError("coarse: fewer than two samples in the window");
  const double T = c.timing.torque_period_s;

  // History: the same solver on the samples up to each history epoch.
  const int step = static_cast<int>(std::lround(c.coarse.history_step_s / T));
  for (int k = step; k <= static_cast<int>(pairs.size()); k += step) {
    const double t = k * T;
    Mat3 C_p_n = Mat3::Constant(std::numeric_limits<double>::quiet_NaN());
    try {
      double sep = 0.0;
      const Mat3 C_ip0_i = solve_upto(c, c.coarse, pairs, static_cast<std::size_t>(k - 1), &sep);
      C_p_n = C_i_n(c.site, t) * C_ip0_i * C_p_ip0[k];
    } catch (const AlignmentError&) {
      // too early in the window to separate two gravity directions: left NaN
    }
    res.history_t_s.push_back(t);
    res.history_C_p_n.push_back(C_p_n);
  }

  res.C_ip0_i = solve_upto(c, c.coarse, pairs, pairs.size() - 1, &res.separation_rad);
  res.C_p_ip0_end = C_p_ip0.back();
  res.C_c_i_end = res.C_ip0_i * res.C_p_ip0_end;                         // Eq 5
  res.C_p_n_end = C_i_n(c.site, c.timing.coarse_duration_s) * res.C_c_i_end;  // Eq 1
  return res;
}

}  // namespace platalign
