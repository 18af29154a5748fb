#include <unistd.h>

#include <cstdlib>
#include <string>

#include "io/format.hpp"
#include "montecarlo.hpp"

namespace platalign {

namespace {

/// What else grows with runs, per run: the per-run CVODE statistics of the engine, the
/// report's 7 per-run arrays (a JSON value of 16 bytes and about 28 bytes of indented
/// text each) and a failed run's entry, and the statistics' copies of a per-run column
/// (2 doubles). An estimate, rounded up.
constexpr std::uint64_t kAroundBytesPerRun = sizeof(CvodeStats) + 7 * (16 + 28) + 64 + 16;

std::string gib(std::uint64_t bytes) {
  return format_number(static_cast<double>(bytes) / (1024.0 * 1024.0 * 1024.0), 3) + " GiB";
}

}  // namespace

std::uint64_t mc_data_bytes(std::uint64_t runs, std::uint64_t fine_epochs,
                            std::uint64_t coarse_epochs) {
  constexpr std::uint64_t W = FineSeries::kWidth;
  const std::uint64_t solvers = coarse_solvers().size();
  const std::uint64_t per_run = sizeof(std::uint8_t)                  // ok
                                + sizeof(std::string)                 // failure
                                + (1 + solvers) * sizeof(Vec3)        // coarse_abg, by solver
                                + W * sizeof(double)                  // fine_final
                                + fine_epochs * W * sizeof(float)     // fine_series
                                + coarse_epochs * 3 * sizeof(float);  // coarse_series
  return runs * per_run;
}

std::uint64_t monte_carlo_memory_bytes(const Case& c, std::uint64_t runs) {
  const Timeline tl = c.timeline();
  return mc_data_bytes(runs, tl.fine_epoch_times().size(), tl.coarse_history_times().size()) +
         runs * kAroundBytesPerRun;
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

void check_monte_carlo_memory(const Case& c, std::uint64_t runs, const std::string& where) {
  const std::uint64_t need = monte_carlo_memory_bytes(c, runs);
  const std::uint64_t limit = monte_carlo_memory_limit();
  if (need <= limit) return;
  throw CaseError(where + ": " + std::to_string(runs) + " runs need an estimated " + gib(need) +
                  " of memory for the Monte Carlo, above the limit of " + gib(limit) +
                  (std::getenv("PLATALIGN_MAX_MEMORY_MB") ? " (PLATALIGN_MAX_MEMORY_MB)"
                                                          : " (physical memory)") +
                  "; use fewer runs or set PLATALIGN_MAX_MEMORY_MB");
}

}  // namespace platalign
