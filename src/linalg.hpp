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

/// The sum of q[0..9) in a fixed order, (q0 + q2) + (q4 + q6), (q1 + q3) + (q5 + q7), their
/// sum, then q8: the same in the scalar and the lanes forms below.
template <class T>
T pairwise_sum9(const T q[9]) {
  const T even = (q[0] + q[2]) + (q[4] + q[6]), odd = (q[1] + q[3]) + (q[5] + q[7]);
  return (even + odd) + q[8];
}

/// e^T A^-1 e for symmetric positive definite A, from A = L D L^T (L unit lower
/// triangular, D diagonal; left-looking, no square root): L y = e by forward substitution
/// without divisions, then the sum of y_i^2 / d_i, each as y_i (y_i / d_i) with 1 / d_i
/// formed once. One division per column, where the Cholesky form takes a square root and
/// two divisions (the chain that bounded it). +infinity when a pivot is not positive (A not
/// positive definite, or NaN): an inconsistency without bound, never a silently wrong
/// number. Reads the lower triangle of A.
template <int N>
double inverse_quadratic_form(const Eigen::Matrix<double, N, N>& A,
                              const Eigen::Matrix<double, N, 1>& e) {
  static_assert(N == 9, "the pairwise sum is written for 9");
  double L[N * N], D[N], inv_d[N], W[N], y[N], q[N];  // L row-major: L[i * N + k], k < i
  for (int j = 0; j < N; ++j) {
    for (int k = 0; k < j; ++k) W[k] = L[j * N + k] * D[k];  // L_jk d_k
    double d = A(j, j);
    for (int k = 0; k < j; ++k) d -= L[j * N + k] * W[k];
    if (!(d > 0.0)) return HUGE_VAL;
    D[j] = d;
    inv_d[j] = 1.0 / d;
    for (int i = j + 1; i < N; ++i) {
      double s = A(i, j);
      for (int k = 0; k < j; ++k) s -= L[i * N + k] * W[k];
      L[i * N + j] = s * inv_d[j];
    }
  }
  for (int i = 0; i < N; ++i) {
    double v = e(i);
    for (int k = 0; k < i; ++k) v -= L[i * N + k] * y[k];
    y[i] = v;
    q[i] = v * (v * inv_d[i]);
  }
  return pairwise_sum9(q);
}

/// inverse_quadratic_form<9> of several pairs (A, e) at once, one per lane of the GCC
/// vector type V (L doubles): every lane goes through the scalar function's operations in
/// its order, so each result is its bit for bit (tests/test_linalg.cpp). A[l] and e[l]:
/// column-major 9x9 and 9-vector of lane l; only the lower triangle of A[l] is read, as by
/// the scalar function.
template <class V, int L>
void inverse_quadratic_form_lanes(const double* const A[L], const double* const e[L],
                                  double out[L]) {
  static_assert(sizeof(V) == L * sizeof(double), "one double a lane, every lane loaded");
  constexpr int N = 9;
  V Lr[N * N], D[N], inv_d[N], W[N], y[N], q[N];
  bool positive[L];
  for (int l = 0; l < L; ++l) positive[l] = true;
  for (int j = 0; j < N; ++j) {
    for (int k = 0; k < j; ++k) W[k] = Lr[j * N + k] * D[k];
    V d;
    for (int l = 0; l < L; ++l) d[l] = A[l][j + N * j];
    for (int k = 0; k < j; ++k) d -= Lr[j * N + k] * W[k];
    for (int l = 0; l < L; ++l) positive[l] = positive[l] && d[l] > 0.0;
    D[j] = d;
    inv_d[j] = 1.0 / d;
    for (int i = j + 1; i < N; ++i) {
      V s;
      for (int l = 0; l < L; ++l) s[l] = A[l][i + N * j];
      for (int k = 0; k < j; ++k) s -= Lr[i * N + k] * W[k];
      Lr[i * N + j] = s * inv_d[j];
    }
  }
  for (int i = 0; i < N; ++i) {
    V v;
    for (int l = 0; l < L; ++l) v[l] = e[l][i];
    for (int k = 0; k < i; ++k) v -= Lr[i * N + k] * y[k];
    y[i] = v;
    q[i] = v * (v * inv_d[i]);
  }
  const V sum = pairwise_sum9(q);
  for (int l = 0; l < L; ++l) out[l] = positive[l] ? sum[l] : HUGE_VAL;
}

/// The same for a dynamic-size A (the augmented filter's), by Eigen's Cholesky.
inline double inverse_quadratic_form(const Eigen::MatrixXd& A, const Eigen::VectorXd& e) {
  const Eigen::LLT<Eigen::MatrixXd> llt(A);
  if (llt.info() != Eigen::Success) return HUGE_VAL;
  return llt.matrixL().solve(e).squaredNorm();
}

}  // namespace platalign
