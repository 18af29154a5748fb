#include "rotation.hpp"

#include <array>
#include <cmath>

namespace platalign {

Mat3 skew(const Vec3& v) {
  Mat3 S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

namespace {

/// Below this theta^2 (0.5 rad) the rotation coefficients are taken from their Taylor
/// series in theta^2 (Horner, 9 terms: truncation < 1e-22, rounding ~1 ulp): as exact as
/// sin/cos, without their cost, and free of the cancellation in 1 - cos at small angles.
constexpr double kSeriesTheta2 = 0.25;
constexpr int kSeriesTerms = 9;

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
constexpr auto kSinc = alternating_inverse_factorials(1);     // sin x / x = sum c x^2n
constexpr auto kCos = alternating_inverse_factorials(0);      // cos x
constexpr auto kVersine = alternating_inverse_factorials(2);  // (1 - cos x) / x^2

double horner(const std::array<double, kSeriesTerms>& c, double x2) {
  double r = c[kSeriesTerms - 1];
  for (int n = kSeriesTerms - 2; n >= 0; --n) r = r * x2 + c[static_cast<std::size_t>(n)];
  return r;
}

}  // namespace

Mat3 exp_so3(const Vec3& phi) {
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

Vec3 log_so3(const Mat3& C) {
  // Via the quaternion: robust near 0 and near pi.
  Quat q(C);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < 1e-300) return Vec3::Zero();
  const double theta = 2.0 * std::atan2(s, q.w());
  return (theta / s) * v;
}

Quat quat_from_rotvec(const Vec3& phi) {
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

Mat3 nearest_rotation(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Mat3 axis_rotation(int axis, double angle_rad) {
  Vec3 phi = Vec3::Zero();
  phi(axis) = angle_rad;
  return exp_so3(phi);
}

Vec3 attitude_error_n(const Mat3& C_p_n_est, const Mat3& C_p_n_true) {
  return log_so3(C_p_n_est * C_p_n_true.transpose());
}

double orthonormality_error(const Mat3& C) {
  return (C.transpose() * C - Mat3::Identity()).cwiseAbs().maxCoeff();
}

Vec3 rotvec_rate(const Vec3& rho, const Vec3& w) {
  const double theta2 = rho.squaredNorm();
  // coefficient (1/theta^2)(1 - (theta/2) cot(theta/2)); series 1/12 + theta^2/720 for small.
  double c;
  if (theta2 < 1e-8) {
    c = 1.0 / 12.0 + theta2 / 720.0;
  } else {
    const double theta = std::sqrt(theta2);
    c = (1.0 - 0.5 * theta / std::tan(0.5 * theta)) / theta2;
  }
  const Vec3 rxw = rho.cross(w);
  return w + 0.5 * rxw + c * rho.cross(rxw);
}

}  // namespace platalign
