#pragma once
/// \file fine_augmented.hpp
/// The augmented fine filter (docs/algorithm.md §11): Eq 20's states [phi, D_F, K_a0]
/// followed by the sensor-error blocks the case selects (/fine/augment), each a random
/// constant with its prior from the case's own sensor model. Same closed loop, same
/// measurement (Eq 19), same exact discretisation of Eq 18; the blocks enter
///  - the attitude error rate (gyro and torquer terms, Eq 16-17): phi' = -[w x] phi + D_F
///    + b(w_cmd, f_c) theta, discretised over each torque period exactly as
///    int_0^T exp(-[w x](T - s)) b(s) ds: Gamma diag(w_cmd) for the torquer scale factors,
///    Gamma M(w_cmd) for its misalignment (w_cmd constant over the period), and a 5-node
///    Gauss-Legendre quadrature for the specific-force terms (f_c turns with the frame);
///  - the measurement (accelerometer terms, Eq 8-9): H gains diag(g_c), diag(|g_c|), M(g_c).
/// M(v) is the 3x6 Jacobian of E v in E's components (xy, xz, yx, yz, zx, zy).
///
/// The layout is data (StateBlock, offsets after Eq 20's nine states); the 9-state filter
/// (fine.cpp, fine_kernel.hpp) is the fast path of an empty /fine/augment and is not
/// touched. This filter is dense (Eigen, dynamic size), simple rather than fast; its
/// agreement with the 9-state kernel when no block is estimated is a test.
/// Adding a block: its AugmentKind and sensor source (case.hpp, case.cpp), its row here
/// (kAugmentBlocks), its coupling in rate_coupling()/measurement_columns(), and its true
/// value in scoring.cpp (true_augmented_state).
#include <span>
#include <string>
#include <vector>

#include "fine.hpp"

namespace platalign {

/// What is printed about a block (units at the edges: unit_si is one report unit in SI).
struct AugmentBlockInfo {
  AugmentKind kind;
  const char* id;          ///< the /fine/augment name, key stem in reports
  const char* symbol;      ///< as printed
  const char* title;       ///< what it is
  int size;                ///< components
  const char* unit;        ///< report unit key
  const char* unit_label;  ///< printed unit
  double unit_si;          ///< one report unit in SI
  bool gyro;               ///< couples into the attitude error rate (else into H)
};
std::span<const AugmentBlockInfo> augment_blocks();
const AugmentBlockInfo& augment_info(AugmentKind k);

/// Component i of a block of `size` components: x y z (3), xy xz yx yz zx zy (6, an
/// off-diagonal installation error), xx xy ... zz (9, row-major 3x3).
const char* component_name(int size, int i);

/// The filter's state layout: kStateLayout, then the case's blocks in /fine/augment order.
struct FilterLayout {
  std::vector<StateBlock> blocks;
  std::vector<AugmentKind> kinds;  ///< [block - kStateLayout.size()]
  int n = kStates;                 ///< total states
  int augmented() const { return n - kStates; }
  static FilterLayout of(const FineSpec& f);
  /// The layout of a filter that estimated these blocks (FineResult::augmented_kinds).
  static FilterLayout of_kinds(const std::vector<AugmentKind>& kinds);
};

/// M(v): d(E v)/dE for E off-diagonal, components (xy, xz, yx, yz, zx, zy).
Eigen::Matrix<double, 3, 6> installation_jacobian(const Vec3& v);
/// The 3x9 Jacobian of K u in K's row-major components (K 3x3).
Eigen::Matrix<double, 3, 9> matrix_jacobian(const Vec3& u);

/// The augmented blocks' part of the attitude error rate at specific force f_c (c axes)
/// and command w_cmd: b (3 x layout.augmented()); zero columns for measurement blocks.
Eigen::MatrixXd rate_coupling(const FilterLayout& layout, const Vec3& w_cmd, const Vec3& f_c);
/// The augmented blocks' columns of H for a sample predicted as g_c (3 x augmented()).
Eigen::MatrixXd measurement_columns(const FilterLayout& layout, const Vec3& g_c);

/// Does any block depend on the specific force along the trajectory (k_g1, k_g3)?
bool has_f_dependent_coupling(const FilterLayout& layout);

/// The phi rows of one torque period's transition into the augmented states:
/// int_0^T exp(-[w x](T - s)) b(s) ds, b at the computed frame's specific force.
/// C_c_i_start: computed frame at the period's start t0; w: its rate; w_cmd: the command.
Eigen::MatrixXd period_coupling(const FilterLayout& layout, const PeriodTransition& pt,
                                const Mat3& C_e_n, const Mat3& C_c_i_start, const Vec3& w,
                                const Vec3& w_cmd, double t0, double T, const Vec3& f_n);

/// P0 of the augmented filter: initial_covariance() and the blocks' sigma^2 on the diagonal.
Eigen::MatrixXd augmented_initial_covariance(const FineSpec& f, const Mat3& C_c_n);
/// The initial estimate: 0 for Eq 20's states, each block's mean.
Eigen::VectorXd augmented_initial_state(const FineSpec& f);

/// The augmented filter over the fine phase (instantaneous samples only; the case refuses
/// the other kind). Fills each FineEpoch's x, P (Eq 20's states: the estimate and the
/// marginal covariance) and x_aug, P_full.
/// What the augmented filter used at one epoch (the observability analysis replays it):
/// the filter period's dense transition and the epoch's measurement Jacobian.
struct AugmentedStep {
  Eigen::MatrixXd Phi, H;
};
void fine_align_augmented(const FineSetup& setup, const Measurements& meas, const Mat3& C_c_i_start,
                          FineResult& out, std::vector<AugmentedStep>* steps = nullptr);

}  // namespace platalign
