#pragma once
/// \file linalg.hpp
/// Cholesky factorisation and solves for the filter's small fixed-size symmetric positive
/// definite matrices (the 3x3 innovation covariance, the state covariance), written out
/// for their sizes: Eigen's LLT takes its general blocked path even for a fixed 3x3 or 9x9,
/// at several times the cost of the arithmetic (the profile of issue 13).
#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <cmath>
#include <type_traits>
#include <utility>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

namespace platalign {

/// The element type of a GCC vector (or of anything indexable).
template <class T>
using LaneElement = std::remove_cvref_t<decltype(std::declval<const T&>()[0])>;

/// The square root of each lane of a GCC vector of doubles (or of a double). IEEE square
/// roots are correctly rounded, so each lane's is std::sqrt's bit for bit (a negative or
/// NaN lane gives NaN, without errno); a pair of lanes takes one SSE2 instruction.
inline double lane_sqrt(double a) { return std::sqrt(a); }
template <class T, std::enable_if_t<std::is_same_v<LaneElement<T>, double>, int> = 0>
T lane_sqrt(const T& a) {
#ifdef __SSE2__
  if constexpr (sizeof(T) == sizeof(__m128d))
    return reinterpret_cast<T>(_mm_sqrt_pd(reinterpret_cast<__m128d>(a)));
#endif
  T r = a;
  for (int l = 0; l < static_cast<int>(sizeof(T) / sizeof(double)); ++l) r[l] = std::sqrt(a[l]);
  return r;
}

/// A = L L^T, L lower triangular (the upper triangle of `L` is left as it was). Reads the
/// lower triangle of A. False, L unspecified, if a pivot is not positive (A not positive
/// definite, or NaN).
template <int N>
bool cholesky_lower(const Eigen::Matrix<double, N, N>& A, Eigen::Matrix<double, N, N>& L) {
  for (int j = 0; j < N; ++j) {
    double d = A(j, j);
    for (int k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
    if (!(d > 0.0)) return false;
    const double ljj = std::sqrt(d);
    L(j, j) = ljj;
    const double inv = 1.0 / ljj;
    for (int i = j + 1; i < N; ++i) {
      double s = A(i, j);
      for (int k = 0; k < j; ++k) s -= L(i, k) * L(j, k);
      L(i, j) = s * inv;
    }
  }
  return true;
}

/// Solve L Y = B in place (B <- L^-1 B), L from cholesky_lower.
template <int N, int M>
void solve_lower_in_place(const Eigen::Matrix<double, N, N>& L, Eigen::Matrix<double, N, M>& B) {
  for (int i = 0; i < N; ++i) {
    for (int k = 0; k < i; ++k) B.row(i) -= L(i, k) * B.row(k);
    B.row(i) /= L(i, i);
  }
}

/// Solve L^T X = B in place (B <- L^-T B).
template <int N, int M>
void solve_lower_transpose_in_place(const Eigen::Matrix<double, N, N>& L,
                                    Eigen::Matrix<double, N, M>& B) {
  for (int i = N - 1; i >= 0; --i) {
    for (int k = i + 1; k < N; ++k) B.row(i) -= L(k, i) * B.row(k);
    B.row(i) /= L(i, i);
  }
}

/// e^T A^-1 e for symmetric positive definite A, as |L^-1 e|^2 (one factorisation, one
/// forward substitution); +infinity when A is not positive definite (an inconsistency
/// without bound, never a silently wrong number).
template <int N>
double inverse_quadratic_form(const Eigen::Matrix<double, N, N>& A,
                              const Eigen::Matrix<double, N, 1>& e) {
  Eigen::Matrix<double, N, N> L;
  if (!cholesky_lower(A, L)) return HUGE_VAL;
  Eigen::Matrix<double, N, 1> y = e;
  solve_lower_in_place(L, y);
  return y.squaredNorm();
}

/// inverse_quadratic_form<9> of several pairs (A, e) at once, one per lane of the GCC
/// vector type V (L doubles): every lane goes through the scalar function's operations in
/// its order, Eigen's squaredNorm included, so each result is its bit for bit
/// (tests/test_linalg.cpp). A[l] and e[l]: column-major 9x9 and 9-vector of lane l; only
/// the lower triangle of A[l] is read, as by the scalar function.
template <class V, int L>
void inverse_quadratic_form_lanes(const double* const A[L], const double* const e[L],
                                  double out[L]) {
  constexpr int N = 9;
  V a[N * N], Lc[N * N], y[N];  // column-major, as the scalar function's (a: its lower triangle)
  for (int j = 0; j < N; ++j)   // the lower triangle: all that the factorisation reads
    for (int i = j; i < N; ++i)
      for (int l = 0; l < L; ++l) a[i + N * j][l] = A[l][i + N * j];
  for (int i = 0; i < N; ++i)
    for (int l = 0; l < L; ++l) y[i][l] = e[l][i];
  bool positive[L];
  for (int l = 0; l < L; ++l) positive[l] = true;
  for (int j = 0; j < N; ++j) {  // cholesky_lower
    V d = a[j + N * j];
    for (int k = 0; k < j; ++k) d -= Lc[j + N * k] * Lc[j + N * k];
    for (int l = 0; l < L; ++l) positive[l] = positive[l] && d[l] > 0.0;
    const V ljj = lane_sqrt(d);
    Lc[j + N * j] = ljj;
    const V inv = 1.0 / ljj;
    for (int i = j + 1; i < N; ++i) {
      V s = a[i + N * j];
      for (int k = 0; k < j; ++k) s -= Lc[i + N * k] * Lc[j + N * k];
      Lc[i + N * j] = s * inv;
    }
  }
  for (int i = 0; i < N; ++i) {  // solve_lower_in_place
    for (int k = 0; k < i; ++k) y[i] -= Lc[i + N * k] * y[k];
    y[i] /= Lc[i + N * i];
  }
  // Eigen's squaredNorm of a 9-vector with 2-double packets: the packets summed as
  // (p0 + p1) + (p2 + p3), their two halves added, then the ninth square.
  V q[N];
  for (int i = 0; i < N; ++i) q[i] = y[i] * y[i];
  const V even = (q[0] + q[2]) + (q[4] + q[6]), odd = (q[1] + q[3]) + (q[5] + q[7]);
  const V sum = (even + odd) + q[8];
  for (int l = 0; l < L; ++l) out[l] = positive[l] ? sum[l] : HUGE_VAL;
}

/// The same for a dynamic-size A (the augmented filter's), by Eigen's Cholesky.
inline double inverse_quadratic_form(const Eigen::MatrixXd& A, const Eigen::VectorXd& e) {
  const Eigen::LLT<Eigen::MatrixXd> llt(A);
  if (llt.info() != Eigen::Success) return HUGE_VAL;
  return llt.matrixL().solve(e).squaredNorm();
}

}  // namespace platalign
