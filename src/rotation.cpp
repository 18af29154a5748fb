#include "rotation.hpp"

#include <cmath>

namespace platalign {

Vec3 log_so3(const Mat3& C) {
  // C is a rotation to rounding (as every caller's is). Small angles (every attitude
  // error the alignment scores): the antisymmetric part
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

namespace {

/// The nearest rotation by the SVD: M = U S V^T, R = U diag(1, 1, det(U V^T)) V^T.
Mat3 nearest_rotation_svd(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

}  // namespace

namespace rotation_detail {

int polar_factor_newton(const Mat3& M, Mat3& R) {
  // Newton's iteration X <- (g X + X^-T / g) / 2 (Higham 1986), with the scaling
  // g = sqrt(|X^-1|_F / |X|_F) while X is far from orthogonal. Its error squares at every
  // step (e' ~ e^2 / 2), so once a step moves X by at most 1e-8 the result is orthogonal
  // to rounding.
  constexpr int kMaxSteps = 40;
  // The scaling's ratio of squared norms over- or underflows for |M| outside about
  // 1e-77 .. 1e77: such an M is first scaled by a power of two (exact; the polar factor
  // is that of M). Inside that range M is taken as it is.
  const double largest = M.cwiseAbs().maxCoeff();
  const bool extreme =
      std::isfinite(largest) && largest > 0.0 && (largest > 0x1p200 || largest < 0x1p-200);
  const int e = extreme ? std::ilogb(largest) : 0;
  Mat3 X = extreme ? Mat3(M.unaryExpr([e](double v) { return std::scalbn(v, -e); })) : M;
  bool scaled = true;
  for (int step = 1; step <= kMaxSteps; ++step) {
    Mat3 X_invT;  // X^-T = cofactors / det
    X_invT.col(0) = X.col(1).cross(X.col(2));
    X_invT.col(1) = X.col(2).cross(X.col(0));
    X_invT.col(2) = X.col(0).cross(X.col(1));
    const double det = X.col(0).dot(X_invT.col(0));
    if (!(det > 0.0)) return 0;
    X_invT /= det;
    const double g = scaled ? std::sqrt(std::sqrt(X_invT.squaredNorm() / X.squaredNorm())) : 1.0;
    const Mat3 next = 0.5 * (g * X + X_invT / g);
    const double moved = (next - X).norm();
    X = next;
    scaled = moved > 1e-2;
    if (moved <= 1e-8) {
      R = X;
      return step;
    }
  }
  return 0;
}

}  // namespace rotation_detail

Mat3 nearest_rotation(const Mat3& M) {
  // For det M > 0 the nearest rotation is the orthogonal factor of the polar decomposition
  // M = R S. A reflection (det M <= 0), or an iteration that has not converged, takes the
  // SVD.
  Mat3 R;
  if (M.allFinite() && M.determinant() > 0.0 && rotation_detail::polar_factor_newton(M, R) > 0)
    return R;
  return nearest_rotation_svd(M);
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
