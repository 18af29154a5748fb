#pragma once
/// \file scoring.hpp
/// The one place where estimates meet the truth: alignment errors alpha, beta, gamma
/// (attitude_error_n, about N, U, E), state-estimation errors (truth - estimate) of
/// every block of kStateLayout, the filter's own sigmas, and the NEES. The estimators
/// (coarse.hpp, fine.hpp) never see what is computed here.
#include <string>
#include <vector>

#include "coarse.hpp"
#include "fine.hpp"
#include "truth.hpp"

namespace platalign {

/// One fine epoch scored against the truth (SI).
struct FineEpochScore {
  double t_s = 0.0;
  Vec3 abg = Vec3::Zero();            ///< alpha, beta, gamma: estimate vs truth, n axes
  Vec3 abg_sigma = Vec3::Zero();      ///< the filter's 1-sigma of alpha, beta, gamma
  StateVec error = StateVec::Zero();  ///< truth - estimate (attitude block: log(C_c^T C_p))
  StateVec sigma = StateVec::Zero();  ///< sqrt(diag P)
  double nees = 0.0;                  ///< error^T P^-1 error, over every state of the filter
  /// The augmented filter's blocks (fine_augmented.hpp), else empty: truth - estimate and
  /// the filter's 1-sigma, in state order after Eq 20's nine.
  Eigen::VectorXd aug_error, aug_sigma;
};

struct RunScore {
  Vec3 coarse_abg = Vec3::Zero();        ///< at the window end
  std::vector<Vec3> coarse_history_abg;  ///< at each history epoch (NaN if none)
  /// Window-end error of every coarse solver on the same samples (coarse_solvers()
  /// order; NaN where a solver fails).
  std::vector<Vec3> coarse_abg_by_solver;
  std::vector<FineEpochScore> fine;  ///< one per filter epoch
};

/// The true value of a non-attitude state block in a run (what its estimate is scored
/// against), written to out[0..size). Throws std::logic_error for a block it does not
/// know: a new block must say here what it estimates.
void true_state(const StateBlock& block, const SensorErrors& errors, double* out);

/// The true value of an augmented block (fine_augmented.hpp) in a run, in its component
/// order (fine_augmented.hpp component_name), written to out[0..size).
void true_augmented_state(AugmentKind kind, const SensorErrors& errors, double* out);

/// The attitude beyond which the filter's small-angle model is broken (rad).
inline constexpr double kSmallAngleLimitRad = 0.1;

/// Score the coarse phase: final and history errors, and every solver on the run's pairs.
void score_coarse(const CoarseSetup& setup, const Trajectory& sim, const CoarseResult& coarse,
                  RunScore& out);
/// Score the fine epochs. Returns a failure reason (empty if none): the first epoch whose
/// true attitude error leaves the small-angle model (the filter has then diverged).
std::string score_fine(const Trajectory& sim, const RunDraws& draws, const FineResult& fine,
                       RunScore& out);
/// score_fine of kFineLanes runs of the 9-state filter, their NEES side by side
/// (inverse_quadratic_form_lanes): each score and failure score_fine's bit for bit.
void score_fine_lanes(const Trajectory* const sim[kFineLanes],
                      const RunDraws* const draws[kFineLanes],
                      const FineResult* const fine[kFineLanes], RunScore* const out[kFineLanes],
                      std::string failure[kFineLanes]);

}  // namespace platalign
