#pragma once
/// \file truth.hpp
/// The truth model: a gimbaled platform torqued by commanded rates, drifting with its
/// gyro errors, on the rotating earth (docs/conventions.md "Signs and error definitions").
///
///   w_ip_p(t) = (C_sg_p + dK_G) w_cmd,k + k_g0 + n_g,k + eps_f(f_p(t))      (Eq 16, 17)
///   dC_p_i/dt = C_p_i [w_ip_p x],   C_p_n(t) = C_i_n(t) C_p_i(t)            (Eq 1, 4)
///
/// Two integrators, selected by `truth.integrator` and cross-checked by the tests:
///  * factored (default): C_p_i(t) = D(t) U(t). U is the exact product of rotation
///    exponentials of the part of the rate that is constant over each torque period
///    (command through the torquer, drift bias, held gyro noise). D = D0 exp([rho x])
///    carries the rest, the specific-force-dependent drift eps_f, with
///    drho/dt = Jr^-1(rho) U(t) eps_f(t), integrated by CVODE in one solve over the
///    whole run: its right-hand side is continuous across torque periods, so no restart
///    is needed, and every sample time is read from CVODE's dense output.
///  * direct: CVODE integrates the complete rate period by period (restarted at every
///    discontinuity of the command), as a rotation vector relative to the period start.
/// Both keep C_p_i orthonormal by construction (products of exact rotations).
#include <cstdint>
#include <vector>

#include "case.hpp"
#include "cvode.hpp"
#include "measurements.hpp"
#include "sensors.hpp"

namespace platalign {

/// Which samples a simulation forms. kEvery: all K (run-one, traces, the covariance
/// analysis' nominal runs, the reference engine). kRead: only those the alignment reads
/// (Timeline::sample_read: the coarse window and the fine epochs), the Monte Carlo's
/// streamed engine; the others are NaN, and their noise is skipped in its stream, so the
/// samples formed are bit for bit those of kEvery.
enum class Sampling { kEvery, kRead };
/// Whether sample k (1..K) is formed under `sampling`.
inline bool forms(Sampling sampling, const Timeline& tl, int k) {
  return sampling == Sampling::kEvery || tl.sample_read(k);
}

/// Everything random in one run, drawn from the run's streams (rng.hpp).
struct RunDraws {
  Mat3 C_p_n0 = Mat3::Identity();  ///< true initial attitude
  SensorErrors errors;
  std::vector<Vec3> gyro_noise_rad_per_s;  ///< [k-1]: held over torque period k
  std::vector<Vec3> accel_noise_mps2;      ///< [k-1]: added to sample k (NaN if not formed)
};

/// C_p_n(0) = R_U(azimuth) R_E(pitch) R_N(roll) (docs/algorithm.md §2).
Mat3 initial_attitude(double roll_rad, double pitch_rad, double azimuth_rad);

/// Draw a run's randomness for (case seed, run index).
RunDraws draw_run(const Case& c, std::uint64_t seed, std::uint64_t run_index);
/// The same into `out`, reusing its buffers (the Monte Carlo's per-thread workspace).
void draw_run(const Case& c, std::uint64_t seed, std::uint64_t run_index, RunDraws& out,
              Sampling sampling = Sampling::kEvery);

/// What only the simulator knows about a run, sampled at the torque-period boundaries.
struct TruthSamples {
  double g_mps2 = 0.0;         ///< gravity magnitude of the truth model at the site
  std::vector<Mat3> C_p_n;     ///< [k], k = 0..K: true attitude at t_k
  std::vector<Vec3> f_true_p;  ///< [k-1]: true specific force of sample k (no errors)
  CvodeStats cvode;
  /// Bookkeeping of a reused buffer: the samples not formed under Sampling::kRead for
  /// this timeline are NaN already.
  bool unformed_nan = false;
  Timeline formed_for;
};

/// A simulated run: the measurements a platform computer would have, and the truth
/// behind them, kept apart so that the estimators can be handed only the first.
struct Trajectory {
  Measurements meas;
  TruthSamples truth;
  int periods() const { return meas.periods(); }
};

/// The total work bound of one run's truth integration: the CVODE steps of all its solves
/// together (factored: its one solve; direct: the sum over its per-period solves) may not
/// exceed truth.max_steps, nor may any one call. A run that needs more fails with
/// CvodeError "step budget exhausted" (a failed run, alignment.cpp).
long truth_step_budget(const TruthSpec& t);

/// Integrate the truth for the case's whole run (coarse + fine). Throws CvodeError when
/// the integration fails or exceeds truth_step_budget().
Trajectory simulate_truth(const Case& c, const RunDraws& draws);
/// The same into `out`, reusing its buffers; with Sampling::kRead only the samples the
/// alignment reads are formed (the rest NaN; `draws` from draw_run with the same sampling).
void simulate_truth(const Case& c, const RunDraws& draws, Trajectory& out,
                    Sampling sampling = Sampling::kEvery);

namespace truth_detail {
/// Ub[k] = dq_1 dq_2 ... dq_k for k = 1..K, from dq_k held in Ub[k] (Ub[0] set to 1):
/// simulate_truth's chain of period boundaries, in segments side by side (truth.cpp).
void chain_boundaries(std::vector<Quat>& Ub);
}  // namespace truth_detail

}  // namespace platalign
