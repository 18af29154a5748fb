#include "bench.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string_view>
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

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

McBench bench_monte_carlo(const Case& c, int runs, const std::vector<int>& thread_counts,
                          int pairs) {
  McBench b;
  b.case_name = c.name;
  b.runs = runs;
  b.pairs = pairs;
  const Timeline tl = c.timeline();
  b.torque_periods = tl.periods;
  b.filter_epochs = tl.fine_epochs;
  std::vector<Summary> ref;
  for (int pair = 0; pair < pairs; ++pair)
    for (int threads : thread_counts)
      for (const McEngine engine : {McEngine::kReference, McEngine::kStreamed}) {
        McOptions opt;
        opt.runs = runs;
        opt.seed = c.monte_carlo.seed;
        opt.threads = threads;
        opt.keep_per_run = false;
        opt.engine = engine;
        const McData d = run_monte_carlo(c, opt);
        if (ref.empty()) {
          ref = d.cells;
        } else {
          const bool same = same_bits(ref, d.cells);
          if (engine == McEngine::kReference || threads != thread_counts.front())
            b.identical_across_threads = b.identical_across_threads && same;
          if (engine == McEngine::kStreamed)
            b.identical_across_engines = b.identical_across_engines && same;
        }
        McBenchRow row;
        row.engine = engine_name(engine);
        row.threads = d.threads;
        row.pair = pair;
        row.wall_s = d.wall_s;
        row.runs_per_s = d.runs / d.wall_s;
        for (const McBenchRow& r : b.rows)
          if (r.engine == row.engine && r.pair == pair) {
            row.speedup = r.wall_s / d.wall_s;
            break;
          }
        row.cvode_steps = d.cvode.steps;
        const PhaseTimes& t = d.phase_times;
        const double per_run = 1.0 / std::max(1, d.runs);
        row.ns_per_torque_period =
            1e9 * (t.draw_s + t.truth_s) * per_run / std::max(1, b.torque_periods);
        row.ns_per_filter_epoch =
            1e9 * (t.fine_s + t.scoring_s) * per_run / std::max(1, b.filter_epochs);
        row.coarse_us_per_run = 1e6 * t.coarse_s * per_run;
        row.statistics_us_per_run = 1e6 * d.statistics_s * per_run;
        b.rows.push_back(row);
      }
  // Rows are in the order measured: pair, then thread count, then reference, streamed.
  const std::size_t T = thread_counts.size();
  for (std::size_t ti = 0; ti < T; ++ti) {
    McBenchSummary s;
    s.threads = b.rows[2 * ti].threads;
    std::vector<double> w_ref, w_str, ns_p, ns_e;
    for (int pair = 0; pair < pairs; ++pair) {
      const McBenchRow& r = b.rows[(static_cast<std::size_t>(pair) * T + ti) * 2];
      const McBenchRow& f = b.rows[(static_cast<std::size_t>(pair) * T + ti) * 2 + 1];
      w_ref.push_back(r.wall_s);
      w_str.push_back(f.wall_s);
      ns_p.push_back(f.ns_per_torque_period);
      ns_e.push_back(f.ns_per_filter_epoch);
      s.ratios.push_back(r.wall_s / f.wall_s);
    }
    s.reference_wall_s = median(w_ref);
    s.streamed_wall_s = median(w_str);
    s.ratio_median = median(s.ratios);
    s.ns_per_torque_period = median(ns_p);
    s.ns_per_filter_epoch = median(ns_e);
    b.summary.push_back(s);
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
  // The child is a process of its own, not a rank of an MPI job this one may belong to
  // (`mpirun -np 1 platalign bench`): the launcher's variables are not passed on.
  std::vector<char*> env;
  for (char** e = environ; *e; ++e) {
    const std::string_view v(*e);
    if (!v.starts_with("OMPI_") && !v.starts_with("PMI_") && !v.starts_with("PMIX_"))
      env.push_back(*e);
  }
  env.push_back(nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("bench: cannot fork: ") + std::strerror(errno));
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    if (null >= 0) {
      ::dup2(null, STDOUT_FILENO);
      ::dup2(null, STDERR_FILENO);
    }
    ::execve(exe.c_str(), argv.data(), env.data());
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

void bench_in_turn(std::vector<ProcessSeries>& commands, int pairs) {
  for (int p = 0; p < pairs; ++p)
    for (ProcessSeries& c : commands) {
      const ProcessBenchRow r = bench_process(c.exe, c.label, c.args, c.runs);
      c.wall_s.push_back(r.wall_s);
      c.peak_rss_mb = std::max(c.peak_rss_mb, r.peak_rss_mb);
      if (c.exit_status == 0) c.exit_status = r.exit_status;
      if (c.report_dir.empty() || r.exit_status != 0) continue;
      std::ifstream in(c.report_dir + "/report.json");
      const nlohmann::json rep = nlohmann::json::parse(in, nullptr, false);
      const nlohmann::json::json_pointer key("/performance/wall_s");
      // at() on a checked path: operator[] on a const document with a missing key is UB.
      const nlohmann::json* w =
          !rep.is_discarded() && rep.is_object() && rep.contains(key) ? &rep.at(key) : nullptr;
      if (!w || !w->is_number())
        throw std::runtime_error("bench: " + c.report_dir +
                                 "/report.json has no /performance/wall_s");
      c.mc_wall_s.push_back(w->get<double>());
    }
  for (ProcessSeries& c : commands) {
    c.median_wall_s = median(c.wall_s);
    c.median_mc_wall_s = median(c.mc_wall_s);
  }
}

std::vector<double> pair_ratios(const ProcessSeries& a, const ProcessSeries& b, bool mc) {
  const auto& x = mc ? a.mc_wall_s : a.wall_s;
  const auto& y = mc ? b.mc_wall_s : b.wall_s;
  std::vector<double> r;
  for (std::size_t p = 0; p < std::min(x.size(), y.size()); ++p)
    r.push_back(y[p] > 0 ? x[p] / y[p] : 0.0);
  return r;
}

nlohmann::json ProcessSeries::to_json() const {
  nlohmann::json j = {{"label", label},
                      {"exe", exe},
                      {"args", args},
                      {"runs", runs},
                      {"wall_s", wall_s},
                      {"median_wall_s", median_wall_s},
                      {"peak_rss_mb", peak_rss_mb},
                      {"exit_status", exit_status}};
  if (!report_dir.empty()) {
    j["monte_carlo_wall_s"] = mc_wall_s;
    j["median_monte_carlo_wall_s"] = median_mc_wall_s;
  }
  return j;
}

nlohmann::json McBench::to_json() const {
  nlohmann::json rs = nlohmann::json::array();
  for (const auto& r : rows)
    rs.push_back({{"engine", r.engine},
                  {"threads", r.threads},
                  {"pair", r.pair},
                  {"wall_s", r.wall_s},
                  {"runs_per_s", r.runs_per_s},
                  {"speedup", r.speedup},
                  {"ns_per_torque_period", r.ns_per_torque_period},
                  {"ns_per_filter_epoch", r.ns_per_filter_epoch},
                  {"coarse_us_per_run", r.coarse_us_per_run},
                  {"statistics_us_per_run", r.statistics_us_per_run}});
  nlohmann::json sm = nlohmann::json::array();
  for (const auto& s : summary)
    sm.push_back({{"threads", s.threads},
                  {"streamed_wall_s", s.streamed_wall_s},
                  {"streamed_runs_per_s", s.streamed_wall_s > 0 ? runs / s.streamed_wall_s : 0.0},
                  {"reference_wall_s", s.reference_wall_s},
                  {"reference_over_streamed", s.ratios},
                  {"reference_over_streamed_median", s.ratio_median},
                  {"ns_per_torque_period", s.ns_per_torque_period},
                  {"ns_per_filter_epoch", s.ns_per_filter_epoch}});
  return {{"case", case_name},
          {"runs", runs},
          {"pairs", pairs},
          {"torque_periods_per_run", torque_periods},
          {"filter_epochs_per_run", filter_epochs},
          {"tool_version", kVersion},
          {"rows", rs},
          {"summary", sm},
          {"peak_rss_mb", peak_rss_mb},
          {"identical_across_threads", identical_across_threads},
          {"identical_across_engines", identical_across_engines},
          {"hardware_threads", std::thread::hardware_concurrency()}};
}

}  // namespace platalign
