#include "rotation.hpp"

#include <cmath>

namespace platalign {

Vec3 log_so3(const Mat3& C) {
  // Small angles (every attitude error the alignment scores): the antisymmetric part
  // a = vee(C - C^T)/2 = sin(theta) n, and theta/sin(theta) = asin(s)/s by its series in
  // s^2 = |a|^2 <= kLogSeriesS2 (the next term, 35 s^8/1152, is below 4e-22). The trace
  // test keeps theta < pi/2, where |a| determines theta.
  const double tr = C.trace();
  if (tr > 1.0) {
    const Vec3 a(0.5 * (C(2, 1) - C(1, 2)), 0.5 * (C(0, 2) - C(2, 0)), 0.5 * (C(1, 0) - C(0, 1)));
    const double s2 = a.squaredNorm();
    if (s2 <= kLogSeriesS2)
      return (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0 + s2 * (5.0 / 112.0)))) * a;
  }
  // Otherwise via the quaternion: robust up to pi.
  Quat q(C);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < 1e-300) return Vec3::Zero();
  const double theta = 2.0 * std::atan2(s, q.w());
  return (theta / s) * v;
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
