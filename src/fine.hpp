#pragma once
/// \file fine.hpp
/// Fine alignment (paper §3, Eq 16-21): a closed-loop error-state EKF run while the
/// platform is torqued. Conventions (docs/conventions.md): C_p_i = C_c_i exp([phi x]), phi in
/// c/p axes; then phi' = -[w x] phi + D_F (Eq 18) and Z = f_meas - C_n_c f_n =
/// [g_c x] phi + K_a0 with g_c = C_n_c f_n (Eq 19 written with the specific force).
#include <string>
#include <vector>

#include "case.hpp"
#include "truth.hpp"

namespace platalign {

/// Error-state layout (Eq 20: X = [phi, D_F, K_a0]).
inline constexpr int kPhi = 0;
inline constexpr int kDrift = 3;
inline constexpr int kAccBias = 6;
inline constexpr int kStates = 9;

using Vec9 = Eigen::Matrix<double, kStates, 1>;
using Mat9 = Eigen::Matrix<double, kStates, kStates>;
using Mat39 = Eigen::Matrix<double, 3, kStates>;

/// Exact discretisation over one torque period of constant computed-frame rate w.
struct PeriodTransition {
  Mat3 A;      ///< exp(-[w x] T): phi -> phi
  Mat3 Gamma;  ///< int_0^T exp(-[w x] s) ds: D_F -> phi (and held gyro noise -> phi)
};
PeriodTransition period_transition(const Vec3& w, double T);

/// The block-structured transition of one filter period, Phi = [[A, G, 0], [0, I, 0],
/// [0, 0, I]], and its process noise, accumulated over the torque periods in blocks
/// (phi-phi, phi-D, D-D, K-K: the others stay zero for this structure).
struct FilterTransition {
  Mat3 A = Mat3::Identity();
  Mat3 G = Mat3::Zero();
  Mat3 Q_pp = Mat3::Zero(), Q_pd = Mat3::Zero(), Q_dd = Mat3::Zero(), Q_kk = Mat3::Zero();
  Mat9 Phi() const;
  Mat9 Qd() const;
  /// Append one torque period: Phi <- Phi_k Phi, Qd <- Phi_k Qd Phi_k^T + Qd_k, where
  /// Qd_k = diag-blocks(sg^2 Gamma Gamma^T, q_D T I, q_K T I).
  void append(const PeriodTransition& k, double sigma_g, double q_drift, double q_bias, double T);
};

/// Eq 19 Jacobian for an instantaneous sample: H = [[g_c x], 0, I].
Mat39 measurement_jacobian(const Vec3& g_c);

/// Predict over one filter period (P <- Phi P Phi^T + Qd, x <- Phi x), using the block
/// structure of Phi; P kept symmetric.
void ekf_predict(Vec9& x, Mat9& P, const FilterTransition& ft);
/// Joseph-form update; returns false if the innovation covariance is not positive.
bool ekf_update(Vec9& x, Mat9& P, const Eigen::Vector3d& z, const Mat39& H, const Mat3& R,
                double* nis = nullptr);

/// P0 (§4.1 and the case): attitude sigmas given in n axes (level, azimuth) rotated into
/// c with the computed attitude at the start of the fine phase; D_F and K_a0 diagonal.
Mat9 initial_covariance(const FineSpec& f, const Mat3& C_c_n);

/// One filter epoch's outputs (SI).
struct FineEpoch {
  double t_s = 0.0;
  Mat3 C_c_n = Mat3::Identity();  ///< corrected estimate of C_p_n
  Vec9 x = Vec9::Zero();          ///< phi-hat before the reset, total D_F-hat, K_a0-hat
  Vec9 sigma = Vec9::Zero();      ///< sqrt(diag P) after the update
  Vec3 abg_sigma = Vec3::Zero();  ///< filter 1-sigma of alpha, beta, gamma (n axes)
  Vec3 abg = Vec3::Zero();        ///< alpha, beta, gamma against the truth (rad)
  Vec3 drift_error = Vec3::Zero();  ///< k_g0 - D_F-hat (rad/s)
  Vec3 bias_error = Vec3::Zero();   ///< K_a0 - K_a0-hat (m/s^2)
  double nees = 0.0;              ///< e^T P^-1 e of the 9-state error after the update
};

struct FineResult {
  std::vector<FineEpoch> epochs;
  bool diverged = false;
  std::string reason;
};

/// Run the fine phase from the coarse computed frame C_c_i(T_c). `truth` (trajectory
/// and draws) is used only to evaluate errors, never by the filter.
FineResult fine_align(const Case& c, const Trajectory& traj, const Mat3& C_c_i_start,
                      const RunDraws& truth);
/// The same into `out`, reusing its buffers.
void fine_align(const Case& c, const Trajectory& traj, const Mat3& C_c_i_start,
                const RunDraws& truth, FineResult& out);

}  // namespace platalign
