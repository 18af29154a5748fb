#include "alignment.hpp"

#include <chrono>
#include <utility>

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

namespace {

/// Everything before the fine filter: draws, truth, coarse alignment and its score.
/// False (r.failure set) if the run failed on the way.
bool run_until_fine(const Case& c, std::uint64_t seed, std::uint64_t run_index, RunResult& r,
                    Sampling sampling, Laps& laps) {
  r.seed = seed;
  r.run_index = run_index;
  r.ok = false;
  r.failure.clear();
  r.coarse = CoarseResult{};
  r.sim.truth.cvode = CvodeStats{};  // a run that fails before its solve reports none
  // r.fine.epochs is left to the filter (which reuses its elements), or cleared below.
  r.score.coarse_history_abg.clear();
  r.score.fine.clear();
  draw_run(c, seed, run_index, r.draws, sampling);
  laps.lap(&PhaseTimes::draw_s);
  try {
    simulate_truth(c, r.draws, r.sim, sampling);
  } catch (const CvodeError& e) {
    r.failure = std::string("truth integration: ") + e.what();
    r.fine.epochs.clear();
    return false;
  }
  laps.lap(&PhaseTimes::truth_s);
  const CoarseSetup coarse = CoarseSetup::of(c);
  try {
    r.coarse = coarse_align(coarse, r.sim.meas);
  } catch (const AlignmentError& e) {
    r.failure = e.what();
    r.fine.epochs.clear();
    return false;
  }
  score_coarse(coarse, r.sim, r.coarse, r.score);
  laps.lap(&PhaseTimes::coarse_s);
  return true;
}

/// The run's verdict from its scoring's finding (score_fine's).
void verdict_after_fine(RunResult& r, std::string scoring_failure) {
  // The scoring's finding comes first: it concerns an epoch the filter completed, so it
  // precedes any failure the filter itself ran into later.
  r.failure = std::move(scoring_failure);
  if (r.failure.empty() && r.fine.diverged) r.failure = "fine filter diverged: " + r.fine.reason;
  if (!r.failure.empty()) return;
  r.ok = true;
}

}  // namespace

void run_alignment(const Case& c, std::uint64_t seed, std::uint64_t run_index, RunResult& r,
                   Sampling sampling, PhaseTimes* times) {
  Laps laps(times);
  if (!run_until_fine(c, seed, run_index, r, sampling, laps)) return;
  fine_align(FineSetup::of(c), r.sim.meas, r.coarse.C_c_i_end, r.fine);
  laps.lap(&PhaseTimes::fine_s);
  verdict_after_fine(r, score_fine(r.sim, r.draws, r.fine, r.score));
  laps.lap(&PhaseTimes::scoring_s);
}

void run_alignment_lanes(const Case& c, std::uint64_t seed, std::uint64_t first,
                         RunResult* const r[kFineLanes], Sampling sampling, PhaseTimes* times) {
  Laps laps(times);
  bool reached[kFineLanes];
  bool all = true;
  for (int l = 0; l < kFineLanes; ++l) {
    reached[l] =
        run_until_fine(c, seed, first + static_cast<std::uint64_t>(l), *r[l], sampling, laps);
    all = all && reached[l];
  }
  const FineSetup setup = FineSetup::of(c);
  const bool side_by_side = all && setup.tuning.augment.empty();
  if (side_by_side) {
    const Measurements* meas[kFineLanes];
    Mat3 start[kFineLanes];
    FineResult* out[kFineLanes];
    for (int l = 0; l < kFineLanes; ++l) {
      meas[l] = &r[l]->sim.meas;
      start[l] = r[l]->coarse.C_c_i_end;
      out[l] = &r[l]->fine;
    }
    fine_align_lanes(setup, meas, start, out);
  } else {
    for (int l = 0; l < kFineLanes; ++l)
      if (reached[l]) fine_align(setup, r[l]->sim.meas, r[l]->coarse.C_c_i_end, r[l]->fine);
  }
  laps.lap(&PhaseTimes::fine_s);
  if (side_by_side) {
    const Trajectory* sim[kFineLanes];
    const RunDraws* draws[kFineLanes];
    const FineResult* fine[kFineLanes];
    RunScore* score[kFineLanes];
    for (int l = 0; l < kFineLanes; ++l) {
      sim[l] = &r[l]->sim;
      draws[l] = &r[l]->draws;
      fine[l] = &r[l]->fine;
      score[l] = &r[l]->score;
    }
    std::string failure[kFineLanes];
    score_fine_lanes(sim, draws, fine, score, failure);
    for (int l = 0; l < kFineLanes; ++l) verdict_after_fine(*r[l], std::move(failure[l]));
  } else {
    for (int l = 0; l < kFineLanes; ++l)
      if (reached[l])
        verdict_after_fine(*r[l], score_fine(r[l]->sim, r[l]->draws, r[l]->fine, r[l]->score));
  }
  laps.lap(&PhaseTimes::scoring_s);
}

}  // namespace platalign
