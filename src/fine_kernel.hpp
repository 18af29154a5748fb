#pragma once
/// \file fine_kernel.hpp
/// The fine filter's covariance arithmetic (Eq 18-20 discretised: predict and Joseph
/// update) as plain loops over the model's structure, on a lane type T: `double`, or a
/// GCC vector of doubles that holds several runs side by side. Every lane goes through
/// the same operations in the same order, so a lane's numbers are the scalar ones bit for
/// bit (no FMA contraction: the build uses neither -march nor -ffast-math).
///
/// Structure used (fine_model.hpp): Phi is the identity except its phi rows [A, G, 0];
/// Qd has only its phi-phi, phi-D, D-D and K-K blocks; H = [H_phi, H_D, I] (H_D = 0 for
/// an instantaneous sample). P is the 9x9 covariance, stored row by row (it is symmetric,
/// and kept exactly so: each pair of mirrored entries is computed once), indices
/// kPhi = 0, kDrift = 3, kAccBias = 6.
#include <cmath>

#include "linalg.hpp"  // lane_sqrt

namespace platalign::fine_kernel {

inline constexpr int N = 9;  ///< states (fine_model.hpp kStates; checked in fine.cpp)

/// L doubles side by side, a GCC vector (its operators act lane by lane): the lane type of
/// runs computed together (fine.cpp's filters, scoring.cpp's NEES).
template <int L>
struct LaneVector;
template <>
struct LaneVector<2> {
  typedef double type __attribute__((vector_size(2 * sizeof(double))));
};

/// The filter period's transition and process noise, 3x3 blocks row by row.
template <class T>
struct Transition {
  T A[9], G[9];  ///< phi -> phi, D_F -> phi
  T Q_pp[9], Q_pd[9], Q_dd[9], Q_kk[9];
};

/// x <- Phi x, P <- Phi P Phi^T + Qd.
template <class T>
void predict(T* x, T* P, const Transition<T>& t) {
  // x_phi <- A x_phi + G x_D.
  T xp[3];
  for (int i = 0; i < 3; ++i)
    xp[i] = t.A[3 * i] * x[0] + t.A[3 * i + 1] * x[1] + t.A[3 * i + 2] * x[2] +
            (t.G[3 * i] * x[3] + t.G[3 * i + 1] * x[4] + t.G[3 * i + 2] * x[5]);
  for (int i = 0; i < 3; ++i) x[i] = xp[i];
  // The phi rows of Phi P: R = A P[phi, :] + G P[D, :] (3 x 9).
  T R[27];
  for (int i = 0; i < 3; ++i)
    for (int c = 0; c < N; ++c)
      R[N * i + c] = t.A[3 * i] * P[c] + t.A[3 * i + 1] * P[N + c] + t.A[3 * i + 2] * P[2 * N + c] +
                     (t.G[3 * i] * P[3 * N + c] + t.G[3 * i + 1] * P[4 * N + c] +
                      t.G[3 * i + 2] * P[5 * N + c]);
  // phi-phi: R[:, phi] A^T + R[:, D] G^T + Q_pp, its mirrored entries averaged.
  T pp[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      pp[3 * i + j] = R[N * i] * t.A[3 * j] + R[N * i + 1] * t.A[3 * j + 1] +
                      R[N * i + 2] * t.A[3 * j + 2] +
                      (R[N * i + 3] * t.G[3 * j] + R[N * i + 4] * t.G[3 * j + 1] +
                       R[N * i + 5] * t.G[3 * j + 2]) +
                      t.Q_pp[3 * i + j];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j <= i; ++j) {
      const T m = 0.5 * (pp[3 * i + j] + pp[3 * j + i]);
      P[N * i + j] = m;
      P[N * j + i] = m;
    }
  // phi-D and phi-K: the rows of Phi P (Phi leaves the D and K columns), mirrored.
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const T pd = R[N * i + 3 + j] + t.Q_pd[3 * i + j];
      P[N * i + 3 + j] = pd;
      P[N * (3 + j) + i] = pd;
      const T pk = R[N * i + 6 + j];
      P[N * i + 6 + j] = pk;
      P[N * (6 + j) + i] = pk;
    }
  }
  // D-D and K-K: the random walks, each mirrored pair with the same (averaged) noise, so
  // that P stays exactly symmetric whatever Q_dd and Q_kk hold (diagonal in the model).
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j <= i; ++j) {
      const T qd = 0.5 * (t.Q_dd[3 * i + j] + t.Q_dd[3 * j + i]);
      const T dd = P[N * (3 + i) + 3 + j] + qd;
      P[N * (3 + i) + 3 + j] = dd;
      P[N * (3 + j) + 3 + i] = dd;
      const T qk = 0.5 * (t.Q_kk[3 * i + j] + t.Q_kk[3 * j + i]);
      const T kk = P[N * (6 + i) + 6 + j] + qk;
      P[N * (6 + i) + 6 + j] = kk;
      P[N * (6 + j) + 6 + i] = kk;
    }
}

/// The measurement of one epoch: H = [H_phi, H_D, I] row by row, z, R (3x3).
template <class T>
struct Measurement {
  T H_phi[9], H_D[9];
  bool has_H_D = true;  ///< false: H_D = 0 (its products skipped)
  T z[3];
  T R[9];
};

/// The first half of an update: HP = H P, the innovation covariance S = H P H^T + R and
/// its Cholesky factor L (row by row); d: the three pivots (S is positive definite where
/// all are > 0; a lane where one is not is a failed update).
template <class T>
struct Gain {
  T HP[27], S[9], L[9], d[3];
};

template <class T>
void innovation_covariance(const T* P, const Measurement<T>& m, Gain<T>& g) {
  // HP = H_phi P[phi, :] + H_D P[D, :] + P[K, :] (3 x 9).
  for (int i = 0; i < 3; ++i)
    for (int c = 0; c < N; ++c) {
      T s =
          m.H_phi[3 * i] * P[c] + m.H_phi[3 * i + 1] * P[N + c] + m.H_phi[3 * i + 2] * P[2 * N + c];
      if (m.has_H_D)
        s += m.H_D[3 * i] * P[3 * N + c] + m.H_D[3 * i + 1] * P[4 * N + c] +
             m.H_D[3 * i + 2] * P[5 * N + c];
      g.HP[N * i + c] = s + P[N * (6 + i) + c];
    }
  // S = HP H^T + R, its lower triangle computed and mirrored (HP H^T = H P H^T).
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j <= i; ++j) {
      T s = g.HP[N * i] * m.H_phi[3 * j] + g.HP[N * i + 1] * m.H_phi[3 * j + 1] +
            g.HP[N * i + 2] * m.H_phi[3 * j + 2];
      if (m.has_H_D)
        s += g.HP[N * i + 3] * m.H_D[3 * j] + g.HP[N * i + 4] * m.H_D[3 * j + 1] +
             g.HP[N * i + 5] * m.H_D[3 * j + 2];
      g.S[3 * i + j] = s + g.HP[N * i + 6 + j] + m.R[3 * i + j];
      g.S[3 * j + i] = g.S[3 * i + j];
    }
  // S = L L^T.
  const T* S = g.S;
  T* L = g.L;
  g.d[0] = S[0];
  L[0] = lane_sqrt(g.d[0]);
  L[3] = S[3] / L[0];
  L[6] = S[6] / L[0];
  g.d[1] = S[4] - L[3] * L[3];
  L[4] = lane_sqrt(g.d[1]);
  L[7] = (S[7] - L[6] * L[3]) / L[4];
  g.d[2] = S[8] - L[6] * L[6] - L[7] * L[7];
  L[8] = lane_sqrt(g.d[2]);
}

/// The second half: x += K (z - H x), P <- the Joseph form, K = P H^T S^-1; with `nis`,
/// also innovation^T S^-1 innovation. Meaningless in a lane whose S was not positive.
template <class T>
void apply_update(T* x, T* P, const Measurement<T>& m, const Gain<T>& g, T* nis = nullptr) {
  const T* HP = g.HP;
  const T* L = g.L;
  // K^T = S^-1 H P = L^-T L^-1 HP, column by column of HP.
  T Kt[27];
  for (int c = 0; c < N; ++c) {
    const T y0 = HP[c] / L[0];
    const T y1 = (HP[N + c] - L[3] * y0) / L[4];
    const T y2 = (HP[2 * N + c] - L[6] * y0 - L[7] * y1) / L[8];
    const T k2 = y2 / L[8];
    const T k1 = (y1 - L[7] * k2) / L[4];
    const T k0 = (y0 - L[3] * k1 - L[6] * k2) / L[0];
    Kt[c] = k0;
    Kt[N + c] = k1;
    Kt[2 * N + c] = k2;
  }
  // The innovation z - H x, and x += K innovation.
  T in[3];
  for (int i = 0; i < 3; ++i) {
    T hx = m.H_phi[3 * i] * x[0] + m.H_phi[3 * i + 1] * x[1] + m.H_phi[3 * i + 2] * x[2];
    if (m.has_H_D) hx += m.H_D[3 * i] * x[3] + m.H_D[3 * i + 1] * x[4] + m.H_D[3 * i + 2] * x[5];
    in[i] = m.z[i] - (hx + x[6 + i]);
  }
  if (nis) {
    const T y0 = in[0] / L[0];
    const T y1 = (in[1] - L[3] * y0) / L[4];
    const T y2 = (in[2] - L[6] * y0 - L[7] * y1) / L[8];
    *nis = y0 * y0 + y1 * y1 + y2 * y2;
  }
  for (int c = 0; c < N; ++c) x[c] += Kt[c] * in[0] + Kt[N + c] * in[1] + Kt[2 * N + c] * in[2];
  // Joseph form (I - K H) P (I - K H)^T + K R K^T. With P symmetric it expands, for any
  // gain K, to P - A - A^T + K S K^T with A = K (H P): the same robustness to an inexact
  // gain, in half the products of the factored evaluation; each entry once, mirrored.
  const T* S = g.S;
  T SKt[27];  // S K^T, 3 x 9
  for (int i = 0; i < 3; ++i)
    for (int c = 0; c < N; ++c)
      SKt[N * i + c] = S[3 * i] * Kt[c] + S[3 * i + 1] * Kt[N + c] + S[3 * i + 2] * Kt[2 * N + c];
  for (int i = 0; i < N; ++i)
    for (int j = i; j < N; ++j) {
      const T a_ij = Kt[i] * HP[j] + Kt[N + i] * HP[N + j] + Kt[2 * N + i] * HP[2 * N + j];
      const T a_ji = Kt[j] * HP[i] + Kt[N + j] * HP[N + i] + Kt[2 * N + j] * HP[2 * N + i];
      const T b = SKt[i] * Kt[j] + SKt[N + i] * Kt[N + j] + SKt[2 * N + i] * Kt[2 * N + j];
      const T p = ((P[N * i + j] - a_ij) - a_ji) + b;
      P[N * i + j] = p;
      P[N * j + i] = p;
    }
}

}  // namespace platalign::fine_kernel
