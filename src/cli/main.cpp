/// \file main.cpp
/// The thin `platalign` executable: argument parsing (CLI11) and exit codes only.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "case.hpp"
#include "commands.hpp"
#include "cvode.hpp"
#include "distributed.hpp"
#include "flags.hpp"
#include "io/publish.hpp"
#include "montecarlo.hpp"
#include "report/html_report.hpp"
#include "report/plots.hpp"
#include "version.hpp"

namespace {

using namespace platalign::cli;
using platalign::kMaxMonteCarloRuns;
using platalign::kMinMonteCarloRuns;

/// Seeds and run indices: the full range of the case file's /monte_carlo/seed.
constexpr std::uint64_t kMaxSeed = std::numeric_limits<std::uint64_t>::max();

/// --force: write into a committed validation record (a folder holding VALIDATION_RECORD).
void add_force_flag(CLI::App* sub, bool& force, const char* what) {
  sub->add_flag("--force", force,
                std::string("write ") + what +
                    " even into a folder holding VALIDATION_RECORD (a committed validation "
                    "record) [default: refuse, exit 2, nothing written]");
}

/// --force and --record of a command that publishes a folder.
void add_record_flags(CLI::App* sub, RecordFlags& f) {
  add_force_flag(sub, f.force, "the outputs");
  sub->add_flag("--record", f.record,
                "stamp the folder as a committed validation record: also write "
                "VALIDATION_RECORD (this version and command line); writing into it again "
                "needs --force [default: off]");
}

/// One subcommand: its CLI11 declaration and what runs it once parsed. Its arguments
/// live in a shared_ptr owned by the action, so each declaration is one function.
struct Command {
  CLI::App* sub;
  std::function<int()> run;
};

/// `run`: the Monte Carlo of a case and its reports.
Command add_run(CLI::App& app) {
  auto run = std::make_shared<RunArgs>();
  auto* sub = app.add_subcommand("run",
                                 "Monte Carlo of a case: statistics, verdicts, DIR/report.json, "
                                 "then the HTML/Markdown report");
  sub->add_option("case", run->case_file, "case file (cases/*.json)")
      ->required()
      ->check(CLI::ExistingFile);
  add_integer_flag(sub, "--runs", run->runs, kMinMonteCarloRuns, kMaxMonteCarloRuns,
                   "number of Monte Carlo runs [default: the case's monte_carlo.runs], in");
  add_integer_flag(sub, "--threads", run->threads, 0, platalign::kMaxMonteCarloThreads,
                   "worker threads, 0 = all cores [default: 0], in");
  add_integer_flag(sub, "--seed", run->seed, 0, kMaxSeed,
                   "Monte Carlo seed [default: the case's monte_carlo.seed], in");
  sub->add_option("--out", run->out_dir,
                  "output directory [default: platalign-out/<case name>, in the working "
                  "directory]")
      ->type_name("DIR");
  sub->add_flag("--quiet", run->quiet,
                "no progress (runs done, runs/s, ETA on stderr) or summary [default: off]");
  sub->add_flag_callback(
      "--no-html", [run] { run->html = false; },
      "write only report.json, not index.html, report.md and plots/ [default: write them]");
  sub->add_flag("--strict", run->strict,
                "exit 1 if any claim fails [default: exit 0 once written]");
  sub->add_option("--per-run", run->per_run,
                  "keep every run's final errors (report /per_run, the histograms): auto = up "
                  "to " +
                      std::to_string(platalign::kPerRunAutoLimit) + " runs [default: auto]")
      ->check(CLI::IsMember({"auto", "yes", "no"}));
  sub->add_option("--method", run->method,
                  "montecarlo: the Monte Carlo, with the linear covariance analysis beside it; "
                  "covariance: the linear covariance analysis alone, report.json only "
                  "[default: montecarlo]")
      ->check(CLI::IsMember({"montecarlo", "covariance"}));
  sub->add_option("--engine", run->engine,
                  "Monte Carlo engine: streamed forms only the samples the alignment reads; "
                  "reference forms every sample (the check of the streamed one; same "
                  "statistics) [default: streamed]")
      ->check(CLI::IsMember({"streamed", "reference"}));
  sub->add_option("--shard", run->shard,
                  "compute only shard I of N (0 <= I < N: the contiguous I-th N-th of the "
                  "run blocks) and write its partial statistics to the file --out names; "
                  "`merge` makes the report of all N (docs/distributed.md) [default: all]")
      ->type_name("I/N");
  add_record_flags(sub, run->record);

  return {sub, [=] { return cmd_run(*run); }};
}

/// `merge`: the report of a sharded run.
Command add_merge(CLI::App& app) {
  auto m = std::make_shared<MergeArgs>();
  auto* sub = app.add_subcommand(
      "merge",
      "the report of a Monte Carlo run as shards (`run CASE --shard I/N --out PART`): the same\n"
      "DIR/report.json and pages as the unsharded `run`, bit for bit");
  sub->add_option("parts", m->parts, "the N shard files, in any order")
      ->required()
      ->check(CLI::ExistingFile);
  add_integer_flag(sub, "--threads", m->threads, 0, platalign::kMaxMonteCarloThreads,
                   "threads for the summaries, 0 = all cores [default: 0], in");
  sub->add_option("--out", m->out_dir,
                  "output directory [default: platalign-out/<case name>, in the working "
                  "directory]")
      ->type_name("DIR");
  sub->add_flag("--quiet", m->quiet, "no summary [default: off]");
  sub->add_flag_callback(
      "--no-html", [m] { m->html = false; },
      "write only report.json, not index.html, report.md and plots/ [default: write them]");
  sub->add_flag("--strict", m->strict, "exit 1 if any claim fails [default: exit 0 once written]");
  add_record_flags(sub, m->record);

  return {sub, [=] { return cmd_merge(*m); }};
}

/// `run-one`: one alignment run.
Command add_run_one(CLI::App& app) {
  auto one = std::make_shared<RunOneArgs>();
  auto* sub = app.add_subcommand(
      "run-one", "one alignment run: DIR/run.json and DIR/history.csv (Figs 3-8 data)");
  sub->add_option("case", one->case_file, "case file")->required()->check(CLI::ExistingFile);
  add_integer_flag(sub, "--seed", one->seed, 0, kMaxSeed,
                   "seed [default: the case's monte_carlo.seed], in");
  add_integer_flag(sub, "--run", one->run_index, 0, kMaxSeed,
                   "run index within the seed's Monte Carlo [default: 0], in");
  sub->add_option("--out", one->out_dir,
                  "output directory [default: platalign-out/<case name>-run<index>, in the "
                  "working directory]")
      ->type_name("DIR");
  add_force_flag(sub, one->force, "run.json and history.csv");

  return {sub, [=] { return cmd_run_one(*one); }};
}

/// `report`: the human-readable pages of a report.json.
Command add_report(CLI::App& app) {
  auto rep = std::make_shared<ReportArgs>();
  auto* sub = app.add_subcommand(
      "report",
      "human-readable report of DIR/report.json: DIR/index.html (self-contained, inline SVG),\n"
      "DIR/report.md and DIR/plots/*.svg (gnuplot)");
  // Not CLI::ExistingDirectory: a missing directory is reported as bad input naming the
  // report.json it looked for (exit 2), like every other bad report.
  sub->add_option("dir", rep->dir, "directory holding report.json (as written by `run --out DIR`)")
      ->required()
      ->type_name("DIR");
  sub->add_flag_callback(
      "--no-plots", [rep] { rep->plots = false; },
      "skip gnuplot; the pages say the plots were not generated [default: plot]");
  sub->add_flag("--strict", rep->strict,
                "exit 1 if any claim fails [default: exit 0 once written]");
  add_record_flags(sub, rep->record);

  return {sub, [=] { return cmd_report(*rep); }};
}

/// `compare`: several reports side by side.
Command add_compare(CLI::App& app) {
  auto cmp = std::make_shared<CompareArgs>();
  auto* sub = app.add_subcommand(
      "compare",
      "several cases side by side: OUT/compare.html, OUT/compare.md and\n"
      "OUT/plots/compare_fine_envelopes.svg (fine azimuth and level 3-sigma vs time)");
  sub->add_option("reports", cmp->reports,
                  "report.json files, or directories holding one (one or more)")
      ->required()
      ->type_name("REPORT");
  sub->add_option("--out", cmp->out_dir,
                  "output directory [default: platalign-out/compare, in the working directory]")
      ->type_name("OUT");
  sub->add_flag_callback(
      "--no-plots", [cmp] { cmp->plots = false; }, "skip gnuplot [default: plot]");
  sub->add_flag("--strict", cmp->strict,
                "exit 1 if any claim of any case fails [default: exit 0 once written]");
  add_record_flags(sub, cmp->record);

  return {sub, [=] { return cmd_compare(*cmp); }};
}

/// `bench`: the Monte Carlo benchmark.
Command add_bench(CLI::App& app) {
  auto bench = std::make_shared<BenchArgs>();
  auto* sub =
      app.add_subcommand("bench",
                         "Monte Carlo wall time, runs/s, 1 vs 2 threads, reference vs streamed "
                         "engine, ns per torque period and filter epoch, peak RSS");
  sub->add_option("case", bench->case_file, "case file")->required()->check(CLI::ExistingFile);
  add_integer_flag(sub, "--runs", bench->runs, kMinMonteCarloRuns, kMaxMonteCarloRuns,
                   "number of runs [default: 1000], in");
  sub->add_option("--pairs", bench->pairs,
                  "measure the reference and the streamed engine back to back this many times "
                  "at each thread count; the ratio is taken per pair [default: 3]")
      ->check(CLI::Range(1, 100));
  sub->add_option("--out", bench->out_file,
                  "also write the figures to this JSON file [default: none]");
  sub->add_option("--scaling", bench->scaling,
                  "also time `run CASE --runs N --no-html --per-run no` as a child process for "
                  "each N (wall time, its own peak RSS), e.g. 10000,100000,1000000 [default: none]")
      ->delimiter(',')
      ->check(CLI::Range(platalign::kMinMonteCarloRuns, platalign::kMaxMonteCarloRuns));
  sub->add_option("--sweep-points", bench->sweep_points,
                  "also time `sweep` of a study of this many points (the case over latitudes "
                  "0 ... 80 deg N) x --runs runs as a child process [default: none]")
      ->check(CLI::Range(2, 1000));
  sub->add_option("--report-runs", bench->report_runs,
                  "time the fixed cost of a report on a Monte Carlo of this many runs, as child "
                  "processes --pairs times: `run` without its pages, `run` with them, `report` "
                  "(the pages alone); 0: skip [default: 16]")
      ->check(CLI::Range(0, 100000));
  sub->add_option("--versus", bench->versus_exe,
                  "a stored build's platalign executable: `run CASE --runs N --threads T "
                  "--no-html --per-run no` of it and of this build in turn, --pairs times at 1 "
                  "and 2 threads; the ratio per pair of the whole process and of the Monte "
                  "Carlo's own wall time (its report's /performance/wall_s) [default: none]")
      ->check(CLI::ExistingFile);
  add_force_flag(sub, bench->force, "the JSON file");

  return {sub, [=] { return cmd_bench(*bench); }};
}

/// `budget`: the Monte Carlo error budget of a case.
Command add_budget(CLI::App& app) {
  auto b = std::make_shared<BudgetArgs>();
  auto* sub = app.add_subcommand(
      "budget",
      "Monte Carlo error budget of a case: every enabled error source alone and all but it,\n"
      "per axis and phase at the claim times, with the root-sum-square check:\n"
      "DIR/budget.json, DIR/budget.csv, DIR/index.html, DIR/budget.md, DIR/plots/");
  sub->add_option("case", b->case_file, "case file (cases/*.json)")
      ->required()
      ->check(CLI::ExistingFile);
  add_integer_flag(sub, "--runs", b->runs, kMinMonteCarloRuns, kMaxMonteCarloRuns,
                   "runs of every Monte Carlo of the budget [default: the case's "
                   "monte_carlo.runs], in");
  add_integer_flag(sub, "--threads", b->threads, 0, platalign::kMaxMonteCarloThreads,
                   "worker threads, 0 = all cores [default: 0], in");
  add_integer_flag(sub, "--seed", b->seed, 0, kMaxSeed,
                   "seed of every Monte Carlo of the budget [default: the case's "
                   "monte_carlo.seed], in");
  sub->add_option("--out", b->out_dir,
                  "output directory [default: platalign-out/<case name>-budget, in the working "
                  "directory]")
      ->type_name("DIR");
  sub->add_option("--keep", b->keep,
                  "an error source (id, e.g. initial_attitude) kept on in every run: a condition "
                  "of the budget, not budgeted; repeatable [default: every enabled source is "
                  "budgeted]")
      ->type_name("ID")
      ->allow_extra_args(false);
  sub->add_flag("--quiet", b->quiet, "no progress or summary [default: off]");
  sub->add_flag_callback(
      "--no-html", [b] { b->html = false; },
      "write only budget.json and budget.csv, not index.html, budget.md and plots/ [default: "
      "write them]");
  add_record_flags(sub, b->record);

  return {sub, [=] { return cmd_budget(*b); }};
}

/// `design`: the fine schedule that meets the fine claims soonest.
Command add_design(CLI::App& app) {
  auto d = std::make_shared<DesignArgs>();
  auto* sub = app.add_subcommand(
      "design",
      "torque-schedule design: the fine schedule (single-axis or multi-axis: axis sequence,\n"
      "rate, dwell) within the platform's rate limit that meets the case's fine claims soonest\n"
      "at 3 sigma (linear covariance analysis), confirmed by a Monte Carlo of it and of the\n"
      "case's own schedule: DIR/design.json, DIR/designed_case.json, DIR/index.html, "
      "DIR/design.md, DIR/plots/");
  sub->add_option("case", d->case_file, "case file (cases/*.json) with fine claims")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--max-rate-deg-per-s", d->max_rate_deg_per_s,
                  "the platform's rate limit (deg/s): no candidate turns faster, in (0, 1000]")
      ->required()
      ->check([](const std::string& s) -> std::string {
        try {
          std::size_t used = 0;
          const double v = std::stod(s, &used);
          if (used == s.size() && v > 0.0 && v <= 1000.0) return "";
        } catch (...) {
        }
        return "--max-rate-deg-per-s " + s + " is not in (0, 1000]";
      });
  add_integer_flag(
      sub, "--runs", d->runs, kMinMonteCarloRuns, kMaxMonteCarloRuns,
      "runs of each confirming Monte Carlo [default: the case's monte_carlo.runs], in");
  add_integer_flag(sub, "--threads", d->threads, 0, platalign::kMaxMonteCarloThreads,
                   "worker threads, 0 = all cores [default: 0], in");
  add_integer_flag(
      sub, "--seed", d->seed, 0, kMaxSeed,
      "seed of the confirming Monte Carlos [default: the case's monte_carlo.seed], in");
  sub->add_option("--out", d->out_dir,
                  "output directory [default: platalign-out/<case name>-design, in the working "
                  "directory]")
      ->type_name("DIR");
  sub->add_flag("--quiet", d->quiet, "no progress or summary [default: off]");
  sub->add_flag_callback(
      "--no-html", [d] { d->html = false; },
      "write only design.json and designed_case.json [default: write the pages too]");
  add_record_flags(sub, d->record);
  return {sub, [=] { return cmd_design(*d); }};
}

/// `align`: coarse + fine on recorded data.
Command add_align(CLI::App& app) {
  auto a = std::make_shared<AlignArgs>();
  auto* sub = app.add_subcommand(
      "align",
      "coarse + fine alignment of recorded data (docs/recording.md: commanded rates and\n"
      "accelerometer samples with timestamps, CSV or JSON; an exported trace too) with a case's\n"
      "site, timing, coarse solver and filter tuning: DIR/run.json and DIR/history.csv (the\n"
      "attitudes, estimates and filter sigmas; no truth)");
  sub->add_option("recording", a->recording, "recorded data (CSV or JSON)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--case", a->case_file,
                  "case file: the site, timing, coarse solver and filter tuning (its schedule and "
                  "truth-model errors are not used)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", a->out_dir,
                  "output directory [default: platalign-out/<case name>-align, in the working "
                  "directory]")
      ->type_name("DIR");
  sub->add_flag("--quiet", a->quiet, "no summary [default: off]");
  add_force_flag(sub, a->force, "the outputs");
  return {sub, [=] { return cmd_align(*a); }};
}

/// `observability`: the fine filter's observability over the case's schedule.
Command add_observability(CLI::App& app) {
  auto o = std::make_shared<ObservabilityArgs>();
  auto* sub = app.add_subcommand(
      "observability",
      "observability of the fine filter's linearised error model over each case's schedule\n"
      "(nominal run): the Gramian's generalised eigenvalues and named directions, per state the\n"
      "degree of observability and the time it becomes observable; one section and plot per\n"
      "case: DIR/observability.json, DIR/observability.csv, DIR/index.html, DIR/observability.md, "
      "DIR/plots/");
  sub->add_option("cases", o->case_files, "case files (cases/*.json), one section each")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", o->out_dir,
                  "output directory [default: platalign-out/<first case name>-observability, in "
                  "the working directory]")
      ->type_name("DIR");
  sub->add_flag("--quiet", o->quiet, "no summary [default: off]");
  sub->add_flag_callback(
      "--no-html", [o] { o->html = false; },
      "write only observability.json and observability.csv [default: write the pages too]");
  add_record_flags(sub, o->record);
  return {sub, [=] { return cmd_observability(*o); }};
}

/// `export-trace`: one run for the Octave reference.
Command add_export_trace(CLI::App& app) {
  auto ex = std::make_shared<ExportArgs>();
  auto* sub = app.add_subcommand(
      "export-trace", "one run's alignment inputs, truth and C++ results (docs/algorithm.md §7)");
  sub->add_option("case", ex->case_file, "case file")->required()->check(CLI::ExistingFile);
  add_integer_flag(sub, "--seed", ex->seed, 0, kMaxSeed,
                   "seed [default: the case's monte_carlo.seed], in");
  add_integer_flag(sub, "--run", ex->run_index, 0, kMaxSeed, "run index [default: 0], in");
  sub->add_option("--out", ex->out_file, "trace file (JSON) [required]")->required();
  add_force_flag(sub, ex->force, "the trace");

  return {sub, [=] { return cmd_export_trace(*ex); }};
}

/// `check`: the verdicts of a report.json.
Command add_check(CLI::App& app) {
  auto report_file = std::make_shared<std::string>();
  auto* sub =
      app.add_subcommand("check", "print the verdicts of a report; exit 1 if any claim fails");
  sub->add_option("report", *report_file, "report.json")->required()->check(CLI::ExistingFile);

  return {sub, [=] { return cmd_check(*report_file); }};
}

/// `bench-truth`: both truth integrators on one run.
Command add_bench_truth(CLI::App& app) {
  auto file = std::make_shared<std::string>();
  auto* sub = app.add_subcommand(
      "bench-truth", "wall time and CVODE statistics of one truth run (both integrators)");
  sub->add_option("case", *file, "case file")->required()->check(CLI::ExistingFile);

  return {sub, [=] { return cmd_bench_truth(*file); }};
}

/// `schema`: the reference of every case key.
Command add_schema(CLI::App& app) {
  auto args = std::make_shared<SchemaArgs>();
  auto* sub = app.add_subcommand(
      "schema",
      "every case key with its type, unit, range, default and meaning (docs/case-reference.md)");
  auto* json_schema =
      sub->add_flag("--json-schema", args->json_schema,
                    "print the JSON Schema of a case file instead (docs/case.schema.json)");
  auto* markdown =
      sub->add_flag("--markdown", args->markdown,
                    "print the reference as Markdown instead (docs/case-reference.md)");
  json_schema->excludes(markdown);

  return {sub, [=] { return cmd_schema(*args); }};
}

/// `sweep`: a design study, every point a Monte Carlo (or a linear covariance analysis).
Command add_sweep(CLI::App& app) {
  auto sw = std::make_shared<SweepArgs>();
  auto* sub = app.add_subcommand(
      "sweep",
      "a design study (docs/study-schema.md): every point of its axes a full Monte Carlo with\n"
      "the same seed (or, --method covariance, a linear covariance analysis); OUT/study.json, "
      "OUT/study.csv, OUT/index.html, OUT/study.md, OUT/plots/");
  sub->add_option("study", sw->study_file, "study file (studies/*.json)")
      ->required()
      ->check(CLI::ExistingFile);
  add_integer_flag(sub, "--runs", sw->runs, kMinMonteCarloRuns, kMaxMonteCarloRuns,
                   "Monte Carlo runs of every point [default: the study's runs], in");
  add_integer_flag(sub, "--jobs", sw->jobs, 0, platalign::kMaxMonteCarloThreads,
                   "points evaluated at a time, 0 = min(points, threads) [default: 0], in");
  add_integer_flag(sub, "--threads", sw->threads, 0, platalign::kMaxMonteCarloThreads,
                   "worker threads in all, divided among the points at a time, 0 = all cores "
                   "[default: 0], in");
  sub->add_option("--method", sw->method,
                  "how a point is evaluated: montecarlo (also monte_carlo), a full Monte Carlo; "
                  "covariance, the linear covariance analysis of the point's case, no runs "
                  "[default: montecarlo]")
      ->check(CLI::IsMember({"montecarlo", "monte_carlo", "covariance"}));
  sub->add_option("--out", sw->out_dir,
                  "output directory [default: platalign-out/<study name>, in the working "
                  "directory]")
      ->type_name("DIR");
  sub->add_flag("--quiet", sw->quiet, "no progress or summary [default: off]");
  sub->add_flag_callback(
      "--no-html", [sw] { sw->html = false; },
      "write only study.json and study.csv, not index.html, study.md and plots/ [default: write "
      "them]");
  sub->add_flag("--strict", sw->strict,
                "exit 1 if any claim fails at any point [default: exit 0 once written]");
  sub->add_option("--shard", sw->shard,
                  "Monte Carlo only: compute shard I of N (0 <= I < N: the contiguous I-th N-th "
                  "of the (point, block) work items) and write its partial statistics to the "
                  "file --out names; `merge` makes the study of all N (docs/distributed.md) "
                  "[default: all]")
      ->type_name("I/N");
  add_record_flags(sub, sw->record);

  return {sub, [=] { return cmd_sweep(*sw); }};
}

/// `expand`: a case as the run sees it, grade and defaults merged in.
Command add_expand(CLI::App& app) {
  auto file = std::make_shared<std::string>();
  auto* sub = app.add_subcommand(
      "expand",
      "print a case merged onto its grade preset and the defaults (every key, the file's units), "
      "and the filter tuning it resolves to");
  sub->add_option("case", *file, "case file")->required()->check(CLI::ExistingFile);

  return {sub, [=] { return cmd_expand(*file); }};
}

/// A failure that a signal caused (gnuplot killed by the same Ctrl-C, a write cut short).
int interrupted(int signal) {
  std::fprintf(stderr, "platalign: %s\n", platalign::Interrupted(signal).what());
  return 128 + signal;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "platalign — verification harness for the initial alignment of an all-attitude inertial\n"
      "platform on a static base (coarse inertial-frame analytic + closed-loop EKF fine).\n"
      "Units: angles arcsec, drift deg/h, accelerometer bias ug, times s (case-file keys name "
      "theirs)."};
  // Set before the subcommands are added: each inherits the footer.
  app.footer(
      "Exit codes:\n"
      "  0  ok\n"
      "  1  a verdict failed (check; report/compare/run/sweep with --strict)\n"
      "  2  bad input: unreadable or invalid case/study/report file (the message names the file "
      "and key "
      "path),\n"
      "     bad command line\n"
      "     (a flag out of its range [shown in --help], an output folder that cannot be "
      "written\n"
      "     or holds VALIDATION_RECORD and no --force: checked before any work)\n"
      "  3  internal error (a failed run in run-one/export-trace, gnuplot missing or failing, "
      "I/O,\n"
      "     a worker thread that cannot be created)\n"
      "  130/143  interrupted by SIGINT/SIGTERM: staging removed, nothing (new) published\n"
      "Outputs are published as one unit (built in a hidden staging folder, then swapped in\n"
      "entry by entry); nothing else in the output folder is touched, and an output never\n"
      "replaces an input (exit 2). Default output folders are\n"
      "under platalign-out/ in the working directory (run: platalign-out/<case name>, run-one:\n"
      "platalign-out/<case name>-run<index>, budget: platalign-out/<case name>-budget,\n"
      "compare: platalign-out/compare, sweep: platalign-out/<study name>); the committed\n"
      "validation record in reports/ is written only when --out names it, and a folder holding\n"
      "VALIDATION_RECORD (written by --record) is not written into without --force.\n"
      "Environment: PLATALIGN_GNUPLOT  gnuplot executable for the plots [default: gnuplot on "
      "PATH]");
  app.set_version_flag(
      "--version", std::string("platalign ") + platalign::kVersion,
      "print the version and the git revision of the build, e.g. platalign 1.0.0 (git "
      "0e0a027), and exit");
  app.set_help_all_flag("--help-all", "print the help of every subcommand and exit");
  app.require_subcommand(1);

  const std::vector<Command> commands = {
      add_run(app),           add_run_one(app),     add_check(app),  add_report(app),
      add_compare(app),       add_bench_truth(app), add_bench(app),  add_export_trace(app),
      add_schema(app),        add_expand(app),      add_sweep(app),  add_budget(app),
      add_observability(app), add_align(app),       add_design(app), add_merge(app)};

  set_command_line(argc, argv);
  platalign::install_interrupt_handlers();
  try {
    app.parse(argc, argv);
  } catch (const platalign::InputError& e) {  // an integer flag out of its range
    std::fprintf(stderr, "platalign: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }

  // Under mpirun with more than one rank only `run` and `sweep` are distributed; any other
  // command would run once per rank and publish into the same folder. MPI is started only
  // for them, once their command line parsed (distributed.hpp Session); finalised at exit.
  const std::string command = app.get_subcommands().front()->get_name();
  const bool distributed = command == "run" || command == "sweep";
  const auto launcher = platalign::distributed::launcher_job();
  if (launcher.size > 1 && !platalign::distributed::built_with_mpi()) {
    if (launcher.rank == 0)
      std::fprintf(stderr,
                   "platalign: error: started by an MPI launcher with %d ranks, but this build "
                   "has no MPI backend (configured with PLATALIGN_MPI OFF): every rank would do "
                   "the whole work into the same folder; run one process, or use --shard\n",
                   launcher.size);
    return kExitBadInput;
  }
  if (launcher.size > 1 && !distributed) {
    if (launcher.rank == 0)
      std::fprintf(stderr,
                   "platalign: error: under mpirun with %d ranks only `run` and `sweep` are "
                   "distributed; run `%s` without mpirun\n",
                   launcher.size, command.c_str());
    return kExitBadInput;
  }
  const platalign::distributed::Session mpi(&argc, &argv, distributed);
  try {
    for (const Command& c : commands)
      if (c.sub->parsed()) return c.run();
  } catch (const platalign::Interrupted& e) {
    std::fprintf(stderr, "platalign: %s\n", e.what());
    return 128 + e.signal();
  } catch (const platalign::InputError& e) {  // a case, a report, a flag value
    std::fprintf(stderr, "platalign: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const platalign::plots::PlotError& e) {
    if (const int sig = platalign::interrupt_signal()) return interrupted(sig);
    std::fprintf(stderr, "platalign: error: plots: %s\n", e.what());
    return kExitInternal;
  } catch (const std::exception& e) {
    if (const int sig = platalign::interrupt_signal()) return interrupted(sig);
    std::fprintf(stderr, "platalign: internal error: %s\n", e.what());
    return kExitInternal;
  }
  return kExitInternal;
}
