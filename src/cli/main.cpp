/// \file main.cpp
/// The thin `platalign` executable: argument parsing (CLI11) and exit codes only.
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "case.hpp"
#include "commands.hpp"
#include "cvode.hpp"
#include "version.hpp"

int main(int argc, char** argv) {
  using namespace platalign::cli;
  CLI::App app{
      "platalign — verification harness for the initial alignment of an all-attitude inertial\n"
      "platform on a static base (coarse inertial-frame analytic + closed-loop EKF fine).\n"
      "Exit codes: 0 ok, 1 a verdict failed (check), 2 bad input, 3 internal error."};
  app.set_version_flag("--version", std::string("platalign ") + platalign::kVersion);
  app.require_subcommand(1);

  RunArgs run;
  auto* c_run = app.add_subcommand("run", "Monte Carlo of a case: statistics, verdicts, reports/<case>/report.json");
  c_run->add_option("case", run.case_file, "case file (cases/*.json)")->required()->check(CLI::ExistingFile);
  c_run->add_option("--runs", run.runs, "number of runs [default: the case's monte_carlo.runs]");
  c_run->add_option("--threads", run.threads, "worker threads, 0 = all cores [default: 0]");
  c_run->add_option("--seed", run.seed, "seed [default: the case's monte_carlo.seed]");
  c_run->add_option("--out", run.out_dir, "output directory [default: reports/<case name>]");
  c_run->add_flag("--quiet", run.quiet, "no progress or summary");

  RunOneArgs one;
  auto* c_one = app.add_subcommand("run-one", "one alignment run: DIR/run.json and DIR/history.csv (Figs 3-8 data)");
  c_one->add_option("case", one.case_file, "case file")->required()->check(CLI::ExistingFile);
  c_one->add_option("--seed", one.seed, "seed [default: the case's monte_carlo.seed]");
  c_one->add_option("--run", one.run_index, "run index within the seed's Monte Carlo [default: 0]");
  c_one->add_option("--out", one.out_dir, "output directory [default: out/<case>-run<index>]");

  std::string report_file;
  auto* c_check = app.add_subcommand("check", "print the verdicts of a report; exit 1 if any claim fails");
  c_check->add_option("report", report_file, "report.json")->required()->check(CLI::ExistingFile);

  std::string bench_truth_case;
  auto* c_bt = app.add_subcommand("bench-truth", "wall time and CVODE statistics of one truth run (both integrators)");
  c_bt->add_option("case", bench_truth_case, "case file")->required()->check(CLI::ExistingFile);

  BenchArgs bench;
  auto* c_bench = app.add_subcommand("bench", "Monte Carlo wall time, runs/s, 1 vs 2 threads, peak RSS");
  c_bench->add_option("case", bench.case_file, "case file")->required()->check(CLI::ExistingFile);
  c_bench->add_option("--runs", bench.runs, "number of runs [default: 1000]");
  c_bench->add_option("--out", bench.out_file, "also write the figures to this JSON file");

  ExportArgs ex;
  auto* c_ex = app.add_subcommand("export-trace", "one run's alignment inputs, truth and C++ results (docs/algorithm.md §7)");
  c_ex->add_option("case", ex.case_file, "case file")->required()->check(CLI::ExistingFile);
  c_ex->add_option("--seed", ex.seed, "seed [default: the case's monte_carlo.seed]");
  c_ex->add_option("--run", ex.run_index, "run index [default: 0]");
  c_ex->add_option("--out", ex.out_file, "trace file (JSON)")->required();

  try {
    app.parse(argc, argv);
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

  try {
    if (c_run->parsed()) return cmd_run(run);
    if (c_one->parsed()) return cmd_run_one(one);
    if (c_check->parsed()) return cmd_check(report_file);
    if (c_bt->parsed()) return cmd_bench_truth(bench_truth_case);
    if (c_bench->parsed()) return cmd_bench(bench);
    if (c_ex->parsed()) return cmd_export_trace(ex);
  } catch (const platalign::CaseError& e) {
    std::fprintf(stderr, "platalign: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "platalign: internal error: %s\n", e.what());
    return kExitInternal;
  }
  return kExitInternal;
}
