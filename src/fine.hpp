#pragma once
/// \file fine.hpp
/// Fine alignment (paper §3, Eq 16-21): a closed-loop error-state EKF run while the
/// platform is torqued. The filter sees only the measurements (measurements.hpp) and
/// its own tuning; its model is fine_model.hpp. Errors against the truth are formed by
/// the scoring (scoring.hpp), never here.
#include <string>
#include <vector>

#include "fine_model.hpp"
#include "measurements.hpp"

namespace platalign {

/// What the fine filter is given: its tuning and the computer's site model.
struct FineSetup {
  FineSpec tuning;
  NavSite nav;
  static FineSetup of(const Case& c) { return {c.fine, NavSite::of(c)}; }
};

/// Caches the composed transition of a filter period: schedules hold a rate for many
/// periods, and a filter period whose torque periods all have the cached rate reuses it.
class TransitionCache {
 public:
  /// The per-period transition for computed-frame rate w (recomputed when w changes).
  const PeriodTransition& period(const Vec3& w, double T);
  /// The filter period's transition if every torque period had rate `w_all`, else null.
  const FilterTransition* filter_period(const Vec3& w_all) const {
    return valid_ && w_all == w_filter_ ? &filter_ : nullptr;
  }
  void store_filter_period(const Vec3& w_all, const FilterTransition& ft) {
    filter_ = ft;
    w_filter_ = w_all;
    valid_ = true;
    ++stores_;
  }
  void clear() { valid_ = have_period_ = false; }
  /// Whether `ft` is the stored filter period, unchanged since `stores()` returned `n`.
  bool is_stored(const FilterTransition* ft, unsigned long n) const {
    return ft == &filter_ && n == stores_;
  }
  unsigned long stores() const { return stores_; }

 private:
  bool have_period_ = false, valid_ = false;
  unsigned long stores_ = 0;  ///< how many filter periods were stored
  Vec3 w_period_ = Vec3::Zero(), w_filter_ = Vec3::Zero();
  PeriodTransition period_{};
  FilterTransition filter_;
};

/// Predict over one filter period: x <- Phi x, P <- Phi P Phi^T + Qd. P must be exactly
/// symmetric, and stays so (fine_kernel.hpp: each mirrored pair computed once).
void ekf_predict(StateVec& x, StateMat& P, const FilterTransition& ft);
/// Joseph-form update (fine_kernel.hpp); returns false, changing nothing, if the
/// innovation covariance is not positive. P exactly symmetric, and H = [H_phi, H_D, I]
/// (Eq 19; std::invalid_argument for another accelerometer-bias block).
bool ekf_update(StateVec& x, StateMat& P, const Vec3& z, const MeasJacobian& H, const Mat3& R,
                double* nis = nullptr);

/// The closed loop (Eq 21 in its consistent p-side form): C_c_i <- C_c_i exp([phi x]),
/// phi <- 0; with drift feedback the D_F estimate moves into the computed frame's rate.
struct Feedback {
  int sign = 1;  ///< +1 consistent; -1 flipped (the convention test)
  bool drift = false;
  Vec3 drift_rad_per_s = Vec3::Zero();  ///< drift fed back so far
  /// x: Eq 20's states first (the 9-state filter's, or the augmented filter's whole state).
  void apply(Eigen::Ref<Eigen::VectorXd> x, Mat3& C_c_i);
};

/// One filter epoch's estimate (SI).
struct FineEpoch {
  double t_s = 0.0;
  int period = 0;                 ///< torque period ending at t_s
  Mat3 C_c_n = Mat3::Identity();  ///< corrected estimate of C_p_n
  Mat3 C_c_i = Mat3::Identity();  ///< the corrected computed frame in i
  StateVec x = StateVec::Zero();  ///< phi-hat before the reset; total D_F-hat; K_a0-hat
  StateMat P = StateMat::Zero();  ///< covariance after the update (Eq 20's states)
  /// The normalised innovation squared nu^T S^-1 nu of the epoch's update (nu = z - H x
  /// before it, S = H P H^T + R): chi2(3) for a filter whose model describes the data
  /// (recording_consistency.hpp). The filter's own quantity: no truth.
  double nis = 0.0;
  /// The augmented filter (fine_augmented.hpp) only, else empty: the estimates of the
  /// augmented blocks, and the whole covariance after the update.
  Eigen::VectorXd x_aug;
  Eigen::MatrixXd P_full;
};

struct FineResult {
  std::vector<FineEpoch> epochs;
  bool diverged = false;
  std::string reason;
  /// The augmented filter's blocks in state order (empty: the 9-state filter).
  std::vector<AugmentKind> augmented_kinds;
};

/// What the filter used at one epoch, recorded on request (the covariance analysis,
/// covariance_analysis.hpp, replays the filter's recursion with it): the filter period's
/// transition and process noise, and the measurement Jacobian of the epoch.
struct FineStep {
  FilterTransition ft;
  MeasJacobian H = MeasJacobian::Zero();
};

/// Run the fine phase from the coarse computed frame C_c_i at the end of the window.
FineResult fine_align(const FineSetup& setup, const Measurements& meas, const Mat3& C_c_i_start);
/// The same into `out`, reusing its buffers; with `steps`, also each epoch's FineStep
/// (steps[j-1] for epoch j; the filter's arithmetic is the same with or without it).
void fine_align(const FineSetup& setup, const Measurements& meas, const Mat3& C_c_i_start,
                FineResult& out, std::vector<FineStep>* steps = nullptr);

/// Runs filtered side by side (fine_align_lanes).
inline constexpr int kFineLanes = 2;

/// The 9-state filter of kFineLanes runs at once: one run per lane of the covariance
/// arithmetic (fine_kernel.hpp), the rest of each run's recursion on its own. Every
/// result is fine_align's bit for bit (tests/test_fine.cpp); the runs share the setup and
/// the timeline (std::logic_error otherwise, and for an augmented filter). An epoch whose
/// lanes differ in H_D's structure (instantaneous and period-mean samples side by side)
/// is updated lane by lane.
void fine_align_lanes(const FineSetup& setup, const Measurements* const meas[kFineLanes],
                      const Mat3 C_c_i_start[kFineLanes], FineResult* const out[kFineLanes]);

}  // namespace platalign
