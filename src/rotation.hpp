#pragma once
/// \file rotation.hpp
/// SO(3) utilities. Name rule (docs/conventions.md): C_a_b maps coordinates in a to b.
#include <Eigen/Dense>
#include <array>
#include <cmath>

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
/// log_so3's series switch: |sin(theta)|^2 below it (theta below 3.2e-3 rad, 11 arcmin).
inline constexpr double kLogSeriesS2 = 1e-5;

/// Unit quaternion of a rotation vector (same rotation as exp_so3).
Quat quat_from_rotvec(const Vec3& phi);

/// Nearest rotation matrix (Frobenius) to M: for det M > 0 the orthogonal polar factor,
/// by Newton's iteration; otherwise (and if it does not converge) by the SVD, det = +1.
Mat3 nearest_rotation(const Mat3& M);
namespace rotation_detail {
/// The orthogonal polar factor R of M (M = R S, S symmetric positive definite) by Newton's
/// iteration, for det M > 0: the number of steps it took, or 0 if it did not converge
/// (R then unset). nearest_rotation's fast path.
int polar_factor_newton(const Mat3& M, Mat3& R);
}  // namespace rotation_detail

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

// --- inline: the exponentials are called per torque period in the truth chain ---------

namespace rotation_detail {

/// Below this theta^2 (0.5 rad) the rotation coefficients are taken from their Taylor
/// series in theta^2 (Horner, 9 terms: truncation < 1e-22, rounding ~1 ulp): as exact as
/// sin/cos, without their cost, and free of the cancellation in 1 - cos at small angles.
inline constexpr double kSeriesTheta2 = 0.25;
inline constexpr int kSeriesTerms = 9;

/// c[n] = (-1)^n / (2n + offset)!, n = 0 .. kSeriesTerms-1.
constexpr std::array<double, kSeriesTerms> alternating_inverse_factorials(int offset) {
  std::array<double, kSeriesTerms> c{};
  for (int n = 0; n < kSeriesTerms; ++n) {
    double f = 1.0;
    for (int i = 2; i <= 2 * n + offset; ++i) f *= i;
    c[static_cast<std::size_t>(n)] = (n % 2 == 0 ? 1.0 : -1.0) / f;
  }
  return c;
}
inline constexpr auto kSinc = alternating_inverse_factorials(1);     // sin x / x = sum c x^2n
inline constexpr auto kCos = alternating_inverse_factorials(0);      // cos x
inline constexpr auto kVersine = alternating_inverse_factorials(2);  // (1 - cos x) / x^2

inline double horner(const std::array<double, kSeriesTerms>& c, double x2) {
  double r = c[kSeriesTerms - 1];
  for (int n = kSeriesTerms - 2; n >= 0; --n) r = r * x2 + c[static_cast<std::size_t>(n)];
  return r;
}

}  // namespace rotation_detail

inline Mat3 skew(const Vec3& v) {
  Mat3 S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

inline Mat3 exp_so3(const Vec3& phi) {
  using namespace rotation_detail;
  const double theta2 = phi.squaredNorm();
  const Mat3 K = skew(phi);
  double a, b;  // exp = I + a K + b K^2
  if (theta2 < kSeriesTheta2) {
    a = horner(kSinc, theta2);
    b = horner(kVersine, theta2);
  } else {
    const double theta = std::sqrt(theta2);
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  return Mat3::Identity() + a * K + b * K * K;
}

inline Quat quat_from_rotvec(const Vec3& phi) {
  using namespace rotation_detail;
  const double theta2 = phi.squaredNorm();
  double c, k;  // q = (cos(theta/2), k phi), k = sin(theta/2) / theta
  if (theta2 < kSeriesTheta2) {
    const double half2 = 0.25 * theta2;
    c = horner(kCos, half2);
    k = 0.5 * horner(kSinc, half2);
  } else {
    const double theta = std::sqrt(theta2);
    c = std::cos(0.5 * theta);
    k = std::sin(0.5 * theta) / theta;
  }
  return Quat(c, k * phi.x(), k * phi.y(), k * phi.z());
}

}  // namespace platalign
