#include "montecarlo.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <thread>

namespace platalign {

int McData::failed() const {
  int f = 0;
  for (auto o : ok) f += o ? 0 : 1;
  return f;
}

namespace {

void store(McData& d, const RunResult& r, int run) {
  const float nan = std::nanf("");
  const std::size_t E = d.fine_epochs, J = d.coarse_epochs;
  float* fs = &d.fine_series[static_cast<std::size_t>(run) * E * McData::kSeriesWidth];
  float* cs = &d.coarse_series[static_cast<std::size_t>(run) * J * 3];
  d.ok[run] = r.ok ? 1 : 0;
  d.failure[run] = r.failure;
  for (std::size_t j = 0; j < J; ++j)
    for (int k = 0; k < 3; ++k)
      cs[j * 3 + k] = j < r.coarse_history_abg.size() ? static_cast<float>(r.coarse_history_abg[j](k)) : nan;
  if (!r.ok) {
    std::fill(fs, fs + E * McData::kSeriesWidth, nan);
    const Vec3 vnan = Vec3::Constant(std::nan(""));
    d.coarse_abg[run] = d.fine_abg[run] = d.fine_abg_sigma[run] = d.drift_error[run] =
        d.bias_error[run] = d.drift_sigma[run] = d.bias_sigma[run] = vnan;
    d.fine_nees[run] = std::nan("");
    for (int s = 0; s < 3; ++s) d.coarse_abg_by_solver[s][run] = vnan;
    return;
  }
  d.coarse_abg[run] = r.coarse_abg;
  for (int s = 0; s < 3; ++s) d.coarse_abg_by_solver[s][run] = r.coarse_abg_by_solver[s];
  for (std::size_t e = 0; e < E; ++e) {
    const FineEpoch& ep = r.fine.epochs[e];
    float* s = fs + e * McData::kSeriesWidth;
    for (int k = 0; k < 3; ++k) {
      s[McData::kAbg + k] = static_cast<float>(ep.abg(k));
      s[McData::kAbgSigma + k] = static_cast<float>(ep.abg_sigma(k));
      s[McData::kDriftErr + k] = static_cast<float>(ep.drift_error(k));
      s[McData::kBiasErr + k] = static_cast<float>(ep.bias_error(k));
      s[McData::kDriftSigma + k] = static_cast<float>(ep.sigma(kDrift + k));
      s[McData::kBiasSigma + k] = static_cast<float>(ep.sigma(kAccBias + k));
    }
    s[McData::kNees] = static_cast<float>(ep.nees);
  }
  const FineEpoch& last = r.fine.epochs.back();
  d.fine_abg[run] = last.abg;
  d.fine_abg_sigma[run] = last.abg_sigma;
  d.drift_error[run] = last.drift_error;
  d.bias_error[run] = last.bias_error;
  d.drift_sigma[run] = last.sigma.segment<3>(kDrift);
  d.bias_sigma[run] = last.sigma.segment<3>(kAccBias);
  d.fine_nees[run] = last.nees;
}

}  // namespace

McData run_monte_carlo(const Case& c, const McOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  McData d;
  d.runs = opt.runs;
  d.fine_epochs = c.filter_epochs();
  for (int j = 1; j <= d.fine_epochs; ++j)
    d.fine_t_s.push_back(c.timing.coarse_duration_s + j * c.timing.filter_period_s);
  const int hstep = static_cast<int>(std::lround(c.coarse.history_step_s / c.timing.torque_period_s));
  for (int k = hstep; k <= c.coarse_periods(); k += hstep) d.coarse_t_s.push_back(k * c.timing.torque_period_s);
  d.coarse_epochs = static_cast<int>(d.coarse_t_s.size());
  const std::size_t R = opt.runs;
  d.ok.assign(R, 0);
  d.failure.assign(R, "");
  for (auto* v : {&d.coarse_abg, &d.fine_abg, &d.fine_abg_sigma, &d.drift_error, &d.bias_error,
                  &d.drift_sigma, &d.bias_sigma})
    v->assign(R, Vec3::Zero());
  d.fine_nees.assign(R, 0.0);
  for (auto& v : d.coarse_abg_by_solver) v.assign(R, Vec3::Zero());
  d.fine_series.assign(R * d.fine_epochs * McData::kSeriesWidth, 0.0f);
  d.coarse_series.assign(R * d.coarse_epochs * 3, 0.0f);

  int threads = opt.threads > 0 ? opt.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::max(1, std::min(threads, opt.runs));
  d.threads = threads;
  std::atomic<int> next{0};
  std::atomic<int> done{0};
  std::mutex merge;
  std::vector<CvodeStats> cvode_per_run(R);
  auto worker = [&]() {
    RunResult r;  // this thread's workspace: its buffers are reused run after run
    for (;;) {
      const int run = next.fetch_add(1);
      if (run >= opt.runs) return;
      try {
        run_alignment(c, opt.seed, static_cast<std::uint64_t>(run), r);
      } catch (const std::exception& e) {
        // Anything else escaping a run is recorded, never crashes the batch.
        r.ok = false;
        r.failure = std::string("internal error: ") + e.what();
      }
      cvode_per_run[run] = r.truth.cvode;
      store(d, r, run);
      if (run == opt.keep_run) {
        std::lock_guard<std::mutex> lock(merge);
        d.kept = r;
      }
      const int n = ++done;
      if (opt.progress && (n % 10 == 0 || n == opt.runs)) {
        std::lock_guard<std::mutex> lock(merge);
        std::fprintf(stderr, "\r  %d/%d runs (%3.0f%%)", n, opt.runs, 100.0 * n / opt.runs);
        if (n == opt.runs) std::fprintf(stderr, "\n");
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  for (const auto& s : cvode_per_run) d.cvode += s;  // in run order
  d.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return d;
}

}  // namespace platalign
