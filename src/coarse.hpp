#pragma once
/// \file coarse.hpp
/// Coarse analytic alignment in the inertial frame (paper §2, Eq 5-15).
///
/// The gravity direction seen from an inertially fixed frame turns on a cone about the
/// earth axis (Fig 1). Accelerometer outputs mapped to ip0 with the commanded rates
/// (Eq 6-7) are paired with the inertial gravity direction at the same epochs (Eq 13);
/// C_ip0_i is the rotation that maps the first set onto the second. The solvers are a
/// list (coarse_solvers()); a case names one, and every run also scores all of them on
/// the same samples.
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "measurements.hpp"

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

/// One coarse solver of the list.
struct CoarseSolverDef {
  const char* id;     ///< the case's coarse.solver value and the report key
  const char* title;  ///< as printed
  bool two_epoch;     ///< uses two epochs (coarse.epoch_a_s/epoch_b_s), not all samples
  /// C_ip0_i from pairs[0..last]; sets *separation_rad to the angle between the gravity
  /// directions used; throws AlignmentError when degenerate.
  Mat3 (*solve)(const CoarseSpec& spec, const std::vector<VectorPair>& pairs, std::size_t last,
                double torque_period_s, double* separation_rad);
};

/// Every coarse solver, in report order. Adding a solver: one entry here.
std::span<const CoarseSolverDef> coarse_solvers();
/// The index of solver `id` in coarse_solvers(); -1 if unknown.
int coarse_solver_index(const std::string& id);
/// The indices among pairs[0..last] whose samples solver `solver_index` reads (two-epoch:
/// a and b; optimal: every stride-th and the last), in the order it reads them.
std::vector<std::size_t> coarse_solver_samples(const CoarseSpec& spec, int solver_index,
                                               std::size_t last, double torque_period_s);
/// The ids, for messages and the case loader.
std::vector<std::string> coarse_solver_ids();

/// What the coarse alignment is given: its settings and the computer's site model.
struct CoarseSetup {
  CoarseSpec spec;
  NavSite nav;
  static CoarseSetup of(const Case& c) { return {c.coarse, NavSite::of(c)}; }
};

struct CoarseResult {
  Mat3 C_ip0_i = Mat3::Identity();      ///< solved (Eq 15)
  Mat3 C_p_ip0_end = Mat3::Identity();  ///< computer's C_p_ip0 at the window end (Eq 6-7)
  Mat3 C_c_i_end = Mat3::Identity();    ///< computed frame handed to the fine phase
  Mat3 C_p_n_end = Mat3::Identity();    ///< coarse result at the window end (Eq 1, 5)
  double separation_rad = 0.0;          ///< angle between the gravity directions used
  std::vector<VectorPair> pairs;        ///< the window's vector pairs (for other solvers)
  std::vector<double> history_t_s;      ///< epochs of the error history (Timeline grid)
  std::vector<Mat3> history_C_p_n;      ///< estimate at each history epoch (NaN if degenerate)
};

/// Vector pairs of every sample in the coarse window (docs/algorithm.md §5). If
/// `C_p_ip0_at` is given it receives the computer's C_p_ip0 (Eq 6-7) at every sample
/// boundary t_k, k = 0..K_c.
std::vector<VectorPair> coarse_pairs(const NavSite& nav, const Measurements& meas,
                                     std::vector<Mat3>* C_p_ip0_at = nullptr);

/// Run the setup's solver on the coarse window of the measurements.
CoarseResult coarse_align(const CoarseSetup& setup, const Measurements& meas);

/// The window-end estimate of C_p_n by solver `index` of coarse_solvers() on given
/// pairs (other settings from the setup); for comparing solvers on the same data.
/// Throws AlignmentError.
Mat3 coarse_solve_C_p_n(const CoarseSetup& setup, const CoarseResult& r, const Timeline& tl,
                        int solver_index);

}  // namespace platalign
