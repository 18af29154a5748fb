#define BOOST_TEST_MODULE linalg
// Unit tests of src/linalg.hpp: the written-out Cholesky and quadratic form against
// Eigen's factorisations, and the lanes version against the scalar one bit for bit.
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <cstring>
#include <random>

#include "linalg.hpp"

using namespace platalign;
using Mat9 = Eigen::Matrix<double, 9, 9>;
using Vec9 = Eigen::Matrix<double, 9, 1>;

namespace {

/// A random symmetric positive definite 9x9 of condition up to ~1e12 (a filter's P
/// mixes arcsec^2, (deg/h)^2 and ug^2), and a random error vector.
void random_pair(std::mt19937_64& g, Mat9& A, Vec9& e) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> lg(-12.0, 0.0);
  Mat9 M;
  for (int i = 0; i < 81; ++i) M.data()[i] = n(g);
  Vec9 s;
  for (int i = 0; i < 9; ++i) s(i) = std::pow(10.0, 0.5 * lg(g));
  A = s.asDiagonal() * (M * M.transpose() + 0.1 * Mat9::Identity()) * s.asDiagonal();
  A = 0.5 * (A + A.transpose()).eval();
  for (int i = 0; i < 9; ++i) e(i) = s(i) * n(g);
}

typedef double Lanes2 __attribute__((vector_size(2 * sizeof(double))));

}  // namespace

// The factor against Eigen's LLT and the form against e^T A^-1 e by LDLT (relative
// 1e-8 at condition 1e12: both are backward stable); a matrix that is not positive
// definite gives +infinity.
BOOST_AUTO_TEST_CASE(quadratic_form_against_eigen) {
  std::mt19937_64 g(11);
  for (int t = 0; t < 200; ++t) {
    Mat9 A, L = Mat9::Zero();
    Vec9 e;
    random_pair(g, A, e);
    BOOST_REQUIRE(cholesky_lower(A, L));
    const Mat9 L_eigen = A.llt().matrixL();
    const Mat9 L_low = L.triangularView<Eigen::Lower>();
    BOOST_TEST((L_low - L_eigen).norm() <= 1e-10 * L_eigen.norm());
    const double q = inverse_quadratic_form(A, e), q_ref = e.dot(A.ldlt().solve(e));
    BOOST_TEST(std::abs(q - q_ref) <= 1e-8 * q_ref);
  }
  Mat9 A = Mat9::Identity();
  A(4, 4) = -1e-30;
  BOOST_TEST(std::isinf(inverse_quadratic_form(A, Vec9::Ones())));
}

// Two pairs side by side give each pair's scalar result bit for bit, including a lane
// that is not positive definite, or NaN, beside one that is.
BOOST_AUTO_TEST_CASE(lanes_are_the_scalar_form_bit_for_bit) {
  std::mt19937_64 g(12);
  for (int t = 0; t < 500; ++t) {
    Mat9 A[2];
    Vec9 e[2];
    for (int l = 0; l < 2; ++l) random_pair(g, A[l], e[l]);
    if (t % 10 == 3) A[1](7, 7) = -A[1](7, 7);  // not positive definite
    if (t % 10 == 7) A[0](2, 5) = A[0](5, 2) = std::nan("");
    const double* a[2] = {A[0].data(), A[1].data()};
    const double* v[2] = {e[0].data(), e[1].data()};
    double out[2];
    inverse_quadratic_form_lanes<Lanes2, 2>(a, v, out);
    for (int l = 0; l < 2; ++l) {
      const double ref = inverse_quadratic_form(A[l], e[l]);
      BOOST_TEST(std::memcmp(&out[l], &ref, sizeof(double)) == 0,
                 "trial " << t << " lane " << l << ": " << out[l] << " against " << ref);
    }
  }
}
