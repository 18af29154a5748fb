/// \file distributed_mpi.cpp
/// distributed.hpp with MPI (PLATALIGN_MPI ON).
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <thread>
#include <vector>

#include "distributed.hpp"
#include "io/binary.hpp"
#include "io/json_reader.hpp"  // InputError
#include "io/publish.hpp"      // set_interrupt_note
#include "shard.hpp"           // write_part, read_part, merge_parts

namespace platalign::distributed {

namespace {

Job g_job;
bool g_initialised_here = false;

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

// --- Rank 0's table of the work in flight, for the note when the job is stopped ---------

/// The window on rank 0: [0] the next block to hand out; [1 + rank * kMaxMonteCarloThreads
/// + worker] the block that worker of that rank holds (-1: none).
constexpr int kSlotsPerRank = kMaxMonteCarloThreads;
volatile std::int64_t* g_table = nullptr;
int g_table_ranks = 0;
/// A sweep's items: item i is block i mod B of point g_points[i div B]; B = 0: a run's
/// blocks.
std::int64_t g_blocks_per_point = 0;
const int* g_points = nullptr;

/// Decimal digits of v into p (async-signal-safe: no allocation, no stdio).
char* put_number(char* p, const char* end, std::int64_t v) {
  char digits[24];
  int n = 0;
  const bool negative = v < 0;
  std::uint64_t u = negative ? 0 - static_cast<std::uint64_t>(v) : static_cast<std::uint64_t>(v);
  do {
    digits[n++] = static_cast<char>('0' + u % 10);
    u /= 10;
  } while (u && n < 23);
  if (negative && p < end) *p++ = '-';
  while (n > 0 && p < end) *p++ = digits[--n];
  return p;
}

char* put_text(char* p, const char* end, const char* s) {
  while (*s && p < end) *p++ = *s++;
  return p;
}

/// The interrupt note on rank 0 (publish.hpp): which rank held which block when the
/// launcher stopped the job (mpirun stops every rank when one dies: its own message
/// names the rank that died).
/// Set once every work item is done (the ranks reduce their parts): the note says so.
volatile std::sig_atomic_t g_reducing = 0;

void note_work_in_flight(int) {
  static char buf[8192];
  char* p = buf;
  const char* end = buf + sizeof buf - 2;
  if (g_reducing) {
    p = put_text(p, end,
                 "platalign: rank 0: the job was stopped while the ranks reduced their "
                 "statistics (every work item was done)\n");
    ssize_t ignored = ::write(STDERR_FILENO, buf, static_cast<std::size_t>(p - buf));
    (void)ignored;
    return;
  }
  p = put_text(p, end,
               "platalign: rank 0: the job was stopped; work items in flight (block: runs ");
  p = put_number(p, end, kStatsBlockRuns);
  p = put_text(p, end, " b ... ");
  p = put_number(p, end, kStatsBlockRuns);
  p = put_text(p, end, " b + ");
  p = put_number(p, end, kStatsBlockRuns - 1);
  p = put_text(p, end, "):");
  int shown = 0;
  for (int r = 0; r < g_table_ranks && p < end; ++r)
    for (int w = 0; w < kSlotsPerRank; ++w) {
      const std::int64_t b = g_table[1 + static_cast<std::int64_t>(r) * kSlotsPerRank + w];
      if (b < 0) continue;
      p = put_text(p, end, " rank ");
      p = put_number(p, end, r);
      if (g_blocks_per_point > 0) {
        p = put_text(p, end, " point ");
        p = put_number(p, end, g_points[b / g_blocks_per_point]);
        p = put_text(p, end, " block ");
        p = put_number(p, end, b % g_blocks_per_point);
      } else {
        p = put_text(p, end, " block ");
        p = put_number(p, end, b);
      }
      p = put_text(p, end, ";");
      ++shown;
    }
  if (shown == 0) p = put_text(p, end, " none");
  *p++ = '\n';
  ssize_t ignored = ::write(STDERR_FILENO, buf, static_cast<std::size_t>(p - buf));
  (void)ignored;
}

// --- The reduction ------------------------------------------------------------------------

constexpr int kTagSize = 1, kTagBytes = 2;
constexpr std::size_t kChunk = std::size_t{1} << 30;  // MPI counts are int

void send_bytes(const std::string& b, int to) {
  const std::uint64_t n = b.size();
  MPI_Send(&n, 1, MPI_UINT64_T, to, kTagSize, MPI_COMM_WORLD);
  for (std::size_t at = 0; at < b.size(); at += kChunk)
    MPI_Send(b.data() + at, static_cast<int>(std::min(kChunk, b.size() - at)), MPI_BYTE, to,
             kTagBytes, MPI_COMM_WORLD);
}

std::string recv_bytes(int from) {
  std::uint64_t n = 0;
  MPI_Recv(&n, 1, MPI_UINT64_T, from, kTagSize, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  std::string b(n, '\0');
  for (std::size_t at = 0; at < b.size(); at += kChunk)
    MPI_Recv(b.data() + at, static_cast<int>(std::min(kChunk, b.size() - at)), MPI_BYTE, from,
             kTagBytes, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return b;
}

}  // namespace

bool built_with_mpi() { return true; }

Session::Session(int* argc, char*** argv, bool wanted) {
  if (!wanted || !launched_by_mpi()) return;
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided);
  g_initialised_here = true;
  g_job.mpi = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &g_job.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_job.size);
  if (provided < MPI_THREAD_SERIALIZED) g_job.funneled_only = true;
}

Session::~Session() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (g_initialised_here && !finalized) MPI_Finalize();
}

const Job& job() { return g_job; }

int agree(int status, int* rank0_status) {
  if (!g_job.mpi) {
    if (rank0_status) *rank0_status = status;
    return status;
  }
  int all = 0, first = status;
  MPI_Allreduce(&status, &all, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  MPI_Bcast(&first, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (rank0_status) *rank0_status = first;
  return all;
}

void check_same(std::uint64_t fingerprint, const std::string& what) {
  if (!g_job.mpi) return;
  std::uint64_t root = fingerprint;
  MPI_Bcast(&root, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  const int mine = root == fingerprint ? g_job.size : g_job.rank;
  int first = 0;
  MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  if (first < g_job.size)
    throw InputError("rank " + std::to_string(first) + " did not read the same " + what +
                     " as rank 0 (is the file the same on every node?)");
}

void abort_job(int code) {
  if (g_job.mpi) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

namespace {

/// The work counter and the table of the work in flight, in a window on rank 0 (collective
/// construction and destruction). The counter hands out chunks of kChunk consecutive items
/// (kChunk a power of two, so that a chunk of a run's blocks is one node of the merge tree:
/// a rank's part then holds a few nodes, not one per block, and its bytes stay small); a
/// rank takes the items of its chunk in order, so its items ascend. The table records, for
/// the note, which item each worker holds.
class WorkCounter {
 public:
  /// `items` work items; `threads` workers per rank (for the chunk size); a sweep's items
  /// decoded for the note with `blocks_per_point` and `points` (0, null: a run's blocks).
  WorkCounter(std::int64_t items, int threads, std::int64_t blocks_per_point, const int* points)
      : items_(items), held_(kSlotsPerRank, -1) {
    // The largest power of two <= items / (16 workers' shares), at most 64: the tail a
    // worker may hold when the others are done stays 1/16 of a share or less.
    const std::int64_t share =
        items / (16 * static_cast<std::int64_t>(g_job.size) * std::max(1, threads));
    while (chunk_ * 2 <= std::min<std::int64_t>(share, 64)) chunk_ *= 2;
    // Rank 0's: every rank must turn a counter value into the same items, whatever its
    // own thread count.
    MPI_Bcast(&chunk_, 1, MPI_INT64_T, 0, MPI_COMM_WORLD);
    const MPI_Aint cells =
        g_job.rank == 0 ? 1 + static_cast<MPI_Aint>(g_job.size) * kSlotsPerRank : 0;
    std::int64_t* base = nullptr;
    MPI_Win_allocate(cells * static_cast<MPI_Aint>(sizeof(std::int64_t)), sizeof(std::int64_t),
                     MPI_INFO_NULL, MPI_COMM_WORLD, &base, &win_);
    if (g_job.rank == 0) {
      base[0] = 0;
      std::fill(base + 1, base + cells, -1);
      g_table = base;
      g_table_ranks = g_job.size;
      g_blocks_per_point = blocks_per_point;
      g_points = points;
      set_interrupt_note(note_work_in_flight);
    }
    MPI_Barrier(MPI_COMM_WORLD);  // the table is set before anyone reads or writes it
    MPI_Win_lock_all(0, win_);
  }
  /// Waits for every rank (MPI_Win_free); until then rank 0's note names the work in flight,
  /// afterwards (end_reduction()) that the ranks reduce.
  ~WorkCounter() {
    MPI_Win_unlock_all(win_);
    MPI_Barrier(MPI_COMM_WORLD);  // every rank's work is done: no item is in flight
    if (g_job.rank == 0) {
      g_reducing = 1;
      g_table = nullptr;
    }
    MPI_Win_free(&win_);
  }
  WorkCounter(const WorkCounter&) = delete;
  WorkCounter& operator=(const WorkCounter&) = delete;
  /// The next item of this rank (>= items once all are handed out), held by `worker` until
  /// its next call. One call at a time per rank (MPI_THREAD_SERIALIZED).
  std::int64_t take(int worker) {
    if (next_ >= end_) {
      const std::int64_t one = 1;
      std::int64_t chunk = 0;
      MPI_Fetch_and_op(&one, &chunk, MPI_INT64_T, 0, 0, MPI_SUM, win_);
      MPI_Win_flush(0, win_);
      next_ = std::min(items_, chunk * chunk_);
      end_ = std::min(items_, next_ + chunk_);
      if (next_ >= end_) next_ = end_ = items_;
    }
    const std::int64_t got = next_ < end_ ? next_++ : items_;
    held_[static_cast<std::size_t>(worker)] = got < items_ ? got : -1;
    MPI_Put(&held_[static_cast<std::size_t>(worker)], 1, MPI_INT64_T, 0,
            1 + static_cast<MPI_Aint>(g_job.rank) * kSlotsPerRank + worker, 1, MPI_INT64_T, win_);
    MPI_Win_flush(0, win_);
    return got;
  }

 private:
  MPI_Win win_;
  std::int64_t items_;
  std::int64_t chunk_ = 1;
  std::int64_t next_ = 0, end_ = 0;  // this rank's chunk in progress
  std::vector<std::int64_t> held_;   // the origin buffers of the puts
};

/// Rank 0: the reduction is over, no note any more.
void end_reduction() {
  if (g_job.rank != 0) return;
  set_interrupt_note(nullptr);
  g_reducing = 0;
}

/// Collective: the parts of one Monte Carlo (`mine`: this rank's, empty if it computed none)
/// merged over a binomial tree: at step s, rank r (r mod 2s == s) sends to r - s. Rank 0
/// returns the merge of all (empty if no rank had one); the others return empty.
std::optional<McPart> reduce_parts(std::optional<McPart> mine, const Case& c, const McOptions& opt,
                                   std::size_t* largest = nullptr) {
  const int rank = g_job.rank, size = g_job.size;
  for (int step = 1; step < size; step <<= 1) {
    if (rank % (2 * step) == step) {
      ByteWriter w;
      // At its final size at once: growing by doubling would fault in its pages twice.
      if (mine) w.reserve(mine->partial.bytes() + (1u << 20));
      w.put<std::uint8_t>(mine ? 1 : 0);
      if (mine) write_part(w, *mine);
      send_bytes(w.bytes(), rank - step);
      return std::nullopt;
    }
    if (rank % (2 * step) == 0 && rank + step < size) {
      const std::string bytes = recv_bytes(rank + step);
      if (largest) *largest = std::max(*largest, bytes.size());
      ByteReader in(bytes);
      if (in.get<std::uint8_t>() == 0) continue;
      McPart theirs = read_part(in, c, opt);
      if (!in.done()) throw BinaryFormatError("bytes after a rank's statistics");
      if (!mine)
        mine.emplace(std::move(theirs));
      else
        merge_parts(*mine, std::move(theirs));
    }
  }
  return mine;
}

}  // namespace

std::optional<McData> run_monte_carlo(const Case& c, const McOptions& opt_in) {
  if (!g_job.mpi) return platalign::run_monte_carlo(c, opt_in);
  const auto t0 = std::chrono::steady_clock::now();
  McOptions opt = opt_in;
  opt.progress = nullptr;
  // An MPI without MPI_THREAD_SERIALIZED: every MPI call from the main thread, one worker.
  if (g_job.funneled_only) opt.threads = 1;
  const int blocks = blocks_of(opt.runs);
  std::optional<McPart> part;
  {
    WorkCounter counter(blocks, resolved_threads(opt.threads), 0, nullptr);
    part.emplace(run_monte_carlo_part(c, opt, [&](int worker) -> int {
      const std::int64_t b = counter.take(worker);
      return b < blocks ? static_cast<int>(b) : -1;
    }));
  }
  const auto r0 = std::chrono::steady_clock::now();
  std::size_t largest = 0;
  std::optional<McPart> all = reduce_parts(std::move(part), c, opt, &largest);
  end_reduction();
  if (g_job.rank != 0) return std::nullopt;
  all->data.mpi_ranks = g_job.size;
  all->data.reduction_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
  all->data.reduction_bytes = largest;
  all->data.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return finish_monte_carlo(c, opt, std::move(*all));
}

std::optional<SweepResult> run_sweep(const Study& s, const SweepMethod& method, int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  const SweepPlan plan = plan_sweep(s);
  const std::int64_t items = plan.items();
  std::vector<std::optional<McPart>> parts;
  {
    const int t = g_job.funneled_only ? 1 : threads;
    WorkCounter counter(items, resolved_threads(t), plan.blocks_per_point, plan.valid.data());
    parts = run_sweep_items(s, plan, t, [&](int worker) { return counter.take(worker); });
  }
  // Point by point, in order: every rank takes part in each point's reduction, and rank 0
  // finishes the point at once (it keeps its summary, not its statistics).
  const McOptions opt = sweep_point_options(s, threads);
  std::vector<nlohmann::json> results(plan.points.size());
  std::vector<double> wall(plan.points.size(), 0.0);
  for (const int p : plan.valid) {
    const auto i = static_cast<std::size_t>(p);
    std::optional<McPart> all = reduce_parts(std::move(parts[i]), *plan.cases[i], opt);
    parts[i].reset();
    if (all) results[i] = finish_sweep_point(s, method, plan, p, std::move(*all), &wall[i]);
  }
  end_reduction();
  if (g_job.rank != 0) return std::nullopt;
  SweepLayout layout;
  layout.jobs = 1;
  layout.threads_per_point = resolved_threads(threads);
  layout.mpi_ranks = g_job.size;
  layout.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return finish_sweep(s, method, plan, std::move(results), wall, layout);
}

}  // namespace platalign::distributed
