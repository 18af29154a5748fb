#pragma once
/// \file coarse.hpp
/// Coarse analytic alignment in the inertial frame (paper §2, Eq 5-15).
///
/// The gravity direction seen from an inertially fixed frame turns on a cone about the
/// earth axis (Fig 1). Accelerometer outputs mapped to ip0 with the commanded rates
/// (Eq 6-7) are paired with the inertial gravity direction at the same epochs (Eq 13);
/// C_ip0_i is the rotation that maps the first set onto the second.
#include <stdexcept>
#include <vector>

#include "case.hpp"
#include "truth.hpp"

namespace platalign {

/// A geometry or numerical condition that makes an alignment meaningless.
class AlignmentError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One epoch of vector observations: z = C_p_ip0 f_meas (ip0 axes), r = C_n_i f_n (i axes).
struct VectorPair {
  double t_s = 0.0;
  Vec3 z_ip0 = Vec3::Zero();
  Vec3 r_i = Vec3::Zero();
};

/// Eq 14-15 in the consistent order C = N M^-1, made a rotation by the nearest
/// (Frobenius) rotation. Throws AlignmentError if M is singular.
Mat3 solve_paper(const VectorPair& a, const VectorPair& b);
/// TRIAD with the first epoch as the primary vector.
Mat3 solve_triad(const VectorPair& a, const VectorPair& b);
/// Wahba's problem by SVD over all pairs (unit vectors, equal weights).
Mat3 solve_optimal(const std::vector<VectorPair>& pairs);

/// Angle between two vectors (rad), robust for tiny angles.
double angle_between(const Vec3& a, const Vec3& b);

struct CoarseResult {
  Mat3 C_ip0_i = Mat3::Identity();    ///< solved (Eq 15)
  Mat3 C_p_ip0_end = Mat3::Identity();  ///< computer's C_p_ip0 at the window end (Eq 6-7)
  Mat3 C_c_i_end = Mat3::Identity();  ///< computed frame handed to the fine phase
  Mat3 C_p_n_end = Mat3::Identity();  ///< coarse result at the window end (Eq 1, 5)
  double separation_rad = 0.0;        ///< angle between the gravity directions used
  std::vector<VectorPair> pairs;      ///< the window's vector pairs (for other solvers)
  std::vector<double> history_t_s;    ///< epochs of the error history
  std::vector<Mat3> history_C_p_n;    ///< estimate at each history epoch (NaN if degenerate)
};

/// Vector pairs of every sample in the coarse window (docs/algorithm.md §5). If
/// `C_p_ip0_at` is given it receives the computer's C_p_ip0 (Eq 6-7) at every sample
/// boundary t_k, k = 0..K_c.
std::vector<VectorPair> coarse_pairs(const Case& c, const Trajectory& traj,
                                     std::vector<Mat3>* C_p_ip0_at = nullptr);

/// Run the case's coarse solver on a trajectory's samples (truth is not used).
CoarseResult coarse_align(const Case& c, const Trajectory& traj);

/// The window-end solution C_ip0_i of `solver` (other settings from the case) on given
/// pairs; for comparing the solvers on the same data. Throws AlignmentError.
Mat3 coarse_solve(const Case& c, const std::vector<VectorPair>& pairs, CoarseSolver solver);

}  // namespace platalign
