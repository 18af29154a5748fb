#include "montecarlo.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "io/publish.hpp"  // interrupt_signal

namespace platalign {

int McData::failed() const {
  int f = 0;
  for (auto o : ok) f += o ? 0 : 1;
  return f;
}

void FineSeries::fill(const FineEpochScore& s, double* row) {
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
}

namespace {

void store(McData& d, const RunResult& r, int run) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  constexpr int W = FineSeries::kWidth;
  const std::size_t E = d.fine_epochs, J = d.coarse_epochs;
  float* fs = &d.fine_series[static_cast<std::size_t>(run) * E * W];
  float* cs = &d.coarse_series[static_cast<std::size_t>(run) * J * 3];
  double* last = &d.fine_final[static_cast<std::size_t>(run) * W];
  d.ok[run] = r.ok ? 1 : 0;
  d.failure[run] = r.failure;
  const auto& hist = r.score.coarse_history_abg;
  for (std::size_t j = 0; j < J; ++j)
    for (int k = 0; k < 3; ++k)
      cs[j * 3 + k] = j < hist.size() ? static_cast<float>(hist[j](k)) : NAN;
  if (!r.ok) {
    std::fill(fs, fs + E * W, NAN);
    std::fill(last, last + W, nan);
    d.coarse_abg[run] = Vec3::Constant(nan);
    for (auto& s : d.coarse_abg_by_solver) s[run] = Vec3::Constant(nan);
    return;
  }
  d.coarse_abg[run] = r.score.coarse_abg;
  for (std::size_t s = 0; s < d.coarse_abg_by_solver.size(); ++s)
    d.coarse_abg_by_solver[s][run] = r.score.coarse_abg_by_solver[s];
  double row[W];
  for (std::size_t e = 0; e < E; ++e) {
    FineSeries::fill(r.score.fine[e], row);
    for (int k = 0; k < W; ++k) fs[e * W + k] = static_cast<float>(row[k]);
  }
  FineSeries::fill(r.score.fine.back(), last);
}

}  // namespace

McData run_monte_carlo(const Case& c, const McOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const Timeline tl = c.timeline();
  McData d;
  d.runs = opt.runs;
  d.fine_t_s = tl.fine_epoch_times();
  d.coarse_t_s = tl.coarse_history_times();
  d.fine_epochs = static_cast<int>(d.fine_t_s.size());
  d.coarse_epochs = static_cast<int>(d.coarse_t_s.size());
  const std::size_t R = opt.runs;
  d.ok.assign(R, 0);
  d.failure.assign(R, "");
  d.coarse_abg.assign(R, Vec3::Zero());
  d.coarse_abg_by_solver.assign(coarse_solvers().size(), std::vector<Vec3>(R, Vec3::Zero()));
  d.fine_final.assign(R * FineSeries::kWidth, 0.0);
  d.fine_series.assign(R * d.fine_epochs * FineSeries::kWidth, 0.0f);
  d.coarse_series.assign(R * d.coarse_epochs * 3, 0.0f);

  if (opt.threads < 0 || opt.threads > kMaxMonteCarloThreads)
    throw std::invalid_argument("Monte Carlo threads must be in [0, " +
                                std::to_string(kMaxMonteCarloThreads) + "], got " +
                                std::to_string(opt.threads));
  int threads =
      opt.threads > 0 ? opt.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::max(1, std::min(threads, opt.runs));
  d.threads = threads;
  std::atomic<int> next{0};
  int done = 0;  // runs finished, guarded by merge
  std::mutex merge;
  std::vector<CvodeStats> cvode_per_run(R);
  std::atomic<bool> stop{false};  // a thread could not start, a worker failed, or a signal
  std::exception_ptr failure;     // the first exception of a worker, rethrown after join
  auto work = [&]() {
    RunResult r;  // this thread's workspace: its buffers are reused run after run
    for (;;) {
      if (stop.load() || interrupt_signal() != 0) return;
      const int run = next.fetch_add(1);
      if (run >= opt.runs) return;
      try {
        run_alignment(c, opt.seed, static_cast<std::uint64_t>(run), r);
      } catch (const std::exception& e) {
        // Anything else escaping a run is recorded, never crashes the batch.
        r.ok = false;
        r.failure = std::string("internal error: ") + e.what();
      }
      cvode_per_run[run] = r.sim.truth.cvode;
      store(d, r, run);
      if (r.ok) {
        // The lowest successful index wins, whichever thread finishes first; runs are
        // handed out in order, so this copies a handful of runs at most.
        std::lock_guard<std::mutex> lock(merge);
        if (d.kept_run < 0 || run < d.kept_run) {
          d.kept = r;
          d.kept_run = run;
        }
      }
      if (opt.progress) {  // counted under the lock: the calls see 1, 2, ... in order
        std::lock_guard<std::mutex> lock(merge);
        opt.progress(++done);
      }
    }
  };
  auto worker = [&]() {
    try {
      work();
    } catch (...) {  // never std::terminate: the first one is rethrown after the join
      std::lock_guard<std::mutex> lock(merge);
      if (!failure) failure = std::current_exception();
      stop = true;
    }
  };
  std::vector<std::thread> pool;
  try {
    for (int i = 1; i < threads; ++i) pool.emplace_back(worker);
  } catch (const std::system_error& e) {
    stop = true;
    for (auto& t : pool) t.join();
    throw std::runtime_error("cannot start Monte Carlo worker thread " +
                             std::to_string(pool.size() + 2) + " of " + std::to_string(threads) +
                             ": " + e.what() + " (try a smaller --threads)");
  }
  worker();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  throw_if_interrupted();
  for (const auto& s : cvode_per_run) d.cvode += s;  // in run order
  d.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return d;
}

}  // namespace platalign
