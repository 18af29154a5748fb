#pragma once
/// \file rotation.hpp
/// SO(3) utilities. Name rule (docs/conventions.md): C_a_b maps coordinates in a to b.
#include <Eigen/Dense>

namespace platalign {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

/// [v x]: skew(v) * u == v.cross(u).
Mat3 skew(const Vec3& v);

/// Rodrigues: exp([phi x]) for a rotation vector phi (rad).
Mat3 exp_so3(const Vec3& phi);

/// Principal logarithm: the rotation vector phi with exp_so3(phi) == C, |phi| <= pi.
Vec3 log_so3(const Mat3& C);

/// Unit quaternion of a rotation vector (same rotation as exp_so3).
Quat quat_from_rotvec(const Vec3& phi);

/// Nearest rotation matrix (Frobenius) to M, by SVD (polar decomposition, det = +1).
Mat3 nearest_rotation(const Mat3& M);

/// Active rotation by angle about a coordinate axis (0, 1, 2): exp_so3(angle * e_axis).
Mat3 axis_rotation(int axis, double angle_rad);

/// Small-angle error vector, estimate side: C_est = exp([delta x]) C_true, both C_x_n
/// (so delta is in n axes). Used for alpha, beta, gamma (N, U, E).
Vec3 attitude_error_n(const Mat3& C_p_n_est, const Mat3& C_p_n_true);

/// Orthonormality defect max|C^T C - I|.
double orthonormality_error(const Mat3& C);

/// Inverse right Jacobian of SO(3) applied to w: the rate of the rotation vector rho
/// when exp(rho) is driven by body rate w (Bortz equation).
Vec3 rotvec_rate(const Vec3& rho, const Vec3& w);

}  // namespace platalign
