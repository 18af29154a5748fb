#include "alignment.hpp"

namespace platalign {

RunResult run_alignment(const Case& c, std::uint64_t seed, std::uint64_t run_index) {
  RunResult r;
  run_alignment(c, seed, run_index, r);
  return r;
}

void run_alignment(const Case& c, std::uint64_t seed, std::uint64_t run_index, RunResult& r,
                   Sampling sampling) {
  r.seed = seed;
  r.run_index = run_index;
  r.ok = false;
  r.failure.clear();
  r.coarse = CoarseResult{};
  r.fine.epochs.clear();
  r.score.coarse_history_abg.clear();
  r.score.fine.clear();
  draw_run(c, seed, run_index, r.draws, sampling);
  try {
    simulate_truth(c, r.draws, r.sim, sampling);
  } catch (const CvodeError& e) {
    r.failure = std::string("truth integration: ") + e.what();
    return;
  }
  const CoarseSetup coarse = CoarseSetup::of(c);
  try {
    r.coarse = coarse_align(coarse, r.sim.meas);
  } catch (const AlignmentError& e) {
    r.failure = e.what();
    return;
  }
  score_coarse(coarse, r.sim, r.coarse, r.score);
  fine_align(FineSetup::of(c), r.sim.meas, r.coarse.C_c_i_end, r.fine);
  // The scoring's finding comes first: it concerns an epoch the filter completed, so it
  // precedes any failure the filter itself ran into later.
  r.failure = score_fine(r.sim, r.draws, r.fine, r.score);
  if (r.failure.empty() && r.fine.diverged) r.failure = "fine filter diverged: " + r.fine.reason;
  if (!r.failure.empty()) return;
  r.ok = true;
}

}  // namespace platalign
