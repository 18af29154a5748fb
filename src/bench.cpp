#include "bench.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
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
  std::vector<Summary> ref;
  for (int threads : thread_counts) {
    McOptions opt;
    opt.runs = runs;
    opt.seed = c.monte_carlo.seed;
    opt.threads = threads;
    opt.keep_per_run = false;
    const McData d = run_monte_carlo(c, opt);
    if (ref.empty())
      ref = d.cells;
    else
      b.identical_across_threads = b.identical_across_threads && same_bits(ref, d.cells);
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

ProcessBenchRow bench_process(const std::string& exe, const std::string& label,
                              const std::vector<std::string>& args, long long runs) {
  ProcessBenchRow row;
  row.label = label;
  row.args = args;
  row.runs = runs;
  std::vector<std::string> argv_s = {exe};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("bench: cannot fork: ") + std::strerror(errno));
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    if (null >= 0) {
      ::dup2(null, STDOUT_FILENO);
      ::dup2(null, STDERR_FILENO);
    }
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  int status = 0;
  struct rusage ru {};
  while (::wait4(pid, &status, 0, &ru) < 0)
    if (errno != EINTR)
      throw std::runtime_error(std::string("bench: wait4: ") + std::strerror(errno));
  row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  row.peak_rss_mb = static_cast<double>(ru.ru_maxrss) / 1024.0;  // KiB on Linux
  row.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return row;
}

nlohmann::json ProcessBenchRow::to_json() const {
  return {{"label", label},
          {"args", args},
          {"runs", runs},
          {"wall_s", wall_s},
          {"runs_per_s", wall_s > 0 ? static_cast<double>(runs) / wall_s : 0.0},
          {"peak_rss_mb", peak_rss_mb},
          {"exit_status", exit_status}};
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
