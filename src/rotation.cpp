#include "rotation.hpp"

#include <cmath>

namespace platalign {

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
