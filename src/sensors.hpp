#pragma once
/// \file sensors.hpp
/// Sensor error models of the paper, realised once per run from a case.
#include "case.hpp"
#include "rng.hpp"

namespace platalign {

/// The sensor errors of one run (SI), drawn from the case's RandomTerms.
struct SensorErrors {
  // Accelerometer, Eq 8-9.
  Vec3 K_a0 = Vec3::Zero();        ///< bias, m/s^2
  Vec3 K_a1 = Vec3::Zero();        ///< diagonal scale-factor error, dimensionless
  Vec3 K_a1s = Vec3::Zero();       ///< diagonal asymmetry K_a1*, dimensionless
  Mat3 C_p_sa = Mat3::Identity();  ///< installation (non-orthogonal), dimensionless
  double sigma_a_mps2 = 0.0;       ///< noise per sample, m/s^2
  // Gyro drift, Eq 17.
  Vec3 k_g0 = Vec3::Zero();        ///< drift bias, rad/s
  Mat3 K_g1 = Mat3::Zero();        ///< first-order specific-force terms, (rad/s)/(m/s^2)
  Mat3 K_g3 = Mat3::Zero();        ///< cross terms on [fx fy, fx fz, fy fz], (rad/s)/(m/s^2)^2
  double sigma_g_rad_per_s = 0.0;  ///< white rate noise held per torque period, rad/s
  // Torquer, Eq 16.
  Mat3 C_sg_p = Mat3::Identity();  ///< installation, dimensionless
  Vec3 dK_G = Vec3::Zero();        ///< diagonal torquer scale error, dimensionless

  /// True when the drift depends on the specific force (K_g1 or K_g3 non-zero); only
  /// then has the truth a non-constant rate within a torque period.
  bool has_f_dependent_drift() const;
  /// Torquer transfer (C_sg_p + Delta K_G): platform rate per unit command.
  Mat3 torquer_matrix() const;
};

/// Off-diagonal installation matrix I + E from its 6 components (xy, xz, yx, yz, zx, zy).
Mat3 installation_matrix(const Eigen::Matrix<double, 6, 1>& m);

/// Draw the run's sensor errors from the case (stream kSensorErrors of the run).
SensorErrors draw_sensor_errors(const Case& c, Rng& rng);

/// Eq 8-9 without noise: Z_a = K_a0 + (I + K_a1) a + K_a1* |a|, a = C_p_sa f_p.
Vec3 accelerometer_output(const SensorErrors& e, const Vec3& f_p);

/// Eq 17 without noise and without the bias: the specific-force-dependent drift.
Vec3 drift_f_dependent(const SensorErrors& e, const Vec3& f_p);

}  // namespace platalign
