/// \file main.cpp
/// The thin `platalign` executable: argument parsing (CLI11) and exit codes only.
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "case.hpp"
#include "commands.hpp"
#include "cvode.hpp"
#include "report/html_report.hpp"
#include "report/plots.hpp"
#include "version.hpp"

int main(int argc, char** argv) {
  using namespace platalign::cli;
  CLI::App app{
      "platalign — verification harness for the initial alignment of an all-attitude inertial\n"
      "platform on a static base (coarse inertial-frame analytic + closed-loop EKF fine).\n"
      "Units: angles arcsec, drift deg/h, accelerometer bias ug, times s (case-file keys name theirs)."};
  // Set before the subcommands are added: each inherits the footer.
  app.footer(
      "Exit codes:\n"
      "  0  ok\n"
      "  1  a verdict failed (check; report/compare/run with --strict)\n"
      "  2  bad input: unreadable or invalid case/report file (the message names the file and key path),\n"
      "     bad command line\n"
      "  3  internal error (a failed run in run-one/export-trace, gnuplot missing or failing, I/O)\n"
      "Environment: PLATALIGN_GNUPLOT  gnuplot executable for the plots [default: gnuplot on PATH]");
  app.set_version_flag("--version", std::string("platalign ") + platalign::kVersion,
                       "print the version (git describe of the build) and exit");
  app.set_help_all_flag("--help-all", "print the help of every subcommand and exit");
  app.require_subcommand(1);

  RunArgs run;
  auto* c_run = app.add_subcommand(
      "run", "Monte Carlo of a case: statistics, verdicts, DIR/report.json, then the HTML/Markdown report");
  c_run->add_option("case", run.case_file, "case file (cases/*.json)")->required()->check(CLI::ExistingFile);
  c_run->add_option("--runs", run.runs, "number of Monte Carlo runs, >= 1 [default: the case's monte_carlo.runs]");
  c_run->add_option("--threads", run.threads, "worker threads, 0 = all cores [default: 0]");
  c_run->add_option("--seed", run.seed, "Monte Carlo seed, >= 0 [default: the case's monte_carlo.seed]");
  c_run->add_option("--out", run.out_dir, "output directory [default: reports/<case name>]")->type_name("DIR");
  c_run->add_flag("--quiet", run.quiet, "no progress or summary [default: off]");
  c_run->add_flag_callback("--no-html", [&run] { run.html = false; },
                           "write only report.json, not index.html, report.md and plots/ [default: write them]");
  c_run->add_flag("--strict", run.strict, "exit 1 if any claim fails [default: exit 0 once written]");

  RunOneArgs one;
  auto* c_one = app.add_subcommand("run-one", "one alignment run: DIR/run.json and DIR/history.csv (Figs 3-8 data)");
  c_one->add_option("case", one.case_file, "case file")->required()->check(CLI::ExistingFile);
  c_one->add_option("--seed", one.seed, "seed, >= 0 [default: the case's monte_carlo.seed]");
  c_one->add_option("--run", one.run_index, "run index within the seed's Monte Carlo, >= 0 [default: 0]");
  c_one->add_option("--out", one.out_dir, "output directory [default: out/<case>-run<index>]");

  std::string report_file;
  auto* c_check = app.add_subcommand("check", "print the verdicts of a report; exit 1 if any claim fails");
  c_check->add_option("report", report_file, "report.json")->required()->check(CLI::ExistingFile);

  ReportArgs rep;
  auto* c_rep = app.add_subcommand(
      "report", "human-readable report of DIR/report.json: DIR/index.html (self-contained, inline SVG),\n"
                "DIR/report.md and DIR/plots/*.svg (gnuplot)");
  // Not CLI::ExistingDirectory: a missing directory is reported as bad input naming the
  // report.json it looked for (exit 2), like every other bad report.
  c_rep->add_option("dir", rep.dir, "directory holding report.json (as written by `run --out DIR`)")
      ->required()
      ->type_name("DIR");
  c_rep->add_flag_callback("--no-plots", [&rep] { rep.plots = false; },
                           "skip gnuplot; the pages say the plots were not generated [default: plot]");
  c_rep->add_flag("--strict", rep.strict, "exit 1 if any claim fails [default: exit 0 once written]");

  CompareArgs cmp;
  auto* c_cmp = app.add_subcommand(
      "compare", "several cases side by side: OUT/compare.html, OUT/compare.md and\n"
                 "OUT/plots/compare_fine_envelopes.svg (fine azimuth and level 3-sigma vs time)");
  c_cmp->add_option("reports", cmp.reports, "report.json files, or directories holding one (one or more)")
      ->required()
      ->type_name("REPORT");
  c_cmp->add_option("--out", cmp.out_dir, "output directory [default: reports/compare]")->type_name("OUT");
  c_cmp->add_flag_callback("--no-plots", [&cmp] { cmp.plots = false; }, "skip gnuplot [default: plot]");
  c_cmp->add_flag("--strict", cmp.strict, "exit 1 if any claim of any case fails [default: exit 0 once written]");

  std::string bench_truth_case;
  auto* c_bt = app.add_subcommand("bench-truth", "wall time and CVODE statistics of one truth run (both integrators)");
  c_bt->add_option("case", bench_truth_case, "case file")->required()->check(CLI::ExistingFile);

  BenchArgs bench;
  auto* c_bench = app.add_subcommand("bench", "Monte Carlo wall time, runs/s, 1 vs 2 threads, peak RSS");
  c_bench->add_option("case", bench.case_file, "case file")->required()->check(CLI::ExistingFile);
  c_bench->add_option("--runs", bench.runs, "number of runs, >= 1 [default: 1000]");
  c_bench->add_option("--out", bench.out_file, "also write the figures to this JSON file [default: none]");

  ExportArgs ex;
  auto* c_ex = app.add_subcommand("export-trace", "one run's alignment inputs, truth and C++ results (docs/algorithm.md §7)");
  c_ex->add_option("case", ex.case_file, "case file")->required()->check(CLI::ExistingFile);
  c_ex->add_option("--seed", ex.seed, "seed, >= 0 [default: the case's monte_carlo.seed]");
  c_ex->add_option("--run", ex.run_index, "run index, >= 0 [default: 0]");
  c_ex->add_option("--out", ex.out_file, "trace file (JSON) [required]")->required();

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
    if (c_rep->parsed()) return cmd_report(rep);
    if (c_cmp->parsed()) return cmd_compare(cmp);
    if (c_bt->parsed()) return cmd_bench_truth(bench_truth_case);
    if (c_bench->parsed()) return cmd_bench(bench);
    if (c_ex->parsed()) return cmd_export_trace(ex);
  } catch (const platalign::InputError& e) {  // a case, a report, a flag value
    std::fprintf(stderr, "platalign: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const platalign::plots::PlotError& e) {
    std::fprintf(stderr, "platalign: error: plots: %s\n", e.what());
    return kExitInternal;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "platalign: internal error: %s\n", e.what());
    return kExitInternal;
  }
  return kExitInternal;
}
