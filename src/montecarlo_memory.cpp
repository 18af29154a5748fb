#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <thread>

#include "io/format.hpp"
#include "montecarlo.hpp"

namespace platalign {

namespace {

/// Per kept run: its kPerRunValues doubles, and the report's per-run arrays (the run
/// index and the values: a JSON value of 16 bytes and about 28 bytes of indented text
/// each). An estimate, rounded up.
constexpr std::uint64_t kPerRunBytes =
    McPartial::kPerRunValues * sizeof(double) + (McPartial::kPerRunValues + 1) * (16 + 28);
/// A listed failure: its map node and reason.
constexpr std::uint64_t kFailureBytes = 160;
/// The executable, its libraries and their data before any work (peak RSS of a 20 s run:
/// 7.8 MB).
constexpr std::uint64_t kProcessBytes = 8ull << 20;

std::string gib(std::uint64_t bytes) {
  return format_number(static_cast<double>(bytes) / (1024.0 * 1024.0 * 1024.0), 3) + " GiB";
}

}  // namespace

std::uint64_t typical_sketch_buckets(std::uint64_t runs) {
  const double n = static_cast<double>(std::max<std::uint64_t>(runs, 2));
  const double gamma = (1.0 + kSketchRelativeAccuracy) / (1.0 - kSketchRelativeAccuracy);
  const double span = std::log(2.0 * n * std::sqrt(2.0 * std::log(n))) / std::log(gamma);
  return std::min<std::uint64_t>(kSketchMaxBuckets, static_cast<std::uint64_t>(std::ceil(span)));
}

McMemoryEstimate monte_carlo_memory(const Case& c, std::uint64_t runs, bool keep_per_run,
                                    int threads, std::size_t percentile_bytes) {
  const StatsLayout layout = stats_layout(c);
  const std::uint64_t blocks = (runs + kStatsBlockRuns - 1) / kStatsBlockRuns;
  std::uint64_t levels = 1;
  while ((1ull << levels) < blocks) ++levels;
  const std::uint64_t cells = static_cast<std::uint64_t>(layout.cells());
  const std::uint64_t qcells = static_cast<std::uint64_t>(layout.quantile_cells());
  const std::uint64_t hw = std::max(1u, std::thread::hardware_concurrency());
  const std::uint64_t workers =
      std::max<std::uint64_t>(1, std::min<std::uint64_t>(blocks, threads > 0 ? threads : hw));
  McMemoryEstimate m;
  // The partial and the pending tree nodes: the binary decomposition of the finished
  // prefix (one per level) and of the blocks finished out of order behind the unfinished
  // ones (up to two per level each side of a gap), and one per worker in hand -- never
  // more nodes than blocks (one block: the partial alone). A Moments per cell each.
  const std::uint64_t nodes = std::min<std::uint64_t>(blocks, 3 * levels + workers);
  m.tree = std::max<std::uint64_t>(1, nodes) * cells * sizeof(Moments);
  // Percentiles: exact single-precision buffers up to their capacity, then the sketch:
  // the buckets a cell of `runs` values typically spans (typical_sketch_buckets; at most
  // kSketchMaxBuckets), 4 bytes each; the exact buffers' arena stays.
  const std::uint64_t capacity =
      percentile_bytes / (std::max<std::uint64_t>(1, qcells) * sizeof(float));
  const std::uint64_t exact = qcells * std::min(runs, capacity) * sizeof(float);
  const std::uint64_t sketch = runs > capacity ? qcells * typical_sketch_buckets(runs) * 4 : 0;
  m.percentiles = exact + sketch + qcells * sizeof(AbsQuantiles);
  // Each worker's workspace (worker_heap_bytes: its lanes' run buffers, the truth's
  // workspace, a block's statistics), with one lane in use when there is one run only;
  // and the kept run, a copy of the first successful one.
  const std::uint64_t run = run_buffer_bytes(c, layout);
  const std::uint64_t idle_lanes = runs < static_cast<std::uint64_t>(kFineLanes)
                                       ? static_cast<std::uint64_t>(kFineLanes) - runs
                                       : 0;
  m.workspaces = workers * (worker_heap_bytes(c, layout) - idle_lanes * run);
  m.kept_run = run;
  m.failures = std::min<std::uint64_t>(runs, kMaxListedFailures) * kFailureBytes;
  m.per_run = keep_per_run ? runs * kPerRunBytes : 0;
  m.process = kProcessBytes;
  return m;
}

std::uint64_t monte_carlo_memory_bytes(const Case& c, std::uint64_t runs, bool keep_per_run,
                                       int threads, std::size_t percentile_bytes) {
  return monte_carlo_memory(c, runs, keep_per_run, threads, percentile_bytes).total();
}

std::uint64_t monte_carlo_memory_limit() {
  if (const char* env = std::getenv("PLATALIGN_MAX_MEMORY_MB")) {
    char* end = nullptr;
    const unsigned long long mib = std::strtoull(env, &end, 10);
    if (end == env || *end != '\0' || mib < 1 || mib > (1ull << 40))
      throw CaseError(std::string("PLATALIGN_MAX_MEMORY_MB: expected an integer number of MiB "
                                  "in [1, 2^40], got \"") +
                      env + "\"");
    return mib * 1024 * 1024;
  }
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return 16ull << 30;  // unknown: a 16-GiB machine
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page);
}

void check_monte_carlo_memory(const Case& c, std::uint64_t runs, bool keep_per_run,
                              const std::string& where) {
  const std::uint64_t need = monte_carlo_memory_bytes(c, runs, keep_per_run);
  const std::uint64_t limit = monte_carlo_memory_limit();
  if (need <= limit) return;
  throw CaseError(where + ": " + std::to_string(runs) + " runs need an estimated " + gib(need) +
                  " of memory for the Monte Carlo, above the limit of " + gib(limit) +
                  (std::getenv("PLATALIGN_MAX_MEMORY_MB") ? " (PLATALIGN_MAX_MEMORY_MB)"
                                                          : " (physical memory)") +
                  (keep_per_run ? "; use fewer runs, --per-run no, or set PLATALIGN_MAX_MEMORY_MB"
                                : "; use fewer runs or set PLATALIGN_MAX_MEMORY_MB"));
}

}  // namespace platalign
