#pragma once
/// \file alignment.hpp
/// One complete alignment run: truth, coarse (§2), fine (§3), errors against truth.
#include <array>
#include <cstdint>
#include <string>

#include "coarse.hpp"
#include "fine.hpp"

namespace platalign {

struct RunResult {
  std::uint64_t seed = 0;
  std::uint64_t run_index = 0;
  bool ok = false;
  std::string failure;  ///< reason when !ok (CVODE failure, degenerate coarse, divergence)
  RunDraws draws;
  Trajectory truth;
  CoarseResult coarse;
  Vec3 coarse_abg = Vec3::Zero();          ///< error at the window end (rad)
  std::vector<Vec3> coarse_history_abg;    ///< error at each history epoch (NaN if none)
  /// Window-end error of each coarse solver on the same samples ([paper, triad,
  /// optimal]; NaN where a solver fails), to compare them run by run.
  std::array<Vec3, 3> coarse_abg_by_solver;
  FineResult fine;
};

/// Run one alignment; never throws for physics/numerics failures (recorded in the
/// result), only for programming errors.
RunResult run_alignment(const Case& c, std::uint64_t seed, std::uint64_t run_index);
/// The same into `r`, reusing its buffers (bit-identical results).
void run_alignment(const Case& c, std::uint64_t seed, std::uint64_t run_index, RunResult& r);

}  // namespace platalign
