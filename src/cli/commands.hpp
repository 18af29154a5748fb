#pragma once
/// \file commands.hpp
/// The subcommands of the `platalign` executable. Exit codes (README "Exit codes"):
/// 0 ok, 1 a verdict failed (`check`), 2 bad input, 3 internal error, 128 + signal when
/// interrupted by SIGINT (130) or SIGTERM (143).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace platalign::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitVerdictFailed = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitInternal = 3;

/// The one root of every default output folder, relative to the working directory:
/// `run` -> platalign-out/<case name>, `run-one` -> platalign-out/<case>-run<index>,
/// `budget` -> platalign-out/<case>-budget, `compare` -> platalign-out/compare. The committed
/// validation record in reports/ is written only when --out names it.
inline constexpr const char* kDefaultOutputRoot = "platalign-out";

/// The command line as given (for the VALIDATION_RECORD a --record writes); main()
/// calls it first.
void set_command_line(int argc, const char* const* argv);

/// --force / --record of a command that publishes a folder (io/publish.hpp): write into a
/// committed validation record (a folder holding VALIDATION_RECORD) / stamp the folder
/// as one.
struct RecordFlags {
  bool force = false;
  bool record = false;
};

struct RunArgs {
  std::string case_file;
  std::optional<int> runs;            ///< empty: the case's monte_carlo.runs
  std::optional<int> threads;         ///< empty or 0: all cores
  std::optional<std::uint64_t> seed;  ///< empty: the case's monte_carlo.seed
  std::string out_dir;                ///< default platalign-out/<case name>
  bool quiet = false;
  bool html = true;              ///< also write index.html / report.md / plots
  bool strict = false;           ///< exit 1 if a claim fails
  std::string per_run = "auto";  ///< keep per-run finals: auto (<= kPerRunAutoLimit runs), yes, no
  RecordFlags record;
  std::string method = "montecarlo";  ///< "montecarlo" or "covariance"
  std::string engine = "streamed";    ///< "streamed" or "reference" (McEngine)
  std::optional<std::string> shard;   ///< "I/N": write shard I of N to --out (shard.hpp)
};
int cmd_run(const RunArgs& a);

struct MergeArgs {
  std::vector<std::string> parts;  ///< the shard files of `run --shard I/N --out PART`
  std::optional<int> threads;      ///< for the summaries and the kept run; 0: all cores
  std::string out_dir;             ///< default platalign-out/<case name>
  bool quiet = false;
  bool html = true;
  bool strict = false;
  RecordFlags record;
};
/// `merge PART...`: the report of the unsharded `run`, bit for bit, from its N shards.
int cmd_merge(const MergeArgs& a);

struct RunOneArgs {
  std::string case_file;
  std::optional<std::uint64_t> seed;       ///< empty: the case's monte_carlo.seed
  std::optional<std::uint64_t> run_index;  ///< empty: 0
  std::string out_dir;                     ///< default platalign-out/<case>-run<index>
  bool force = false;                      ///< write into a validation record
};
int cmd_run_one(const RunOneArgs& a);

struct AlignArgs {
  std::string recording;  ///< CSV or JSON (recording.hpp)
  std::string case_file;  ///< the site, timing, coarse solver and filter tuning
  std::string out_dir;    ///< default platalign-out/<case>-align
  bool force = false;     ///< write into a validation record
  bool quiet = false;
};
/// `align RECORDING --case CASE`: coarse + fine on recorded data: DIR/run.json, history.csv.
int cmd_align(const AlignArgs& a);

int cmd_check(const std::string& report_file);

struct ReportArgs {
  std::string dir;      ///< holds report.json
  bool plots = true;    ///< false: --no-plots
  bool strict = false;  ///< exit 1 if a claim fails
  RecordFlags record;
};
/// DIR/index.html, DIR/report.md, DIR/plots/*.svg from DIR/report.json.
int cmd_report(const ReportArgs& a);

struct CompareArgs {
  std::vector<std::string> reports;  ///< report.json files or directories
  std::string out_dir;               ///< default platalign-out/compare
  bool plots = true;
  bool strict = false;
  RecordFlags record;
};
/// OUT/compare.html, OUT/compare.md, OUT/plots/compare_fine_envelopes.svg.
int cmd_compare(const CompareArgs& a);

struct BenchArgs {
  std::string case_file;
  std::optional<int> runs;   ///< empty: 1000
  std::string out_file;      ///< optional JSON with the measured figures
  bool force = false;        ///< write it into a validation record
  std::vector<int> scaling;  ///< run counts of `run` measured as child processes
  int sweep_points = 0;      ///< > 0: also time a sweep of that many points x runs
  int pairs = 3;             ///< reference + streamed measurements back to back
  int report_runs = 16;      ///< > 0: time a report's fixed cost on a run of this many runs
  std::string versus_exe;    ///< non-empty: a stored build's platalign, timed beside this one
};
int cmd_bench_truth(const std::string& case_file);
int cmd_bench(const BenchArgs& a);

struct ExportArgs {
  std::string case_file;
  std::optional<std::uint64_t> seed;       ///< empty: the case's monte_carlo.seed
  std::optional<std::uint64_t> run_index;  ///< empty: 0
  std::string out_file;
  bool force = false;  ///< write it into a validation record
};
int cmd_export_trace(const ExportArgs& a);

struct BudgetArgs {
  std::string case_file;
  std::optional<int> runs;            ///< empty: the case's monte_carlo.runs
  std::optional<int> threads;         ///< empty or 0: all cores
  std::optional<std::uint64_t> seed;  ///< empty: the case's monte_carlo.seed
  std::string out_dir;                ///< default platalign-out/<case name>-budget
  bool quiet = false;
  bool html = true;               ///< also write index.html / budget.md / plots
  std::vector<std::string> keep;  ///< --keep ID: sources kept on in every run
  RecordFlags record;
};
/// `budget CASE`: the Monte Carlo error budget (budget.hpp): DIR/budget.json, budget.csv,
/// index.html, budget.md, plots/.
int cmd_budget(const BudgetArgs& a);

struct ObservabilityArgs {
  std::vector<std::string> case_files;  ///< one section (and plot) per case: per schedule
  std::string out_dir;                  ///< default platalign-out/<first case name>-observability
  bool quiet = false;
  bool html = true;  ///< also write index.html / observability.md / plots
  RecordFlags record;
};
/// `observability CASE...` (observability.hpp): DIR/observability.json, observability.csv,
/// index.html, observability.md, plots/.
int cmd_observability(const ObservabilityArgs& a);

struct DesignArgs {
  std::string case_file;
  double max_rate_deg_per_s = 0.0;    ///< the platform's rate limit (required)
  std::optional<int> runs;            ///< confirmation runs; empty: the case's monte_carlo.runs
  std::optional<int> threads;         ///< empty or 0: all cores
  std::optional<std::uint64_t> seed;  ///< empty: the case's monte_carlo.seed
  std::string out_dir;                ///< default platalign-out/<case name>-design
  bool quiet = false;
  bool html = true;
  RecordFlags record;
};
/// `design CASE --max-rate-deg-per-s R` (design.hpp): DIR/design.json, designed_case.json,
/// index.html, design.md, plots/.
int cmd_design(const DesignArgs& a);

struct SchemaArgs {
  bool json_schema = false;  ///< print docs/case.schema.json
  bool markdown = false;     ///< print docs/case-reference.md
};
/// Every case key (type, unit, range, default, meaning) on stdout (case_reference.hpp).
int cmd_schema(const SchemaArgs& a);

struct SweepArgs {
  std::string study_file;
  std::optional<int> runs;            ///< empty: the study's runs
  std::optional<int> jobs;            ///< empty or 0: min(points, threads)
  std::optional<int> threads;         ///< empty or 0: all cores
  std::string method = "montecarlo";  ///< montecarlo (monte_carlo) or covariance (sweep.hpp)
  std::string out_dir;                ///< default platalign-out/<study name>
  bool quiet = false;
  bool html = true;     ///< also write index.html / study.md / plots
  bool strict = false;  ///< exit 1 if a claim fails at any point
  RecordFlags record;
  std::optional<std::string> shard;  ///< "I/N": shard I of N of the work items to --out
};
/// `sweep STUDY`: every point of the study (study.hpp) evaluated, OUT/study.json,
/// OUT/study.csv, OUT/index.html, OUT/study.md, OUT/plots/ published as one unit.
int cmd_sweep(const SweepArgs& a);

/// `expand CASE`: the merged case document on stdout (JSON), the resolved filter tuning
/// and its warnings on stderr. Bad input: exit 2.
int cmd_expand(const std::string& case_file);

}  // namespace platalign::cli
