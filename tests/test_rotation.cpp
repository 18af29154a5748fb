// Unit tests of src/rotation.hpp (SO(3) utilities), against closed forms.
#define BOOST_TEST_MODULE rotation
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "rotation.hpp"
#include "units.hpp"

using namespace platalign;

namespace {

constexpr double kEps = 2.220446049250313e-16;  // DBL_EPSILON

// Test-local generator (fixed seed: reproducible, independent of src/rng).
std::mt19937_64& gen() {
  static std::mt19937_64 g(20240601);
  return g;
}
double urand(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen()); }
Vec3 random_unit() {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v(n(gen()), n(gen()), n(gen()));
  return v.normalized();
}
Vec3 random_rotvec(double max_angle) { return urand(0.0, max_angle) * random_unit(); }

// Closed-form Rodrigues written out element by element (independent of exp_so3).
Mat3 rodrigues_reference(const Vec3& phi) {
  const double th = phi.norm();
  if (th == 0.0) return Mat3::Identity();
  const Vec3 n = phi / th;
  const double c = std::cos(th), s = std::sin(th), v = 1.0 - c;
  Mat3 R;
  R << c + n.x() * n.x() * v, n.x() * n.y() * v - n.z() * s, n.x() * n.z() * v + n.y() * s,
      n.y() * n.x() * v + n.z() * s, c + n.y() * n.y() * v, n.y() * n.z() * v - n.x() * s,
      n.z() * n.x() * v - n.y() * s, n.z() * n.y() * v + n.x() * s, c + n.z() * n.z() * v;
  return R;
}

double max_abs(const Mat3& M) { return M.cwiseAbs().maxCoeff(); }

// Angles used in round-trip tests: generic, tiny and near pi.
std::vector<Vec3> test_rotvecs() {
  std::vector<Vec3> out;
  for (int i = 0; i < 200; ++i) out.push_back(random_rotvec(units::pi - 1e-3));
  for (double th : {1e-12, 3e-10, 1e-8, 1e-6, 1e-4, 1e-3}) out.push_back(th * random_unit());
  for (double d : {1e-2, 1e-4, 1e-6, 1e-8}) out.push_back((units::pi - d) * random_unit());
  out.push_back((units::pi - 1e-6) * Vec3::UnitX());
  out.push_back((units::pi - 1e-6) * Vec3::UnitZ());
  return out;
}

}  // namespace

BOOST_AUTO_TEST_CASE(skew_is_cross_product) {
  for (int i = 0; i < 100; ++i) {
    const Vec3 v = Vec3::Random() * 10.0, u = Vec3::Random() * 10.0;
    // Both sides are the same 6 products and 3 differences in a different order:
    // exact up to a few ulp of the largest product (|v||u| <= 300).
    BOOST_TEST((skew(v) * u - v.cross(u)).norm() <= 8 * kEps * v.norm() * u.norm());
  }
  const Vec3 v(1.0, 2.0, 3.0);
  const Mat3 S = skew(v);
  BOOST_TEST((S + S.transpose()).norm() == 0.0);  // antisymmetric, exactly
}

BOOST_AUTO_TEST_CASE(exp_matches_closed_form_rodrigues_and_is_orthonormal) {
  for (const Vec3& phi : test_rotvecs()) {
    const Mat3 R = exp_so3(phi);
    // Two evaluations of the same trigonometric formula: differ by rounding only.
    BOOST_TEST(max_abs(R - rodrigues_reference(phi)) <= 1e-15 * 10);
    // Orthonormal and proper: rounding of ~10 flops per element.
    BOOST_TEST(orthonormality_error(R) <= 1e-14);
    BOOST_TEST(std::abs(R.determinant() - 1.0) <= 1e-14);
    // The axis is invariant: exp(phi) phi = phi.
    BOOST_TEST((R * phi - phi).norm() <= 1e-14 * (1.0 + phi.norm()));
  }
  // Half turn about z, exactly: diag(-1,-1,1) (rounding of sin(pi) = 1.2e-16).
  const Mat3 Rz = exp_so3(units::pi * Vec3::UnitZ());
  Mat3 expect = Mat3::Identity();
  expect(0, 0) = expect(1, 1) = -1.0;
  BOOST_TEST(max_abs(Rz - expect) <= 1e-15);
}

BOOST_AUTO_TEST_CASE(exp_log_round_trip) {
  double worst_vec = 0.0;
  for (const Vec3& phi : test_rotvecs()) {
    const Mat3 C = exp_so3(phi);
    const Vec3 back = log_so3(C);
    // Relative accuracy: for tiny angles the off-diagonal entries carry phi to full
    // relative precision; for |phi| <= pi - 1e-8 the conditioning of the principal log
    // is bounded (quaternion route), so a few hundred eps in absolute terms suffice.
    const double tol = 1e-12 * phi.norm() + 1e-13;
    BOOST_TEST((back - phi).norm() <= tol,
               "phi=" << phi.transpose() << " back=" << back.transpose());
    worst_vec = std::max(worst_vec, (back - phi).norm());
    // And back again: exp(log(C)) == C to rounding.
    BOOST_TEST(max_abs(exp_so3(back) - C) <= 1e-14);
  }
  BOOST_TEST_MESSAGE("exp/log round trip worst |log(exp(phi)) - phi| = " << worst_vec);
  // Identity maps to zero exactly.
  BOOST_TEST(log_so3(Mat3::Identity()).norm() == 0.0);
  // Principal branch: a rotation of pi + 0.1 about n comes back as (pi - 0.1) about -n.
  const Vec3 n = random_unit();
  const Vec3 back = log_so3(exp_so3((units::pi + 0.1) * n));
  BOOST_TEST((back - (-(units::pi - 0.1) * n)).norm() <= 1e-12);
  BOOST_TEST(back.norm() <= units::pi);
}

BOOST_AUTO_TEST_CASE(log_of_small_rotations_to_full_relative_precision) {
  // The series branch (sin^2 theta <= kLogSeriesS2, theta <= 3.16e-3 rad) and the
  // quaternion route either side of the switch: log(exp(phi)) == phi to a few eps of
  // |phi| (exp_so3 carries phi in its off-diagonal entries to full relative precision).
  // A wrong series coefficient (1/6 -> 1/5) is 3e-7 relative at the switch.
  const double switch_theta = std::asin(std::sqrt(kLogSeriesS2));
  double worst = 0.0;
  for (double th : {1e-12, 1e-9, 4.8e-6, 1e-4, 1e-3, 0.999 * switch_theta, switch_theta,
                    1.001 * switch_theta, 1e-2, 0.1})
    for (int i = 0; i < 200; ++i) {
      const Vec3 phi = th * random_unit();
      const Vec3 back = log_so3(exp_so3(phi));
      worst = std::max(worst, (back - phi).norm() / th);
      BOOST_TEST((back - phi).norm() <= 8 * kEps * th,
                 "theta=" << th << " error/theta=" << (back - phi).norm() / th);
    }
  BOOST_TEST_MESSAGE("small-angle log: worst |log(exp(phi)) - phi| / |phi| = " << worst);
}

BOOST_AUTO_TEST_CASE(quaternion_same_rotation_as_exp) {
  std::vector<Vec3> phis = test_rotvecs();
  // Either side of the series switch at 1e-4 rad.
  for (double th : {0.99e-4, 1.01e-4, 5e-5, 2e-4}) phis.push_back(th * random_unit());
  for (const Vec3& phi : phis) {
    const Quat q = quat_from_rotvec(phi);
    BOOST_TEST(std::abs(q.norm() - 1.0) <= 1e-15 * 4);  // unit to rounding
    BOOST_TEST(max_abs(q.toRotationMatrix() - exp_so3(phi)) <= 1e-14);
    // Half-angle closed form: w = cos(|phi|/2), vec = sin(|phi|/2) n.
    const double th = phi.norm();
    BOOST_TEST(std::abs(q.w() - std::cos(th / 2)) <= 1e-15 * 2);
    BOOST_TEST((q.vec() - std::sin(th / 2) * phi / th).norm() <= 1e-15 * 2);
  }
  // Composition: q(a) q(b) represents exp(a) exp(b).
  const Vec3 a = random_rotvec(2.0), b = random_rotvec(2.0);
  BOOST_TEST(max_abs((quat_from_rotvec(a) * quat_from_rotvec(b)).toRotationMatrix() -
                     exp_so3(a) * exp_so3(b)) <= 1e-14);
}

BOOST_AUTO_TEST_CASE(axis_rotation_closed_form) {
  for (double a : {0.3, -1.2, 2.9}) {
    const double c = std::cos(a), s = std::sin(a);
    Mat3 Rx, Ry, Rz;  // active rotations (exp of the axis generator)
    Rx << 1, 0, 0, 0, c, -s, 0, s, c;
    Ry << c, 0, s, 0, 1, 0, -s, 0, c;
    Rz << c, -s, 0, s, c, 0, 0, 0, 1;
    // Rounding of Rodrigues vs direct sin/cos: a few ulp.
    BOOST_TEST(max_abs(axis_rotation(0, a) - Rx) <= 1e-15 * 4);
    BOOST_TEST(max_abs(axis_rotation(1, a) - Ry) <= 1e-15 * 4);
    BOOST_TEST(max_abs(axis_rotation(2, a) - Rz) <= 1e-15 * 4);
  }
}

BOOST_AUTO_TEST_CASE(nearest_rotation_properties) {
  for (int i = 0; i < 50; ++i) {
    const Mat3 R = exp_so3(random_rotvec(units::pi));
    // Exact rotation: returned unchanged (SVD rounding, ~10 eps).
    BOOST_TEST(max_abs(nearest_rotation(R) - R) <= 1e-14);
    // Perturbed: orthonormal, det +1.
    const Mat3 M = R + 1e-3 * Mat3::Random();
    const Mat3 Q = nearest_rotation(M);
    BOOST_TEST(orthonormality_error(Q) <= 1e-14);
    BOOST_TEST(std::abs(Q.determinant() - 1.0) <= 1e-14);
    // Closed form of the polar decomposition: M = R S with S symmetric positive definite
    // has nearest rotation R. SVD rounding relative to cond(S) ~ 1: 1e-13.
    Mat3 A = 0.2 * Mat3::Random();
    const Mat3 S = Mat3::Identity() + 0.5 * (A + A.transpose());
    BOOST_TEST(max_abs(nearest_rotation(R * S) - R) <= 1e-13);
    // Reflected input (det < 0): still a proper rotation.
    Mat3 F = R;
    F.col(2) = -F.col(2);
    const Mat3 QF = nearest_rotation(F + 1e-3 * Mat3::Random());
    BOOST_TEST(std::abs(QF.determinant() - 1.0) <= 1e-13);
    BOOST_TEST(orthonormality_error(QF) <= 1e-14);
  }
}

BOOST_AUTO_TEST_CASE(nearest_rotation_is_the_polar_factor_at_any_conditioning) {
  // M = R S with S symmetric positive definite of condition kappa: the nearest rotation is
  // R (closed form), whatever the method. Newton's iteration reaches it to rounding
  // relative to kappa; S = Q diag(1, sqrt(kappa), kappa) Q^T with a random Q.
  double worst = 0.0;
  int max_steps = 0;
  for (double kappa : {1.0, 1.0 + 1e-6, 1.003, 1.5, 10.0, 1e3, 1e6})
    for (int i = 0; i < 100; ++i) {
      const Mat3 R = exp_so3(random_rotvec(units::pi));
      const Mat3 Q = exp_so3(random_rotvec(units::pi));
      const double scale = std::pow(10.0, urand(-3.0, 3.0));  // units of the input
      const Mat3 S = scale * Q * Vec3(1.0, std::sqrt(kappa), kappa).asDiagonal() * Q.transpose();
      const Mat3 got = nearest_rotation(R * S);
      // The fast path itself, not the SVD it falls back to: quadratic convergence from
      // the scaled start takes few steps at any of these conditionings.
      Mat3 newton;
      const int steps = rotation_detail::polar_factor_newton(R * S, newton);
      BOOST_TEST((steps >= 1 && steps <= 10), "kappa=" << kappa << " steps=" << steps);
      BOOST_TEST(max_abs(newton - got) == 0.0);
      max_steps = std::max(max_steps, steps);
      const double err = max_abs(got - R) / kappa;
      worst = std::max(worst, err);
      BOOST_TEST(err <= 64 * kEps, "kappa=" << kappa << " |got - R| / kappa = " << err);
      BOOST_TEST(orthonormality_error(got) <= 8 * kEps);
      BOOST_TEST(std::abs(got.determinant() - 1.0) <= 8 * kEps);
    }
  // Inputs whose squared norms over- or underflow take the fast path too (scaled first).
  for (double scale : {1e-300, 1e-150, 1e-80, 1e80, 1e150, 1e300}) {
    const Mat3 R = exp_so3(random_rotvec(units::pi));
    const Mat3 Q = exp_so3(random_rotvec(units::pi));
    const Mat3 S = scale * Q * Vec3(1.0, 1.2, 1.5).asDiagonal() * Q.transpose();
    Mat3 newton;
    const int steps = rotation_detail::polar_factor_newton(R * S, newton);
    BOOST_TEST((steps >= 1 && steps <= 10), "scale=" << scale << " steps=" << steps);
    BOOST_TEST(max_abs(nearest_rotation(R * S) - R) <= 64 * kEps * 1.5, "scale=" << scale);
  }
  BOOST_TEST_MESSAGE("nearest rotation of R S: worst |got - R| / cond(S) = "
                     << worst << ", at most " << max_steps << " Newton steps");
}

BOOST_AUTO_TEST_CASE(orthonormality_error_definition) {
  Mat3 D = Mat3::Identity();
  D(0, 0) = 1.0 + 1e-3;
  // (1+1e-3)^2 - 1 = 2e-3 + 1e-6 (closed form, rounding ~1e-18)
  BOOST_TEST(std::abs(orthonormality_error(D) - (2e-3 + 1e-6)) <= 1e-15);
  BOOST_TEST(orthonormality_error(Mat3::Identity()) == 0.0);
}

BOOST_AUTO_TEST_CASE(attitude_error_n_returns_delta) {
  for (int i = 0; i < 100; ++i) {
    const Mat3 C = exp_so3(random_rotvec(units::pi));
    const Vec3 delta = std::pow(10.0, urand(-8.0, -1.0)) * random_unit();
    const Vec3 got = attitude_error_n(exp_so3(delta) * C, C);
    // log of (exp(delta) C C^T): C C^T = I to ~1e-16, so the error is ~1e-16 absolute
    // plus relative rounding of delta.
    BOOST_TEST((got - delta).norm() <= 1e-14 + 1e-13 * delta.norm());
    // Sign and side matter: the other order gives -delta, the other side a different vector.
    BOOST_TEST((attitude_error_n(C, exp_so3(delta) * C) + delta).norm() <=
               1e-14 + 1e-13 * delta.norm());
  }
  // n-side vs p-side: for C = exp(a), C exp(d) is n-side exp(C d) C, so the n-side error is C d.
  const Mat3 C = axis_rotation(1, 1.0);  // 1 rad about U
  const Vec3 d(1e-4, 0.0, 0.0);
  const Vec3 got = attitude_error_n(C * exp_so3(d), C);
  BOOST_TEST((got - C * d).norm() <= 1e-15 * 10);
  BOOST_TEST((got - d).norm() > 1e-5);  // the p-side vector would be wrong by ~0.5e-4
}

BOOST_AUTO_TEST_CASE(rotvec_rate_is_inverse_right_jacobian) {
  // d/dt exp(rho(t)) = exp(rho) [w x] when rho' = rotvec_rate(rho, w).
  // Central difference with step h: truncation O(h^2 |rho'|^3) ~ 1e-10 and rounding
  // eps/h ~ 2e-11 for h = 1e-5; tolerance 1e-8 leaves margin, and the naive rate rho' = w
  // is off by ~|rho||w|/2 >= 5e-3 for |rho| >= 0.1 (checked below, so the test can fail).
  const double h = 1e-5;
  std::vector<Vec3> rhos;
  for (int i = 0; i < 100; ++i) rhos.push_back(random_rotvec(1.0));
  for (double th : {0.0, 1e-9, 1e-5, 1e-4, 1e-3})
    rhos.push_back(th * random_unit());  // series branch
  for (double th : {0.1, 0.5, 1.0}) rhos.push_back(th * random_unit());
  double worst = 0.0;
  for (const Vec3& rho : rhos) {
    const Vec3 w = random_unit() * urand(0.2, 2.0);
    const Vec3 rdot = rotvec_rate(rho, w);
    const Mat3 deriv = (exp_so3(rho + h * rdot) - exp_so3(rho - h * rdot)) / (2 * h);
    const Mat3 expect = exp_so3(rho) * skew(w);
    const double err = max_abs(deriv - expect);
    worst = std::max(worst, err);
    BOOST_TEST(err <= 1e-8, "rho=" << rho.transpose() << " err=" << err);
    if (rho.norm() >= 0.1 && rho.cross(w).norm() >= 0.05) {
      const Mat3 naive = (exp_so3(rho + h * w) - exp_so3(rho - h * w)) / (2 * h);
      BOOST_TEST(max_abs(naive - expect) > 1e-3);
    }
    // Also the forward form of the brief: exp(rho + h rho') vs exp(rho) exp(h w), O(h^2).
    const Mat3 fwd = exp_so3(rho + h * rdot);
    const Mat3 body = exp_so3(rho) * exp_so3(h * w);
    BOOST_TEST(max_abs(fwd - body) <= 10 * h * h * (1.0 + w.squaredNorm()));
  }
  BOOST_TEST_MESSAGE("rotvec_rate worst derivative mismatch = " << worst);
}
