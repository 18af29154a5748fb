#pragma once
/// \file distributed.hpp
/// The MPI backend (docs/distributed.md). Built when PLATALIGN_MPI is ON (the default where
/// CMake finds MPI); without it the same interface reports a job of one process.
///
/// `mpirun -np N platalign run CASE ...`: every rank reads the case and checks that it read
/// the same Monte Carlo as rank 0; the blocks of kStatsBlockRuns runs are handed out one at
/// a time from a counter in an MPI window on rank 0 (MPI_Fetch_and_op: dynamic load balance,
/// every rank's threads take part); the ranks' partial statistics are reduced over a
/// binomial tree (McPartial::merge, whose fixed block tree makes the order irrelevant); rank
/// 0 writes the outputs. The result is the single-process result bit for bit, for any N.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>

#include "montecarlo.hpp"
#include "sweep.hpp"

namespace platalign::distributed {

/// This process's place in its MPI job: rank 0 of 1 outside one.
struct Job {
  int rank = 0;
  int size = 1;
  bool mpi = false;  ///< MPI is initialised (started by an MPI launcher, built with MPI)
  /// The MPI library gave less than MPI_THREAD_SERIALIZED: one worker thread per rank.
  bool funneled_only = false;
};

/// Whether this build has the MPI backend.
bool built_with_mpi();

/// The rank and size an MPI launcher gave this process in its environment (mpirun's
/// OMPI_COMM_WORLD_RANK/SIZE, or PMI_RANK/PMI_SIZE of srun and other launchers), whether or
/// not MPI is initialised, and in a build without MPI too: rank 0 of 1 without a launcher.
inline Job launcher_job() {
  const auto env = [](const char* a, const char* b, int fallback) {
    for (const char* v : {a, b})
      if (const char* x = std::getenv(v)) return std::atoi(x);
    return fallback;
  };
  Job j;
  j.rank = env("OMPI_COMM_WORLD_RANK", "PMI_RANK", 0);
  j.size = std::max(1, env("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", 1));
  return j;
}

/// MPI for the life of the object when `wanted` (the command is distributed), the build has
/// it and an MPI launcher started the process; nothing otherwise. One per process (main(),
/// after the command line is parsed: a rank whose command line fails exits without MPI, and
/// the launcher stops the job, rather than leaving the others in a collective).
class Session {
 public:
  Session(int* argc, char*** argv, bool wanted);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

/// The job of this process (valid once a Session exists).
const Job& job();

/// Collective: every rank's `status` (0 ok, else an exit status) combined: the largest;
/// `rank0_status` is rank 0's. Without MPI: `status` itself.
int agree(int status, int* rank0_status = nullptr);

/// Collective: InputError on every rank unless all ranks hold rank 0's `fingerprint`;
/// `what` names what was compared (e.g. "the case cases/x.json, seed and run count").
void check_same(std::uint64_t fingerprint, const std::string& what);

/// Stop the whole job now with exit status `code` (MPI_Abort); without MPI, std::exit.
[[noreturn]] void abort_job(int code);

/// Collective: the Monte Carlo of `c` over the ranks of the job: on rank 0 its statistics,
/// bit-identical to run_monte_carlo(c, opt) (McData::mpi_ranks = the rank count); nullopt on
/// the other ranks. opt.threads is per rank; opt.progress is not called. Throws as
/// run_monte_carlo() on the rank where it fails (the caller aborts the job).
std::optional<McData> run_monte_carlo(const Case& c, const McOptions& opt);

/// Collective: the Monte Carlo sweep of `s` over the ranks, its (point, block) work items
/// (SweepPlan) handed out from the same counter and each point's parts reduced in turn: on
/// rank 0 the study document of run_sweep(s, monte_carlo_method()) bit for bit but
/// /performance and /generated_utc (mpi_ranks there); nullopt elsewhere. `threads` per rank.
std::optional<SweepResult> run_sweep(const Study& s, const SweepMethod& method, int threads);

}  // namespace platalign::distributed
