#pragma once
/// \file alignment.hpp
/// One complete alignment run, assembled from the case: the simulator produces the
/// measurements and the truth, the coarse (§2) and fine (§3) alignment see only the
/// measurements, and the scoring compares their estimates with the truth.
#include <cstdint>
#include <string>

#include "coarse.hpp"
#include "fine.hpp"
#include "scoring.hpp"
#include "truth.hpp"

namespace platalign {

struct RunResult {
  std::uint64_t seed = 0;
  std::uint64_t run_index = 0;
  bool ok = false;
  std::string failure;  ///< reason when !ok (CVODE failure, degenerate coarse, divergence)
  RunDraws draws;
  Trajectory sim;       ///< measurements and truth
  CoarseResult coarse;  ///< the coarse estimate
  FineResult fine;      ///< the fine estimates
  RunScore score;       ///< both against the truth
};

/// Where one or more runs spent their time (CPU seconds per phase, summed): what
/// `platalign bench` divides into ns per torque period and per filter epoch.
struct PhaseTimes {
  double draw_s = 0.0;     ///< the run's random draws
  double truth_s = 0.0;    ///< the truth model (CVODE and the rotation chain)
  double coarse_s = 0.0;   ///< coarse alignment and its scoring
  double fine_s = 0.0;     ///< the fine filter
  double scoring_s = 0.0;  ///< the fine epochs against the truth
  PhaseTimes& operator+=(const PhaseTimes& o);
};

/// Run one alignment; never throws for physics/numerics failures (recorded in the
/// result), only for programming errors.
RunResult run_alignment(const Case& c, std::uint64_t seed, std::uint64_t run_index);
/// The same into `r`, reusing its buffers (bit-identical results). With Sampling::kRead
/// the truth forms only the samples the alignment reads (truth.hpp): same estimates and
/// scores, bit for bit; r.sim then holds NaN at the other samples.
/// With `times`, each phase's time is added to it (the results are the same).
void run_alignment(const Case& c, std::uint64_t seed, std::uint64_t run_index, RunResult& r,
                   Sampling sampling = Sampling::kEvery, PhaseTimes* times = nullptr);

/// Runs first, first + 1, ... first + kFineLanes - 1 into r[0], r[1], ...: each as
/// run_alignment would, their 9-state fine filters side by side (fine_align_lanes), so
/// each result is run_alignment's bit for bit. The augmented filter, or a lane whose run
/// failed before the fine phase, has its filter run on its own.
void run_alignment_lanes(const Case& c, std::uint64_t seed, std::uint64_t first,
                         RunResult* const r[kFineLanes], Sampling sampling = Sampling::kEvery,
                         PhaseTimes* times = nullptr);

}  // namespace platalign
