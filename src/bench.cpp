#include "bench.hpp"

#include <chrono>
#include <cstring>
#include <thread>

#include "io/files.hpp"
#include "montecarlo.hpp"
#include "version.hpp"

namespace platalign {

std::vector<TruthBenchRow> bench_truth(Case c) {
  const RunDraws d = draw_run(c, c.monte_carlo.seed, 0);
  std::vector<TruthBenchRow> rows;
  Trajectory ref;
  for (auto integ : {TruthIntegrator::kFactored, TruthIntegrator::kDirect}) {
    c.truth.integrator = integ;
    const int reps = integ == TruthIntegrator::kFactored ? 20 : 1;
    Trajectory tr;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < reps; ++i) tr = simulate_truth(c, d);
    TruthBenchRow row;
    row.integrator = integ == TruthIntegrator::kFactored ? "factored" : "direct";
    row.wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
    row.cvode = tr.truth.cvode;
    if (integ == TruthIntegrator::kFactored) {
      ref = tr;
    } else {
      for (std::size_t k = 0; k < tr.truth.C_p_n.size(); ++k)
        row.max_diff_rad = std::max(row.max_diff_rad,
                                    attitude_error_n(tr.truth.C_p_n[k], ref.truth.C_p_n[k]).norm());
    }
    rows.push_back(row);
  }
  return rows;
}

McBench bench_monte_carlo(const Case& c, int runs, const std::vector<int>& thread_counts) {
  McBench b;
  b.case_name = c.name;
  b.runs = runs;
  std::vector<double> ref;
  for (int threads : thread_counts) {
    McOptions opt;
    opt.runs = runs;
    opt.seed = c.monte_carlo.seed;
    opt.threads = threads;
    const McData d = run_monte_carlo(c, opt);
    if (ref.empty()) {
      ref = d.fine_final;
    } else {
      b.identical_across_threads =
          b.identical_across_threads && ref.size() == d.fine_final.size() &&
          std::memcmp(ref.data(), d.fine_final.data(), ref.size() * sizeof(double)) == 0;
    }
    McBenchRow row;
    row.threads = d.threads;
    row.wall_s = d.wall_s;
    row.runs_per_s = d.runs / d.wall_s;
    row.speedup = b.rows.empty() ? 1.0 : b.rows.front().wall_s / d.wall_s;
    row.cvode_steps = d.cvode.steps;
    b.rows.push_back(row);
  }
  b.peak_rss_mb = peak_rss_mb();
  return b;
}

nlohmann::json McBench::to_json() const {
  nlohmann::json rs = nlohmann::json::array();
  for (const auto& r : rows)
    rs.push_back({{"threads", r.threads},
                  {"wall_s", r.wall_s},
                  {"runs_per_s", r.runs_per_s},
                  {"speedup", r.speedup}});
  return {{"case", case_name},
          {"runs", runs},
          {"tool_version", kVersion},
          {"rows", rs},
          {"peak_rss_mb", peak_rss_mb},
          {"identical_across_threads", identical_across_threads},
          {"hardware_threads", std::thread::hardware_concurrency()}};
}

}  // namespace platalign
