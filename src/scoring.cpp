#include "scoring.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "fine_augmented.hpp"
#include "fine_kernel.hpp"
#include "linalg.hpp"

namespace platalign {

void true_state(const StateBlock& block, const SensorErrors& e, double* out) {
  const std::string id = block.id;
  const Vec3* v = id == "drift" ? &e.k_g0 : id == "bias" ? &e.K_a0 : nullptr;
  if (!v) throw std::logic_error(std::string("scoring: no true value for state block ") + block.id);
  for (int i = 0; i < 3; ++i) out[i] = (*v)(i);
}

void true_augmented_state(AugmentKind kind, const SensorErrors& e, double* out) {
  const auto off_diagonals = [out](const Mat3& C) {  // (xy, xz, yx, yz, zx, zy) of I + E
    const int idx[6][2] = {{0, 1}, {0, 2}, {1, 0}, {1, 2}, {2, 0}, {2, 1}};
    for (int i = 0; i < 6; ++i) out[i] = C(idx[i][0], idx[i][1]);
  };
  const auto row_major = [out](const Mat3& K) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) out[3 * i + j] = K(i, j);
  };
  const auto vec3 = [out](const Vec3& v) {
    for (int i = 0; i < 3; ++i) out[i] = v(i);
  };
  switch (kind) {
    case AugmentKind::kTorquerScaleFactor:
      return vec3(e.dK_G);
    case AugmentKind::kTorquerMisalignment:
      return off_diagonals(e.C_sg_p);
    case AugmentKind::kGSensitiveDrift:
      return row_major(e.K_g1);
    case AugmentKind::kDriftCrossTerms:
      return row_major(e.K_g3);
    case AugmentKind::kAccScaleFactor:
      return vec3(e.K_a1);
    case AugmentKind::kAccAsymmetry:
      return vec3(e.K_a1s);
    case AugmentKind::kAccMisalignment:
      return off_diagonals(e.C_p_sa);
  }
  throw std::logic_error("scoring: no true value for an augmented block");
}

void score_coarse(const CoarseSetup& setup, const Trajectory& sim, const CoarseResult& coarse,
                  RunScore& out) {
  const Timeline& tl = sim.meas.timeline;
  const Vec3 nan = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  const Mat3& C_p_n_end = sim.truth.C_p_n[tl.coarse_periods];
  out.coarse_abg = attitude_error_n(coarse.C_p_n_end, C_p_n_end);
  out.coarse_history_abg.clear();
  const std::vector<int> ks = tl.coarse_history_periods();
  for (std::size_t i = 0; i < coarse.history_C_p_n.size(); ++i) {
    const Mat3& est = coarse.history_C_p_n[i];
    out.coarse_history_abg.push_back(est.allFinite() ? attitude_error_n(est, sim.truth.C_p_n[ks[i]])
                                                     : nan);
  }
  const auto solvers = coarse_solvers();
  out.coarse_abg_by_solver.assign(solvers.size(), nan);
  for (std::size_t s = 0; s < solvers.size(); ++s) {
    try {
      out.coarse_abg_by_solver[s] =
          attitude_error_n(coarse_solve_C_p_n(setup, coarse, tl, static_cast<int>(s)), C_p_n_end);
    } catch (const AlignmentError&) {
      // this solver cannot solve this window: NaN
    }
  }
}

namespace {

/// score_fine; with `defer_nees`, the 9-state filter's NEES is left NaN (for
/// score_nees_lanes).
std::string score_fine_impl(const Trajectory& sim, const RunDraws& draws, const FineResult& fine,
                            RunScore& out, bool defer_nees) {
  out.fine.clear();
  out.fine.reserve(fine.epochs.size());
  StateVec truth = StateVec::Zero();  // the true value of every non-attitude state
  for (const StateBlock& b : kStateLayout)
    if (!b.attitude) true_state(b, draws.errors, truth.data() + b.offset);
  // The augmented blocks' true values, in state order (empty for the 9-state filter).
  Eigen::VectorXd aug_truth;
  if (!fine.epochs.empty() && fine.epochs.front().x_aug.size() > 0) {
    aug_truth.resize(fine.epochs.front().x_aug.size());
    int i = 0;
    for (const AugmentKind k : fine.augmented_kinds) {
      true_augmented_state(k, draws.errors, aug_truth.data() + i);
      i += augment_info(k).size;
    }
    if (i != aug_truth.size()) throw std::logic_error("score_fine: augmented layout mismatch");
  }
  for (const FineEpoch& ep : fine.epochs) {
    FineEpochScore& s = out.fine.emplace_back();  // in place
    s.t_s = ep.t_s;
    const Mat3& C_p_n_true = sim.truth.C_p_n[ep.period];
    s.abg = attitude_error_n(ep.C_c_n, C_p_n_true);
    s.sigma = ep.P.diagonal().cwiseMax(0.0).cwiseSqrt();
    const Mat3 P_n = ep.C_c_n * ep.P.block<3, 3>(kPhi, kPhi) * ep.C_c_n.transpose();
    s.abg_sigma = P_n.diagonal().cwiseMax(0.0).cwiseSqrt();
    for (const StateBlock& b : kStateLayout) {
      if (b.attitude) {
        // phi after the reset: C_p_i = C_c_i exp([phi x]) (docs/conventions.md), i.e.
        // exp([phi x]) = C_c_i^T C_p_i = C_c_n^T C_p_n = C_c_n^T exp(-[abg x]) C_c_n, so
        // phi = -C_c_n^T abg exactly: the same rotation as abg, seen in the computed frame.
        s.error.segment<3>(b.offset) = -(ep.C_c_n.transpose() * s.abg);
      } else {
        for (int i = b.offset; i < b.offset + b.size; ++i) s.error(i) = truth(i) - ep.x(i);
      }
    }
    if (aug_truth.size() == 0) {
      s.nees = defer_nees ? std::numeric_limits<double>::quiet_NaN()
                          : inverse_quadratic_form(ep.P, s.error);  // +inf: P not positive
    } else {
      s.aug_error = aug_truth - ep.x_aug;
      s.aug_sigma = ep.P_full.diagonal().tail(aug_truth.size()).cwiseMax(0.0).cwiseSqrt();
      // Over Eq 20's states and every augmented component with variance: one of prior
      // sigma 0 keeps a zero row and column in P (nothing reaches it) and, held at the
      // truth's mean, a zero error; one with an error and no variance is kept, and its
      // NEES is infinite.
      std::vector<int> kept;
      for (int i = 0; i < kStates; ++i) kept.push_back(i);
      for (int i = 0; i < aug_truth.size(); ++i)
        if (ep.P_full(kStates + i, kStates + i) > 0.0 || s.aug_error(i) != 0.0)
          kept.push_back(kStates + i);
      const int n = static_cast<int>(kept.size());
      Eigen::VectorXd e(n);
      Eigen::MatrixXd P(n, n);
      for (int a = 0; a < n; ++a) {
        e(a) = kept[a] < kStates ? s.error(kept[a]) : s.aug_error(kept[a] - kStates);
        for (int b = 0; b < n; ++b) P(a, b) = ep.P_full(kept[a], kept[b]);
      }
      s.nees = inverse_quadratic_form(P, e);
    }
    if (!s.abg.allFinite() || s.abg.cwiseAbs().maxCoeff() > kSmallAngleLimitRad)
      return "fine filter diverged: attitude error beyond 0.1 rad (small-angle model broken) at t "
             "= " +
             std::to_string(ep.t_s) + " s";
  }
  return "";
}

}  // namespace

std::string score_fine(const Trajectory& sim, const RunDraws& draws, const FineResult& fine,
                       RunScore& out) {
  return score_fine_impl(sim, draws, fine, out, false);
}

void score_fine_lanes(const Trajectory* const sim[kFineLanes],
                      const RunDraws* const draws[kFineLanes],
                      const FineResult* const fine[kFineLanes], RunScore* const out[kFineLanes],
                      std::string failure[kFineLanes]) {
  for (int l = 0; l < kFineLanes; ++l) {
    if (!fine[l]->augmented_kinds.empty())
      throw std::logic_error("score_fine_lanes: for the 9-state filter only");
    failure[l] = score_fine_impl(*sim[l], *draws[l], *fine[l], *out[l], true);
  }
  // The NEES deferred above, the runs' epochs side by side.
  using V = fine_kernel::LaneVector<kFineLanes>::type;
  std::size_t common = out[0]->fine.size();
  for (int l = 0; l < kFineLanes; ++l) common = std::min(common, out[l]->fine.size());
  for (std::size_t e = 0; e < common; ++e) {
    const double* P[kFineLanes];
    const double* err[kFineLanes];
    double nees[kFineLanes];
    for (int l = 0; l < kFineLanes; ++l) {
      P[l] = fine[l]->epochs[e].P.data();
      err[l] = out[l]->fine[e].error.data();
    }
    inverse_quadratic_form_lanes<V, kFineLanes>(P, err, nees);
    for (int l = 0; l < kFineLanes; ++l) out[l]->fine[e].nees = nees[l];
  }
  for (int l = 0; l < kFineLanes; ++l)  // a run's epochs beyond the shortest run's
    for (std::size_t e = common; e < out[l]->fine.size(); ++e)
      out[l]->fine[e].nees = inverse_quadratic_form(fine[l]->epochs[e].P, out[l]->fine[e].error);
}

}  // namespace platalign
