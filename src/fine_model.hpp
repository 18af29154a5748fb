#pragma once
/// \file fine_model.hpp
/// The fine filter's model (paper §3, Eq 18-20), everything the EKF knows about the
/// platform: the error-state layout as data, the exact discretisation of the error
/// dynamics over one torque period, the measurement model for both sample kinds, and
/// P0, Qd and R from the case's filter tuning. Conventions (docs/conventions.md):
/// C_p_i = C_c_i exp([phi x]) with phi in c/p axes, so phi' = -[w x] phi + D_F (Eq 18)
/// and Z = f_meas - C_n_c f_n = [g_c x] phi + K_a0 with g_c = C_n_c f_n (Eq 19).
///
/// Adding a state block: append it to kStateLayout, give it its rows in
/// period_phi()/period_noise()/FilterTransition, its columns in the measurement models
/// and its P0 in initial_covariance(); the scoring names its true value
/// (scoring.cpp, true_state()). Storage, statistics, report, HTML, CSV and trace
/// iterate the layout and need no change.
#include <array>

#include "case.hpp"
#include "rotation.hpp"
#include "units.hpp"

namespace platalign {

/// One block of the error state, described once for every consumer.
struct StateBlock {
  const char* id;          ///< key stem in reports and CSV: "phi", "drift", "bias"
  const char* symbol;      ///< as printed: "phi", "D_F", "K_a0"
  const char* title;       ///< what it is
  int offset;              ///< first index in the state vector
  int size;                ///< number of components (named x, y, z, ...)
  const char* unit;        ///< report unit key: "arcsec", "deg_per_h", "ug"
  const char* unit_label;  ///< printed unit
  double unit_si;          ///< one report unit in SI
  bool attitude;           ///< the attitude block: reported as alpha, beta, gamma in n axes
};

/// Eq 20: X = [phi, D_F, K_a0].
inline constexpr std::array<StateBlock, 3> kStateLayout = {{
    {"phi", "phi", "attitude error", 0, 3, "arcsec", "\u2033", units::arcsec, true},
    {"drift", "D_F", "gyro drift", 3, 3, "deg_per_h", "deg/h", units::deg_per_h, false},
    {"bias", "K_a0", "accelerometer bias", 6, 3, "ug", "\u00B5g", units::micro_g, false},
}};

inline constexpr int kStates = [] {
  int n = 0;
  for (const auto& b : kStateLayout) n += b.size;
  return n;
}();
/// Offsets the model equations refer to by name.
inline constexpr int kPhi = kStateLayout[0].offset;
inline constexpr int kDrift = kStateLayout[1].offset;
inline constexpr int kAccBias = kStateLayout[2].offset;

/// Axis names of block components.
inline constexpr std::array<const char*, 3> kAxisNames = {"x", "y", "z"};

using StateVec = Eigen::Matrix<double, kStates, 1>;
using StateMat = Eigen::Matrix<double, kStates, kStates>;
using MeasJacobian = Eigen::Matrix<double, 3, kStates>;

/// Exact discretisation over one torque period of constant computed-frame rate w.
struct PeriodTransition {
  Mat3 A;      ///< exp(-[w x] T): phi -> phi
  Mat3 Gamma;  ///< int_0^T exp(-[w x] s) ds: D_F -> phi (and held gyro noise -> phi)
};
PeriodTransition period_transition(const Vec3& w, double T);

/// Process noise of the model, SI (from FineSpec).
struct ProcessNoise {
  double sigma_g = 0.0;  ///< gyro rate noise held per torque period, rad/s
  double q_drift = 0.0;  ///< drift random-walk PSD, (rad/s)^2/s
  double q_bias = 0.0;   ///< accelerometer-bias random-walk PSD, (m/s^2)^2/s
  static ProcessNoise of(const FineSpec& f);
};

/// Eq 18 over one torque period as a dense matrix: Phi_k = I with [A, Gamma] in the phi
/// rows (for tests and for the trace; the filter uses the structure below).
StateMat period_phi(const PeriodTransition& k);
/// Qd_k of one torque period: held gyro noise through Gamma, random walks on D_F, K_a0.
StateMat period_noise(const PeriodTransition& k, const ProcessNoise& q, double T);

/// The transition and process noise of one filter period, composed torque period by
/// torque period: Phi <- Phi_k Phi, Qd <- Phi_k Qd Phi_k^T + Qd_k. The model's structure
/// is used: every block other than phi is a random constant or random walk, so Phi is
/// the identity except its phi rows [A, G, 0], and Qd has only the phi-phi, phi-D, D-D
/// and K-K blocks. A new block that couples into phi adds its column to the phi rows here.
struct FilterTransition {
  Mat3 A = Mat3::Identity();        ///< phi -> phi over the filter period
  Mat3 G = Mat3::Zero();            ///< D_F -> phi over the filter period
  StateMat Qd_ = StateMat::Zero();  ///< process noise, by blocks (see above)
  StateMat Phi() const;             ///< dense Phi
  const StateMat& Qd() const { return Qd_; }
  void append(const PeriodTransition& k, const ProcessNoise& q, double T);
  void append(const PeriodTransition& k, double sigma_g, double q_drift, double q_bias, double T) {
    append(k, ProcessNoise{sigma_g, q_drift, q_bias}, T);
  }
};

/// The filter's prediction of one accelerometer sample and its Jacobian (Eq 19).
struct MeasurementModel {
  Vec3 f_pred_p = Vec3::Zero();  ///< g_c (instantaneous) or its period mean
  MeasJacobian H = MeasJacobian::Zero();
};

/// Eq 19 for an instantaneous sample at t_e: g_c = C_n_c f_n, H = [[g_c x], 0, I].
MeasurementModel instantaneous_measurement(const Mat3& C_c_n, const Vec3& f_n);
/// Eq 19 for a period mean over (t_e - T, t_e]: quadrature of the computer's own
/// model, phi at the nodes expressed through phi(t_e) (docs/algorithm.md §6).
/// C_c_i_start: computed frame at t_e - T; w: its rate over the period.
MeasurementModel period_mean_measurement(const Mat3& C_e_n, const Mat3& C_c_i_start, const Vec3& w,
                                         double t_e, double T, const Vec3& f_n);
/// H of an instantaneous sample alone (the Jacobian tests use it).
MeasJacobian measurement_jacobian(const Vec3& g_c);

/// P0 (§4.1 and the case): attitude sigmas given in n axes (level, azimuth) rotated into
/// c with the computed attitude at the start of the fine phase; D_F and K_a0 diagonal.
StateMat initial_covariance(const FineSpec& f, const Mat3& C_c_n);
/// R: white accelerometer noise per axis.
Mat3 measurement_covariance(const FineSpec& f);

}  // namespace platalign
