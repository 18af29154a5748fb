#include "alignment.hpp"

#include <chrono>

namespace platalign {

PhaseTimes& PhaseTimes::operator+=(const PhaseTimes& o) {
  draw_s += o.draw_s;
  truth_s += o.truth_s;
  coarse_s += o.coarse_s;
  fine_s += o.fine_s;
  scoring_s += o.scoring_s;
  return *this;
}

namespace {
/// Adds the time since the last lap to a phase (nothing without a PhaseTimes).
class Laps {
 public:
  explicit Laps(PhaseTimes* t) : t_(t) {
    if (t_) last_ = std::chrono::steady_clock::now();
  }
  void lap(double PhaseTimes::*phase) {
    if (!t_) return;
    const auto now = std::chrono::steady_clock::now();
    t_->*phase += std::chrono::duration<double>(now - last_).count();
    last_ = now;
  }

 private:
  PhaseTimes* t_;
  std::chrono::steady_clock::time_point last_;
};
}  // namespace

RunResult run_alignment(const Case& c, std::uint64_t seed, std::uint64_t run_index) {
  RunResult r;
  run_alignment(c, seed, run_index, r);
  return r;
}

void run_alignment(const Case& c, std::uint64_t seed, std::uint64_t run_index, RunResult& r,
                   Sampling sampling, PhaseTimes* times) {
  Laps laps(times);
  r.seed = seed;
  r.run_index = run_index;
  r.ok = false;
  r.failure.clear();
  r.coarse = CoarseResult{};
  r.fine.epochs.clear();
  r.score.coarse_history_abg.clear();
  r.score.fine.clear();
  draw_run(c, seed, run_index, r.draws, sampling);
  laps.lap(&PhaseTimes::draw_s);
  try {
    simulate_truth(c, r.draws, r.sim, sampling);
  } catch (const CvodeError& e) {
    r.failure = std::string("truth integration: ") + e.what();
    return;
  }
  laps.lap(&PhaseTimes::truth_s);
  const CoarseSetup coarse = CoarseSetup::of(c);
  try {
    r.coarse = coarse_align(coarse, r.sim.meas);
  } catch (const AlignmentError& e) {
    r.failure = e.what();
    return;
  }
  score_coarse(coarse, r.sim, r.coarse, r.score);
  laps.lap(&PhaseTimes::coarse_s);
  fine_align(FineSetup::of(c), r.sim.meas, r.coarse.C_c_i_end, r.fine);
  laps.lap(&PhaseTimes::fine_s);
  // The scoring's finding comes first: it concerns an epoch the filter completed, so it
  // precedes any failure the filter itself ran into later.
  r.failure = score_fine(r.sim, r.draws, r.fine, r.score);
  laps.lap(&PhaseTimes::scoring_s);
  if (r.failure.empty() && r.fine.diverged) r.failure = "fine filter diverged: " + r.fine.reason;
  if (!r.failure.empty()) return;
  r.ok = true;
}

}  // namespace platalign
