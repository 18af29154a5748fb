#include "montecarlo.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "heap.hpp"
#include "io/publish.hpp"  // interrupt_signal

namespace platalign {

const char* engine_name(McEngine e) { return e == McEngine::kStreamed ? "streamed" : "reference"; }

void FineSeries::fill(const FilterLayout& layout, const FineEpochScore& s, double* row) {
  for (int k = 0; k < 3; ++k) {
    row[kAbg + k] = s.abg(k);
    row[kAbgSigma + k] = s.abg_sigma(k);
  }
  for (const StateBlock& b : kStateLayout) {
    if (b.attitude) continue;
    for (int i = 0; i < b.size; ++i) {
      row[error(b) + i] = s.error(b.offset + i);
      row[sigma(b) + i] = s.sigma(b.offset + i);
    }
  }
  row[kNees] = s.nees;
  for (std::size_t bi = kStateLayout.size(); bi < layout.blocks.size(); ++bi) {
    const StateBlock& b = layout.blocks[bi];
    for (int i = 0; i < b.size; ++i) {
      row[error(b) + i] = s.aug_error(b.offset - kStates + i);
      row[sigma(b) + i] = s.aug_sigma(b.offset - kStates + i);
    }
  }
}

StatsLayout stats_layout(const Case& c) {
  const Timeline tl = c.timeline();
  // Percentiles for alpha, beta, gamma and the state errors; means only for the filter's
  // sigmas and the NEES.
  const FilterLayout filter = FilterLayout::of(c.fine);
  std::vector<bool> quantiles(FineSeries::width(filter.n), false);
  for (int k = 0; k < 3; ++k) quantiles[FineSeries::kAbg + k] = true;
  for (const StateBlock& b : filter.blocks)
    if (!b.attitude)
      for (int i = 0; i < b.size; ++i) quantiles[FineSeries::error(b) + i] = true;
  return StatsLayout::make(static_cast<int>(tl.fine_epoch_times().size()), quantiles,
                           static_cast<int>(tl.coarse_history_times().size()),
                           static_cast<int>(coarse_solvers().size()));
}

void fill_run_row(const StatsLayout& layout, const RunResult& r, RunRow& row) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  const int W = layout.fine_width();
  row.ok = r.ok;
  row.failure = r.failure;
  row.cvode = r.sim.truth.cvode;
  if (!r.ok) return;  // counted as failed; its values are in no statistic
  const FilterLayout filter = FilterLayout::of_kinds(r.fine.augmented_kinds);
  if (W != FineSeries::width(filter.n))
    throw std::logic_error("fill_run_row: the run's filter does not fit the statistics layout");
  const std::size_t E = layout.fine_epochs, J = layout.coarse_epochs;
  row.fine.resize(E * W);
  for (std::size_t e = 0; e < E; ++e)
    if (e < r.score.fine.size())
      FineSeries::fill(filter, r.score.fine[e], &row.fine[e * W]);
    else
      std::fill(&row.fine[e * W], &row.fine[e * W] + W, nan);
  const auto& hist = r.score.coarse_history_abg;
  row.coarse.resize(J * 3);
  for (std::size_t j = 0; j < J; ++j)
    for (int k = 0; k < 3; ++k) row.coarse[j * 3 + k] = j < hist.size() ? hist[j](k) : nan;
  for (int k = 0; k < 3; ++k) row.coarse_final[k] = r.score.coarse_abg(k);
  row.by_solver.resize(static_cast<std::size_t>(layout.solvers) * 3);
  for (int s = 0; s < layout.solvers; ++s)
    for (int k = 0; k < 3; ++k)
      row.by_solver[static_cast<std::size_t>(s * 3 + k)] =
          static_cast<std::size_t>(s) < r.score.coarse_abg_by_solver.size()
              ? r.score.coarse_abg_by_solver[s](k)
              : nan;
}

namespace {

/// Values per cell that fit the percentile memory.
std::size_t exact_capacity(const StatsLayout& layout, std::size_t bytes) {
  const std::size_t cells = std::max(1, layout.quantile_cells());
  return bytes / (cells * sizeof(float));
}

}  // namespace

int blocks_of(int runs) { return (runs + kStatsBlockRuns - 1) / kStatsBlockRuns; }

std::size_t run_buffer_bytes(const Case& c, const StatsLayout& layout) {
  // See worker_heap_bytes(): a run's per-period and per-epoch buffers.
  constexpr std::size_t kPerPeriodRun = 5 * sizeof(Vec3) + sizeof(Mat3);
  constexpr std::size_t kPerEpochRun = 1536;
  return static_cast<std::size_t>(std::max(0, c.torque_periods())) * kPerPeriodRun +
         static_cast<std::size_t>(std::max(0, layout.fine_epochs)) * kPerEpochRun;
}

std::size_t worker_heap_bytes(const Case& c, const StatsLayout& layout) {
  // Per torque period and run: the draws (gyro and accelerometer noise), the measurements
  // (commands, specific forces), the truth (C_p_n, the true specific force): 5 Vec3 and a
  // Mat3. Per period and thread: the truth's workspace (rates, the chain, the C_i_n table,
  // the sample rotations), about as much again. Per fine epoch and run: the filter's epoch
  // (its 9x9 and more) and its score. Per cell: a block's values and moments; per
  // percentile cell its buffer. The constants round the types' sizes up (the measured
  // first-touch faults of a baseline worker, about 7.5 MB, are below the 8.7 MB this gives).
  constexpr std::size_t kPerPeriodThread = 256;
  constexpr std::size_t kSlack = std::size_t{1} << 20;
  const auto K = static_cast<std::size_t>(std::max(0, c.torque_periods()));
  const auto cells = static_cast<std::size_t>(layout.cells());
  const auto quantile_cells = static_cast<std::size_t>(layout.quantile_cells());
  return kFineLanes * run_buffer_bytes(c, layout) + K * kPerPeriodThread +
         cells * (kStatsBlockRuns * sizeof(double) + sizeof(Moments)) +
         quantile_cells * (kStatsBlockRuns * sizeof(float) + sizeof(AbsQuantiles)) + kSlack;
}

int resolved_threads(int threads) {
  return threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

McData start_monte_carlo(const Case& c, const McOptions& opt) {
  const Timeline tl = c.timeline();
  McData d;
  d.runs = opt.runs;
  d.engine = opt.engine;
  d.fine_t_s = tl.fine_epoch_times();
  d.coarse_t_s = tl.coarse_history_times();
  d.fine_epochs = static_cast<int>(d.fine_t_s.size());
  d.coarse_epochs = static_cast<int>(d.coarse_t_s.size());
  d.layout = stats_layout(c);
  d.filter_layout = FilterLayout::of(c.fine);
  d.filter_states = c.fine.nees_dof();
  d.percentile_capacity = exact_capacity(d.layout, opt.percentile_memory_bytes);
  return d;
}

namespace {

void finish(McData& d, McPartial& p) {
  d.cells = p.summaries(std::max(1, d.threads));
  d.failed_runs = static_cast<int>(p.failed());
  d.failures = p.listed_failures();
  d.per_run_kept = p.per_run_kept();
  d.per_run = p.release_per_run();
  d.percentiles_exact = p.percentiles_exact();
  d.cvode = p.cvode();
}

Sampling sampling_of(McEngine e) {
  return e == McEngine::kStreamed ? Sampling::kRead : Sampling::kEvery;
}

}  // namespace

McData monte_carlo_statistics(const Case& c, const std::vector<RunRow>& rows,
                              const McOptions& opt) {
  McOptions o = opt;
  o.runs = static_cast<int>(rows.size());
  McData d = start_monte_carlo(c, o);
  McPartial p(d.layout, d.percentile_capacity, o.keep_per_run, o.runs);
  BlockStats b;
  for (int blk = 0; blk < blocks_of(o.runs); ++blk) {
    b.reset(d.layout, blk, o.keep_per_run);
    for (int r = blk * kStatsBlockRuns; r < std::min(o.runs, (blk + 1) * kStatsBlockRuns); ++r)
      b.add_run(d.layout, r, rows[static_cast<std::size_t>(r)], o.keep_per_run);
    p.add(b);
    d.stats_peak_bytes = std::max(d.stats_peak_bytes, p.bytes());
  }
  finish(d, p);
  return d;
}

std::pair<std::int64_t, std::int64_t> shard_range(std::int64_t items, const McShard& s) {
  if (s.count < 1 || s.index < 0 || s.index >= s.count)
    throw std::invalid_argument("shard " + std::to_string(s.index) + "/" + std::to_string(s.count) +
                                ": expected I/N with 0 <= I < N");
  return {items * s.index / s.count, items * (s.index + 1) / s.count};
}

std::pair<int, int> shard_blocks(int runs, const McShard& s) {
  const auto [first, last] = shard_range(blocks_of(runs), s);
  return {static_cast<int>(first), static_cast<int>(last)};
}

McPart run_monte_carlo_part(const Case& c, const McOptions& opt,
                            const std::function<int(int worker)>& next_block, bool all_blocks) {
  const auto t0 = std::chrono::steady_clock::now();
  McData d = start_monte_carlo(c, opt);
  if (opt.threads < 0 || opt.threads > kMaxMonteCarloThreads)
    throw std::invalid_argument("Monte Carlo threads must be in [0, " +
                                std::to_string(kMaxMonteCarloThreads) + "], got " +
                                std::to_string(opt.threads));
  const int blocks = blocks_of(opt.runs);
  int threads =
      opt.threads > 0 ? opt.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::max(1, std::min(threads, blocks));
  d.threads = threads;
  McPartial partial(d.layout, d.percentile_capacity, opt.keep_per_run, opt.runs, all_blocks);
  const Sampling sampling = sampling_of(opt.engine);
  std::mutex take;  // next_block() is called by one thread at a time
  int done = 0;     // runs finished, guarded by merge
  std::mutex merge;
  // Once every percentile cell of the partial is a sketch, blocks come as sketch keys: the
  // logarithms are taken by the workers, outside the merge lock (the same sketch).
  std::atomic<bool> sketched{false};
  std::atomic<bool> stop{false};  // a thread could not start, a worker failed, or a signal
  std::exception_ptr failure;     // the first exception of a worker, rethrown after join
  const std::size_t heap_bytes = worker_heap_bytes(c, d.layout);
  auto work = [&](int worker) {
    // Before its workspace exists: the workspace then lands on resident pages (heap.hpp).
    heap::populate_arena(heap_bytes);
    RunResult lanes[kFineLanes];  // this thread's workspace: its buffers are reused
    RunRow row;
    BlockStats block;
    PhaseTimes times;  // this thread's, added to d.phase_times when it stops
    double stats_s = 0.0;
    struct Flush {  // on every way out of the loop
      PhaseTimes& t;
      double& s;
      McData& d;
      std::mutex& m;
      ~Flush() {
        std::lock_guard<std::mutex> lock(m);
        d.phase_times += t;
        d.statistics_s += s;
      }
    } flush{times, stats_s, d, merge};
    for (;;) {
      if (stop.load() || interrupt_signal() != 0) return;
      int b;
      {
        std::lock_guard<std::mutex> lock(take);
        b = next_block(worker);
      }
      if (b < 0) return;
      if (b >= blocks)
        throw std::logic_error("Monte Carlo: block " + std::to_string(b) + " handed out of " +
                               std::to_string(blocks));
      block.reset(d.layout, b, opt.keep_per_run);
      const int end = std::min(opt.runs, (b + 1) * kStatsBlockRuns);
      const auto one_run = [&](int run, RunResult& r) {
        try {
          run_alignment(c, opt.seed, static_cast<std::uint64_t>(run), r, sampling, &times);
        } catch (const std::exception& e) {
          // Anything else escaping a run is recorded, never crashes the batch.
          r.ok = false;
          r.failure = std::string("internal error: ") + e.what();
          r.sim.truth.cvode = CvodeStats{};  // nothing of another run's is counted
        }
      };
      for (int first = b * kStatsBlockRuns; first < end;) {
        if (stop.load() || interrupt_signal() != 0) return;
        // The streamed engine filters kFineLanes runs side by side (the same numbers); the
        // reference engine, its check, one run at a time.
        const int n =
            opt.engine == McEngine::kStreamed && end - first >= kFineLanes ? kFineLanes : 1;
        if (n == 1) {
          one_run(first, lanes[0]);
        } else {
          RunResult* r[kFineLanes];
          for (int l = 0; l < kFineLanes; ++l) r[l] = &lanes[l];
          try {
            run_alignment_lanes(c, opt.seed, static_cast<std::uint64_t>(first), r, sampling,
                                &times);
          } catch (const std::exception&) {
            for (int l = 0; l < n; ++l) one_run(first + l, lanes[l]);  // whose it was
          }
        }
        for (int l = 0; l < n; ++l) {
          const int run = first + l;
          RunResult& r = lanes[l];
          const auto s0 = std::chrono::steady_clock::now();
          fill_run_row(d.layout, r, row);
          block.add_run(d.layout, run, row, opt.keep_per_run);
          stats_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
          std::lock_guard<std::mutex> lock(merge);
          // The lowest successful index wins, whichever thread finishes first; blocks are
          // handed out in order, so this copies a handful of runs at most.
          if (r.ok && (d.kept_run < 0 || run < d.kept_run)) {
            d.kept = r;
            d.kept_run = run;
          }
          if (opt.progress) opt.progress(++done);  // under the lock: 1, 2, ... in order
        }
        first += n;
      }
      const auto s0 = std::chrono::steady_clock::now();
      block.summarise(d.layout, sketched.load());  // outside the lock
      std::lock_guard<std::mutex> lock(merge);
      partial.add(block);
      if (!sketched.load() && partial.all_sketched()) sketched = true;
      d.stats_peak_bytes = std::max(d.stats_peak_bytes, partial.bytes());
      stats_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
    }
  };
  // No worker starts its first run before every thread exists: a pool that cannot be
  // completed (the address space or the process limit exhausted) is abandoned before any
  // worker allocates its workspace, so the refusal is clean whatever the timing (the
  // workers' allocations racing the thread creation could exhaust memory inside a library
  // that does not check its allocations, e.g. SUNDIALS' N_VClone).
  std::mutex gate;
  std::condition_variable gate_opened;
  bool pool_complete = false;
  auto worker = [&](int index) {
    try {
      if (index != 0) {
        std::unique_lock<std::mutex> lock(gate);
        gate_opened.wait(lock, [&] { return pool_complete || stop.load(); });
      }
      if (stop.load()) return;
      work(index);
    } catch (...) {  // never std::terminate: the first one is rethrown after the join
      std::lock_guard<std::mutex> lock(merge);
      if (!failure) failure = std::current_exception();
      stop = true;
    }
  };
  std::vector<std::thread> pool;
  try {
    // pthread_create refusing (std::system_error) and the thread's own state not fitting
    // (std::bad_alloc, under an address-space limit) alike: the started ones are joined,
    // never destroyed joinable (that is std::terminate).
    pool.reserve(static_cast<std::size_t>(threads));
    for (int i = 1; i < threads; ++i) pool.emplace_back(worker, i);
  } catch (const std::exception& e) {
    {
      std::lock_guard<std::mutex> lock(gate);
      stop = true;
    }
    gate_opened.notify_all();
    for (auto& t : pool) t.join();
    throw std::runtime_error("cannot start Monte Carlo worker thread " +
                             std::to_string(pool.size() + 2) + " of " + std::to_string(threads) +
                             ": " + e.what() + " (try a smaller --threads)");
  }
  {
    std::lock_guard<std::mutex> lock(gate);
    pool_complete = true;
  }
  gate_opened.notify_all();
  worker(0);
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  throw_if_interrupted();
  d.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  d.kept_computed = d.kept_run >= 0;  // `kept` holds it
  return {std::move(d), std::move(partial)};
}

McData finish_monte_carlo(const Case& c, const McOptions& opt, McPart&& part) {
  const auto t0 = std::chrono::steady_clock::now();
  McData d = std::move(part.data);
  if (!d.kept_computed && d.kept_run >= 0) {
    // The same run as the Monte Carlo computed it (a run depends on (seed, index) only).
    run_alignment(c, opt.seed, static_cast<std::uint64_t>(d.kept_run), d.kept,
                  sampling_of(opt.engine), nullptr);
    d.kept_computed = true;
  }
  finish(d, part.partial);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  d.statistics_s += s;
  d.wall_s += s;
  return d;
}

McData run_monte_carlo(const Case& c, const McOptions& opt) {
  const int blocks = blocks_of(opt.runs);
  int next = 0;
  McPart part = run_monte_carlo_part(
      c, opt, [&next, blocks](int) { return next < blocks ? next++ : -1; }, true);
  return finish_monte_carlo(c, opt, std::move(part));
}

}  // namespace platalign
