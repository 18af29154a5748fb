#pragma once
/// \file montecarlo.hpp
/// Monte Carlo engine. Run r draws everything from the streams of (seed, r) (rng.hpp),
/// writes its scores into slot r, and the statistics are computed afterwards in run
/// order: bit-identical for any thread count and any run order.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "alignment.hpp"

namespace platalign {

/// The most worker threads a Monte Carlo accepts (`--threads`).
inline constexpr int kMaxMonteCarloThreads = 256;

struct McOptions {
  int runs = 1000;
  int threads = 0;  ///< 0: all hardware threads; at most kMaxMonteCarloThreads
  std::uint64_t seed = 1;
  /// Called after every finished run with the number finished so far (1 ... runs),
  /// one call at a time (e.g. Progress::update, progress.hpp); empty: none.
  std::function<void(int done)> progress;
};

/// The per-epoch fine series of one run, laid out from kStateLayout: alpha, beta, gamma;
/// their filter 1-sigma; the estimation error (truth - estimate) of every non-attitude
/// state; its filter 1-sigma; the NEES. Adding a state block changes nothing here.
struct FineSeries {
  static_assert(kStateLayout[0].attitude && kStateLayout[0].offset == 0 &&
                    kStateLayout[0].size == 3,
                "the attitude block comes first");
  static constexpr int kAbg = 0;
  static constexpr int kAbgSigma = 3;
  static constexpr int kOtherStates = kStates - 3;  ///< states of the non-attitude blocks
  static constexpr int error(const StateBlock& b) { return 6 + b.offset - 3; }
  static constexpr int sigma(const StateBlock& b) { return 6 + kOtherStates + b.offset - 3; }
  static constexpr int kNees = 6 + 2 * kOtherStates;
  static constexpr int kWidth = kNees + 1;
  /// Fill one epoch's row (kWidth values) from its score.
  static void fill(const FineEpochScore& s, double* row);
};

/// Per-run results, kept compactly (per-epoch series in float: 7 significant digits are
/// ample for envelopes and keep 1000 runs x 470 epochs x 19 series near 36 MB).
struct McData {
  int runs = 0;
  int fine_epochs = 0;
  int coarse_epochs = 0;
  std::vector<double> fine_t_s;      ///< [E], Timeline::fine_epoch_times()
  std::vector<double> coarse_t_s;    ///< [J], Timeline::coarse_history_times()
  std::vector<std::uint8_t> ok;      ///< [runs]
  std::vector<std::string> failure;  ///< [runs], empty when ok
  // End-of-phase values in double, SI; NaN for failed runs.
  std::vector<Vec3> coarse_abg;                         ///< [run]
  std::vector<std::vector<Vec3>> coarse_abg_by_solver;  ///< [solver][run], coarse_solvers() order
  std::vector<double> fine_final;                       ///< [run * FineSeries::kWidth]
  // Per-epoch series, [run][epoch][component] flattened.
  std::vector<float> fine_series;    ///< runs * E * FineSeries::kWidth
  std::vector<float> coarse_series;  ///< runs * J * 3 (alpha, beta, gamma)
  CvodeStats cvode;                  ///< summed over all runs
  /// The first successful run in run order, in full (Figs 3-8 of the report): the same
  /// run at any thread count.
  RunResult kept;
  int kept_run = -1;  ///< its index; -1: no run succeeded
  double wall_s = 0.0;
  int threads = 1;

  float fine(int run, int epoch, int k) const {
    return fine_series[(static_cast<std::size_t>(run) * fine_epochs + epoch) * FineSeries::kWidth +
                       k];
  }
  float coarse(int run, int epoch, int k) const {
    return coarse_series[(static_cast<std::size_t>(run) * coarse_epochs + epoch) * 3 + k];
  }
  /// Component k (FineSeries offset) of run's final fine epoch.
  double final_fine(int run, int k) const {
    return fine_final[static_cast<std::size_t>(run) * FineSeries::kWidth + k];
  }
  int failed() const;
};

/// Throws std::invalid_argument for threads outside [0, kMaxMonteCarloThreads],
/// std::runtime_error if a worker thread cannot be created (the ones started are joined
/// first), Interrupted (io/publish.hpp) once SIGINT/SIGTERM was received (the workers
/// stop after their current run).
McData run_monte_carlo(const Case& c, const McOptions& opt);

// Memory of a Monte Carlo (montecarlo_memory.cpp). Today McData grows with the number of
// runs, so a run count that cannot fit is refused before any work; the check is this one
// function, to be relaxed when the engine's memory no longer grows with runs.

/// Bytes of McData's per-run vectors for `runs` runs of `fine_epochs` fine epochs and
/// `coarse_epochs` coarse history epochs (ok, failure, coarse_abg, coarse_abg_by_solver,
/// fine_final, fine_series, coarse_series). Exact: tests/test_montecarlo.cpp checks it
/// against the vectors run_monte_carlo() fills.
std::uint64_t mc_data_bytes(std::uint64_t runs, std::uint64_t fine_epochs,
                            std::uint64_t coarse_epochs);
/// The estimated peak memory of a Monte Carlo of `runs` runs of `c` that grows with runs:
/// mc_data_bytes() plus the per-run CVODE statistics, the report's per-run arrays (as
/// JSON values and as text) and the statistics' per-run columns.
std::uint64_t monte_carlo_memory_bytes(const Case& c, std::uint64_t runs);
/// The limit the estimate must fit: PLATALIGN_MAX_MEMORY_MB (MiB) when set, else the
/// machine's physical memory (sysconf). Throws CaseError for a malformed variable.
std::uint64_t monte_carlo_memory_limit();
/// Throws CaseError "<where>: <runs> runs need an estimated ... " when the estimate
/// exceeds the limit. `where` names the source of the run count, e.g.
/// "cases/x.json: /monte_carlo/runs" or "--runs".
void check_monte_carlo_memory(const Case& c, std::uint64_t runs, const std::string& where);

}  // namespace platalign
