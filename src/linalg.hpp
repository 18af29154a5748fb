#pragma once
/// \file linalg.hpp
/// Cholesky factorisation and solves for the filter's small fixed-size symmetric positive
/// definite matrices (the 3x3 innovation covariance, the state covariance), written out
/// for their sizes: Eigen's LLT takes its general blocked path even for a fixed 3x3 or 9x9,
/// at several times the cost of the arithmetic (the profile of issue 13).
#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <cmath>

namespace platalign {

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

/// The same for a dynamic-size A (the augmented filter's), by Eigen's Cholesky.
inline double inverse_quadratic_form(const Eigen::MatrixXd& A, const Eigen::VectorXd& e) {
  const Eigen::LLT<Eigen::MatrixXd> llt(A);
  if (llt.info() != Eigen::Success) return HUGE_VAL;
  return llt.matrixL().solve(e).squaredNorm();
}

}  // namespace platalign
