#pragma once
/// \file montecarlo.hpp
/// Monte Carlo engine. Run r draws everything from the streams of (seed, r) (rng.hpp);
/// workers take blocks of kStatsBlockRuns runs, accumulate them in run order and merge
/// the blocks in the fixed tree of mc_stats.hpp: the statistics are bit-identical for any
/// thread count and any completion order, and their memory does not grow with runs.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "alignment.hpp"
#include "fine_augmented.hpp"
#include "mc_stats.hpp"

namespace platalign {

/// The memory of the exact percentile buffers by default: 24 MiB of single-precision
/// values (the 1000-run baseline needs 17.2 MB and stays exact).
inline constexpr std::size_t kDefaultPercentileMemoryBytes = 24u << 20;

/// The most worker threads a Monte Carlo accepts (`--threads`).
inline constexpr int kMaxMonteCarloThreads = 256;

/// How the Monte Carlo computes its runs. kStreamed (default): the truth forms only the
/// samples the alignment reads (Sampling::kRead). kReference: every sample, as run-one
/// and the trace export do; kept to check the streamed engine against (bench, tests).
/// Both give the same statistics to rounding (tests/test_montecarlo.cpp).
enum class McEngine { kStreamed, kReference };
const char* engine_name(McEngine e);

struct McOptions {
  int runs = 1000;
  int threads = 0;  ///< 0: all hardware threads; at most kMaxMonteCarloThreads
  std::uint64_t seed = 1;
  /// Called after every finished run with the number finished so far (1 ... runs),
  /// one call at a time (e.g. Progress::update, progress.hpp); empty: none.
  std::function<void(int done)> progress;
  /// Keep every run's final alpha, beta, gamma (report `/per_run`, the histograms).
  bool keep_per_run = true;
  /// Memory for the exact percentile buffers (mc_stats.hpp); beyond it, the sketch.
  std::size_t percentile_memory_bytes = kDefaultPercentileMemoryBytes;
  McEngine engine = McEngine::kStreamed;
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
  static constexpr int kNees = 6 + 2 * kOtherStates;
  static constexpr int kWidth = kNees + 1;  ///< the row of the 9-state filter
  /// The columns of a block's errors and sigmas. An augmented block (offset >= kStates,
  /// fine_augmented.hpp) follows kWidth: its errors, then its sigmas, block by block.
  static constexpr int error(const StateBlock& b) {
    return b.offset < kStates ? 6 + b.offset - 3 : kWidth + 2 * (b.offset - kStates);
  }
  static constexpr int sigma(const StateBlock& b) {
    return b.offset < kStates ? 6 + kOtherStates + b.offset - 3 : error(b) + b.size;
  }
  /// The row width for a filter of `states` states.
  static constexpr int width(int states) { return kWidth + 2 * (states - kStates); }
  /// Fill one epoch's row (width(states) values) from its score, for the filter `layout`.
  static void fill(const FilterLayout& layout, const FineEpochScore& s, double* row);
};

/// The finished statistics of a Monte Carlo (mc_stats.hpp): a Summary per cell of the
/// layout, accumulated run by run and merged in a fixed tree, so nothing grows with the
/// number of runs except the optional per-run finals and the failure list (at most
/// kMaxListedFailures entries). Failed runs are counted and never in a statistic.
struct McData {
  int runs = 0;
  /// CPU time per phase, summed over the workers, and the statistics' (rows, blocks,
  /// merges, the final summaries): machine-dependent, reported under /performance.
  PhaseTimes phase_times;
  double statistics_s = 0.0;
  McEngine engine = McEngine::kStreamed;  ///< the engine that computed the runs
  int fine_epochs = 0;
  int coarse_epochs = 0;
  std::vector<double> fine_t_s;    ///< [E], Timeline::fine_epoch_times()
  std::vector<double> coarse_t_s;  ///< [J], Timeline::coarse_history_times()
  StatsLayout layout;
  /// The NEES's degrees of freedom: the fine filter's estimated states (FineSpec::nees_dof).
  int filter_states = kStates;
  FilterLayout filter_layout;  ///< its blocks (fine_augmented.hpp)
  std::vector<Summary> cells;  ///< layout order (StatsLayout)
  int failed_runs = 0;
  std::map<int, std::string> failures;  ///< the lowest kMaxListedFailures failed runs
  /// The per-run finals (McPartial::kPerRunValues per run: coarse alpha, beta, gamma at the
  /// window end, fine alpha, beta, gamma at the end; NaN for a failed run), when kept.
  bool per_run_kept = false;
  std::vector<double> per_run;
  bool percentiles_exact = true;        ///< false: some cell's percentiles are the sketch's
  std::size_t percentile_capacity = 0;  ///< values per cell kept exactly
  std::size_t stats_peak_bytes = 0;     ///< the statistics' memory at its largest
  CvodeStats cvode;                     ///< summed over all runs
  /// The first successful run in run order, in full (Figs 3-8 of the report): the same
  /// run at any thread count.
  RunResult kept;
  int kept_run = -1;  ///< its index; -1: no run succeeded
  /// Whether `kept` holds run kept_run (false in a part whose kept run is recomputed by
  /// finish_monte_carlo(): the parts of shards and MPI ranks).
  bool kept_computed = false;
  double wall_s = 0.0;
  int threads = 1;    ///< per process
  int shards = 1;     ///< the shards merged into it (`merge`), 1 otherwise
  int mpi_ranks = 1;  ///< the MPI ranks that computed it, 1 without MPI
  /// MPI: rank 0's time in the reduction of the ranks' parts (waiting for them included)
  /// and the largest part it received, in bytes.
  double reduction_s = 0.0;
  std::size_t reduction_bytes = 0;

  /// Statistics of FineSeries component k at fine epoch e; of the last epoch (the end).
  const Summary& fine(int epoch, int k) const { return cells[layout.fine_cell(epoch, k)]; }
  const Summary& final_fine(int k) const { return fine(fine_epochs - 1, k); }
  /// Coarse history epoch j, axis k (alpha, beta, gamma); the window-end solution; solver s.
  const Summary& coarse(int epoch, int k) const { return cells[layout.coarse_cell(epoch, k)]; }
  const Summary& coarse_final(int k) const { return cells[layout.coarse_final_cell(k)]; }
  const Summary& solver(int s, int k) const { return cells[layout.solver_cell(s, k)]; }
  double per_run_value(int run, int i) const {
    return per_run[static_cast<std::size_t>(run) * McPartial::kPerRunValues + i];
  }
  int failed() const { return failed_runs; }
};

/// The statistics layout of a case's Monte Carlo: its fine epochs and FineSeries
/// components, coarse history epochs and solvers.
StatsLayout stats_layout(const Case& c);
/// One run as the statistics see it (FineSeries rows of every epoch, the coarse history).
void fill_run_row(const StatsLayout& layout, const RunResult& r, RunRow& row);
/// The statistics of given runs (rows[i] is run i), exactly as run_monte_carlo() would
/// compute them from runs with these results: for tests and for tools that bring their
/// own runs. No kept run.
McData monte_carlo_statistics(const Case& c, const std::vector<RunRow>& rows, const McOptions& opt);

/// The blocks of kStatsBlockRuns runs of a Monte Carlo of `runs` runs.
int blocks_of(int runs);
/// Worker threads for a `--threads` value: itself, or all cores for 0.
int resolved_threads(int threads);
/// What one worker's workspace takes on the heap, estimated from the case and the layout:
/// kFineLanes runs' per-period and per-epoch buffers, the thread's truth workspace and a
/// block's statistics. The bytes each worker populates before its first run
/// (heap::populate_arena): an estimate, not a bound; a workspace beyond it faults the rest
/// in on first touch, as without it.
std::size_t worker_heap_bytes(const Case& c, const StatsLayout& layout);
/// One run's per-period (draws, measurements, truth) and per-epoch (filter epoch, score)
/// buffers: what each lane of a worker and the kept run hold.
std::size_t run_buffer_bytes(const Case& c, const StatsLayout& layout);

/// The McData of a Monte Carlo before any run: its epochs, layout and percentile capacity.
McData start_monte_carlo(const Case& c, const McOptions& opt);

/// A share of a Monte Carlo's blocks (docs/distributed.md): shard `index` of `count`, the
/// contiguous blocks [B index / count, B (index + 1) / count) of the B = ceil(runs /
/// kStatsBlockRuns) blocks.
struct McShard {
  int index = 0;
  int count = 1;
};
/// [first, last) of a shard's contiguous share of `items` work items (items index / count
/// ... items (index + 1) / count); std::invalid_argument unless 0 <= index < count.
std::pair<std::int64_t, std::int64_t> shard_range(std::int64_t items, const McShard& s);
/// [first, last) block of a shard of a Monte Carlo of `runs` runs.
std::pair<int, int> shard_blocks(int runs, const McShard& s);

/// The Monte Carlo of some of the blocks: `data` holds what run_monte_carlo() sets before
/// the statistics are finished (the threads, the phase times, the wall time, the lowest
/// successful run of these blocks) and `partial` the statistics of these blocks. Parts over
/// disjoint blocks merge (McPartial::merge) into the statistics of all of them, bit for bit.
struct McPart {
  McData data;
  McPartial partial;
};
/// The blocks next_block(worker) hands out (each once; -1 when none is left; called by one
/// worker at a time, with the worker's index 0 ... threads - 1: what it returns is that
/// worker's block until its next call), on opt.threads threads. `all_blocks`: it will hand
/// out every block (the percentile buffers are then sized once for all). Throws as
/// run_monte_carlo().
McPart run_monte_carlo_part(const Case& c, const McOptions& opt,
                            const std::function<int(int worker)>& next_block,
                            bool all_blocks = false);
/// The finished statistics of a part that holds every block; recomputes its kept run when
/// the part does not hold it (kept_computed false): the same run bit for bit.
McData finish_monte_carlo(const Case& c, const McOptions& opt, McPart&& part);

/// Throws std::invalid_argument for threads outside [0, kMaxMonteCarloThreads],
/// std::runtime_error if a worker thread cannot be created (the ones started are joined
/// first), Interrupted (io/publish.hpp) once SIGINT/SIGTERM was received (the workers
/// stop after their current run).
McData run_monte_carlo(const Case& c, const McOptions& opt);

// Memory of a Monte Carlo (montecarlo_memory.cpp). The statistics do not grow with runs;
// what does is the optional per-run output (McOptions::keep_per_run: the per-run finals and
// the report's /per_run arrays), so a run count whose estimate cannot fit is refused
// before any work.

/// The parts of the estimated peak memory of a Monte Carlo (docs/case-reference.md,
/// "Memory"; measured against peak RSS there).
struct McMemoryEstimate {
  std::uint64_t tree = 0;         ///< the partial and the merge tree's pending nodes
  std::uint64_t percentiles = 0;  ///< exact buffers up to their capacity, else the sketch
  std::uint64_t workspaces = 0;   ///< every worker's lanes, truth workspace and block
  std::uint64_t kept_run = 0;     ///< the sample run's copy
  std::uint64_t failures = 0;     ///< the listed failed runs
  std::uint64_t per_run = 0;      ///< per-run finals as doubles, JSON values and text
  std::uint64_t process = 0;      ///< the executable and its libraries
  std::uint64_t total() const {
    return tree + percentiles + workspaces + kept_run + failures + per_run + process;
  }
};
/// The sketch buckets a percentile cell of `runs` values typically spans: its keys run from
/// the smallest to the largest |x| (about 1.25 sigma / n and sigma sqrt(2 ln n) for n
/// Gaussian values), one per factor (1 + a) / (1 - a), at most kSketchMaxBuckets.
std::uint64_t typical_sketch_buckets(std::uint64_t runs);
McMemoryEstimate monte_carlo_memory(const Case& c, std::uint64_t runs, bool keep_per_run,
                                    int threads = 0,
                                    std::size_t percentile_bytes = kDefaultPercentileMemoryBytes);
/// monte_carlo_memory().total(): the estimated peak memory of a Monte Carlo of `runs` runs
/// of `c`. `threads` and `percentile_bytes` as McOptions::threads (0: all cores) and
/// McOptions::percentile_memory_bytes.
std::uint64_t monte_carlo_memory_bytes(
    const Case& c, std::uint64_t runs, bool keep_per_run, int threads = 0,
    std::size_t percentile_bytes = kDefaultPercentileMemoryBytes);
/// The limit the estimate must fit: PLATALIGN_MAX_MEMORY_MB (MiB) when set, else the
/// machine's physical memory (sysconf). Throws CaseError for a malformed variable.
std::uint64_t monte_carlo_memory_limit();
/// Throws CaseError "<where>: <runs> runs need an estimated ... " when the estimate
/// exceeds the limit. `where` names the source of the run count, e.g.
/// "cases/x.json: /monte_carlo/runs" or "--runs".
void check_monte_carlo_memory(const Case& c, std::uint64_t runs, bool keep_per_run,
                              const std::string& where);
/// Per-run output by default ("auto"): kept up to this many runs.
inline constexpr int kPerRunAutoLimit = 100000;

}  // namespace platalign
