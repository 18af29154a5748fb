#include "alignment.hpp"

#include <limits>

namespace platalign {

RunResult run_alignment(const Case& c, std::uint64_t seed, std::uint64_t run_index) {
  RunResult r;
  run_alignment(c, seed, run_index, r);
  return r;
}

void run_alignment(const Case& c, std::uint64_t seed, std::uint64_t run_index, RunResult& r) {
  r.seed = seed;
  r.run_index = run_index;
  r.ok = false;
  r.failure.clear();
  r.coarse_history_abg.clear();
  r.coarse = CoarseResult{};
  r.fine.epochs.clear();
  draw_run(c, seed, run_index, r.draws);
  try {
    simulate_truth(c, r.draws, r.truth);
  } catch (const CvodeError& e) {
    r.failure = std::string("truth integration: ") + e.what();
    return;
  }
  try {
    r.coarse = coarse_align(c, r.truth);
  } catch (const AlignmentError& e) {
    r.failure = e.what();
    return;
  }
  const double T = c.timing.torque_period_s;
  r.coarse_abg = attitude_error_n(r.coarse.C_p_n_end, r.truth.C_p_n[c.coarse_periods()]);
  for (std::size_t i = 0; i < r.coarse.history_t_s.size(); ++i) {
    const int k = static_cast<int>(std::lround(r.coarse.history_t_s[i] / T));
    const Mat3& est = r.coarse.history_C_p_n[i];
    r.coarse_history_abg.push_back(est.allFinite()
                                       ? attitude_error_n(est, r.truth.C_p_n[k])
                                       : Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
  }
  {
    const auto& pairs = r.coarse.pairs;  // the same samples the case's solver used
    const CoarseSolver solvers[3] = {CoarseSolver::kPaper, CoarseSolver::kTriad, CoarseSolver::kOptimal};
    for (int s = 0; s < 3; ++s) {
      try {
        const Mat3 C_ip0_i = coarse_solve(c, pairs, solvers[s]);
        const Mat3 est = C_i_n(c.site, c.timing.coarse_duration_s) * C_ip0_i * r.coarse.C_p_ip0_end;
        r.coarse_abg_by_solver[s] = attitude_error_n(est, r.truth.C_p_n[c.coarse_periods()]);
      } catch (const AlignmentError&) {
        r.coarse_abg_by_solver[s] = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
      }
    }
  }
  fine_align(c, r.truth, r.coarse.C_c_i_end, r.draws, r.fine);
  if (r.fine.diverged) {
    r.failure = "fine filter diverged: " + r.fine.reason;
    return;
  }
  r.ok = true;
}

}  // namespace platalign
