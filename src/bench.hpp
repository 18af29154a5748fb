#pragma once
/// \file bench.hpp
/// The benchmarks behind `platalign bench` and `bench-truth`: measured figures as data,
/// printed by the CLI and recorded in the report folder.
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "case.hpp"
#include "cvode.hpp"

namespace platalign {

/// One truth integrator on run 0 of a case.
struct TruthBenchRow {
  std::string integrator;  ///< "factored" or "direct"
  double wall_s = 0.0;     ///< per run, s
  CvodeStats cvode;
  double max_diff_rad = 0.0;  ///< direct only: max |factored - direct| over the samples
};
std::vector<TruthBenchRow> bench_truth(Case c);

/// One measurement of the Monte Carlo: an engine at a thread count, in one pair.
struct McBenchRow {
  std::string engine = "streamed";  ///< McEngine: "streamed" or "reference"
  int threads = 1;
  int pair = 0;  ///< rows of one pair are measured back to back (noise shared)
  double wall_s = 0.0;
  double runs_per_s = 0.0;
  double speedup = 1.0;  ///< against the first row of the same engine and pair
  long cvode_steps = 0;
  /// Where the time went, from the run's phase times (CPU time, summed over threads):
  double ns_per_torque_period = 0.0;   ///< draws + truth, per torque period
  double ns_per_filter_epoch = 0.0;    ///< fine filter + its scoring, per filter epoch
  double coarse_us_per_run = 0.0;      ///< coarse alignment and its scoring
  double statistics_us_per_run = 0.0;  ///< rows, blocks, merges and the final summaries
};
/// One thread count over the pairs: medians, and the reference/streamed ratio per pair.
struct McBenchSummary {
  int threads = 1;
  double streamed_wall_s = 0.0;   ///< median over pairs
  double reference_wall_s = 0.0;  ///< median over pairs
  std::vector<double> ratios;     ///< reference / streamed, per pair
  double ratio_median = 0.0;
  double ns_per_torque_period = 0.0;  ///< streamed, median
  double ns_per_filter_epoch = 0.0;   ///< streamed, median
};
struct McBench {
  std::string case_name;
  int runs = 0;
  int pairs = 0;
  int torque_periods = 0;  ///< per run
  int filter_epochs = 0;   ///< per run
  std::vector<McBenchRow> rows;
  std::vector<McBenchSummary> summary;
  /// Every run's final fine values are the same bits at every thread count and with both
  /// engines (NaN-aware: compared as bits, so a failed run's NaN equals itself).
  bool identical_across_threads = true;
  bool identical_across_engines = true;
  double peak_rss_mb = 0.0;
  nlohmann::json to_json() const;
};
/// The Monte Carlo of `runs` runs of the case on each of `thread_counts`, with the
/// reference engine and the streamed one back to back, `pairs` times.
McBench bench_monte_carlo(const Case& c, int runs, const std::vector<int>& thread_counts,
                          int pairs = 1);

/// One command of the scaling benchmark, run as a child process: its wall time and its
/// peak resident memory as the kernel counts it (wait4 ru_maxrss), so every row has its
/// own peak.
struct ProcessBenchRow {
  std::string label;              ///< e.g. "run 1000000"
  std::vector<std::string> args;  ///< the platalign arguments
  long long runs = 0;             ///< Monte Carlo runs in all (points x runs for a sweep)
  double wall_s = 0.0;
  double peak_rss_mb = 0.0;
  int exit_status = -1;  ///< the child's exit status (128 + signal when killed)
  nlohmann::json to_json() const;
};
/// Run `exe args...` (stdout and stderr to /dev/null) and measure it. Throws
/// std::runtime_error when the child cannot be started.
ProcessBenchRow bench_process(const std::string& exe, const std::string& label,
                              const std::vector<std::string>& args, long long runs);

/// One command timed as a child process several times, in turn with others (the noise of
/// the machine is shared: compare them pair by pair).
struct ProcessSeries {
  std::string key;    ///< as recorded, e.g. "run_with_pages"
  std::string label;  ///< as printed
  std::string exe;
  std::vector<std::string> args;
  long long runs = 0;
  std::vector<double> wall_s;  ///< one per pair
  double median_wall_s = 0.0;
  /// Non-empty: the command writes REPORT_DIR/report.json, whose /performance/wall_s (the
  /// Monte Carlo's own wall time, in the child) is read after each pair into mc_wall_s.
  std::string report_dir;
  std::vector<double> mc_wall_s;
  double median_mc_wall_s = 0.0;
  double peak_rss_mb = 0.0;  ///< the largest over the pairs
  int exit_status = 0;       ///< the first non-zero one, else 0
  static ProcessSeries of(std::string key, std::string label, std::string exe,
                          std::vector<std::string> args, long long runs) {
    ProcessSeries s;
    s.key = std::move(key);
    s.label = std::move(label);
    s.exe = std::move(exe);
    s.args = std::move(args);
    s.runs = runs;
    return s;
  }
  nlohmann::json to_json() const;
};
/// Run the commands one after another, `pairs` times over (A B C A B C ...).
void bench_in_turn(std::vector<ProcessSeries>& commands, int pairs);
/// Per-pair ratios a.wall_s[p] / b.wall_s[p] (mc: of mc_wall_s).
std::vector<double> pair_ratios(const ProcessSeries& a, const ProcessSeries& b, bool mc = false);
double median(std::vector<double> v);

}  // namespace platalign
