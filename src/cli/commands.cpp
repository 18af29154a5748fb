#include "commands.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>

#include "alignment.hpp"
#include "bench.hpp"
#include "budget.hpp"
#include "case_reference.hpp"
#include "covariance_analysis.hpp"
#include "covariance_report.hpp"
#include "design.hpp"
#include "distributed.hpp"
#include "io/binary.hpp"
#include "io/format.hpp"
#include "io/json_reader.hpp"
#include "io/output_guard.hpp"
#include "io/publish.hpp"
#include "io/report_schema.hpp"
#include "montecarlo.hpp"
#include "observability_report.hpp"
#include "progress.hpp"
#include "recording.hpp"
#include "report.hpp"
#include "report/budget_report.hpp"
#include "report/design_report_page.hpp"
#include "report/html_report.hpp"
#include "report/observability_report_page.hpp"
#include "report/study_report.hpp"
#include "report_check.hpp"
#include "run_record.hpp"
#include "shard.hpp"
#include "study.hpp"
#include "sweep.hpp"
#include "trace.hpp"
#include "tuning.hpp"
#include "units.hpp"
#include "version.hpp"

namespace platalign::cli {

using nlohmann::json;
namespace fs = std::filesystem;
namespace u = units;

namespace {

/// The case with the command line's values (already range-checked by the flag parser).
Case load_with_overrides(const std::string& file, std::optional<std::uint64_t> seed,
                         std::optional<int> runs) {
  Case c = load_case(file);
  if (seed) c.monte_carlo.seed = *seed;
  if (runs) c.monte_carlo.runs = *runs;
  return c;
}

/// Refuse, before any work, a Monte Carlo whose memory cannot fit, naming where its run
/// count came from: the case file, or --runs when it differs from the file's.
void check_memory(const Case& c, const std::string& case_file, bool keep_per_run) {
  const bool from_file = c.echo.at("monte_carlo").at("runs") == c.monte_carlo.runs;
  check_monte_carlo_memory(c, static_cast<std::uint64_t>(c.monte_carlo.runs), keep_per_run,
                           from_file ? case_file + ": /monte_carlo/runs" : "--runs");
}

/// --per-run: auto keeps the per-run finals up to kPerRunAutoLimit runs.
bool keep_per_run(const std::string& flag, int runs) {
  return flag == "yes" || (flag == "auto" && runs <= kPerRunAutoLimit);
}

std::string fmt(double v, int sig = 4) { return format_number(v, sig); }

std::string& command_line() {
  static std::string line;
  return line;
}

/// How the command publishes into a validation record; with --record, the stamp names
/// this version and the command line.
PublishOptions publish_options(const RecordFlags& f) {
  PublishOptions p;
  p.force = f.force;
  if (f.record)
    p.record = validation_record_text("platalign " + std::string(kVersion) +
                                      ", command: " + command_line());
  return p;
}

/// A default output folder: `leaf` under kDefaultOutputRoot.
std::string default_out(const std::string& leaf) {
  return std::string(kDefaultOutputRoot) + "/" + leaf;
}

bool any_claim_failed(const JsonReader& report) {
  for (std::size_t i = 0; i < report.size("/verdicts"); ++i)
    if (report.text(json_child("/verdicts", i) + "/verdict") == "fail") return true;
  return false;
}

/// "runs: N requested, F failed (p %; allowed a %)" and the fine NEES with its band and
/// what the verdicts make of it, when the report has them.
std::string runs_and_consistency(const JsonReader& rep, long long requested) {
  std::string out = "  runs: " + std::to_string(requested) + " requested";
  if (rep.has("/runs/failed")) {
    out += ", " + std::to_string(rep.integer("/runs/failed")) + " failed";
    if (rep.has("/runs/failed_fraction"))
      out += " (" + fmt(100.0 * rep.number("/runs/failed_fraction")) + " %";
    if (rep.has("/runs/failed_run_allowance"))
      out += "; allowed " + fmt(100.0 * rep.number("/runs/failed_run_allowance")) + " %";
    if (rep.has("/runs/failed_fraction")) out += ")";
  }
  out += "\n";
  const std::string nees = "/phases/fine/nees";
  if (rep.has(nees + "/consistent")) {
    const bool consistent = rep.boolean(nees + "/consistent");
    const bool accepted = rep.has("/requirements/accept_inconsistent_filter") &&
                          rep.boolean("/requirements/accept_inconsistent_filter");
    out += "  fine NEES";
    if (rep.has("/phases/fine/t_s")) out += " at " + fmt(rep.number("/phases/fine/t_s")) + " s";
    out += ": mean " + fmt(rep.number_or_nan(nees + "/mean")) + ", 95 % band [" +
           fmt(rep.number_or_nan(nees + "/band95/0")) + ", " +
           fmt(rep.number_or_nan(nees + "/band95/1")) + "], consistent: " +
           (consistent ? "yes"
            : accepted ? "NO (accepted by /requirements/accept_inconsistent_filter)"
                       : "NO: a fine verdict at this epoch is indeterminate") +
           "\n";
  }
  return out;
}

/// Did the verdict at v rest on an inconsistent filter (its reason then says how)?
bool on_inconsistent_filter(const JsonReader& rep, const std::string& v) {
  return rep.has(v + "/consistency/consistent") && !rep.boolean(v + "/consistency/consistent");
}

void print_run_summary(const Case& c, const McData& d, const ReportContext& ctx,
                       const JsonReader& rep) {
  std::string layout = std::to_string(d.threads) + " thread(s)";
  if (d.mpi_ranks > 1) layout = std::to_string(d.mpi_ranks) + " MPI ranks x " + layout;
  if (d.shards > 1) layout = std::to_string(d.shards) + " shards, up to " + layout + " each";
  std::printf("%s: %d runs (%d failed) in %.2f s (%.0f runs/s, %s), peak RSS %.1f MB%s\n",
              c.name.c_str(), d.runs, d.failed(), d.wall_s, d.runs / d.wall_s, layout.c_str(),
              ctx.peak_rss_mb, d.mpi_ranks > 1 ? " (rank 0)" : "");
  std::fputs(runs_and_consistency(rep, d.runs).c_str(), stdout);
  if (rep.size("/verdicts") == 0)
    std::printf("  no requirements given: no verdicts (/requirements states none)\n");
  for (std::size_t i = 0; i < rep.size("/verdicts"); ++i) {
    const std::string v = json_child("/verdicts", i);
    std::printf(
        "  %-16s 3sigma %10s\" (95%% CI %s..%s) bound %s\" -> %s%s\n", rep.text(v + "/id").c_str(),
        fmt(rep.number_or_nan(v + "/three_sigma_arcsec")).c_str(),
        fmt(rep.number_or_nan(v + "/three_sigma_ci95_arcsec/0")).c_str(),
        fmt(rep.number_or_nan(v + "/three_sigma_ci95_arcsec/1")).c_str(),
        fmt(rep.number(v + "/bound_arcsec")).c_str(), rep.text(v + "/verdict").c_str(),
        on_inconsistent_filter(rep, v)
            ? (rep.text(v + "/verdict") == "indeterminate" ? " (filter inconsistent)"
                                                           : " (inconsistent filter accepted)")
            : "");
  }
  // The filter tuning that disagrees with the case's own sensor model (tuning.hpp).
  if (rep.has("/tuning/warnings"))
    for (std::size_t i = 0; i < rep.size("/tuning/warnings"); ++i)
      std::printf("  warning, filter tuning: %s\n",
                  rep.text(json_child("/tuning/warnings", i)).c_str());
}

void print_pages_outcome(const std::string& dir, const ReportOutcome& o, bool plots) {
  std::printf("%s: %d claim(s): %d pass, %d fail, %d indeterminate\n", dir.c_str(), o.claims,
              o.claims - o.failed - o.indeterminate, o.failed, o.indeterminate);
  std::printf(
      "wrote %s/index.html, %s/report.md%s\n", dir.c_str(), dir.c_str(),
      plots ? (" and " + std::to_string(o.files.size() - 2) + " plots in " + dir + "/plots").c_str()
            : "");
}

/// The pages of `report` (pub.dir()/report.json) built beside it. If they cannot be (gnuplot
/// missing...), report.json is published alone -- the Monte Carlo is not lost, and no
/// page of an earlier run stays beside it -- and the error goes on.
ReportOutcome build_pages_or_publish_report_alone(Publication& pub, const JsonReader& report) {
  try {
    return build_html_report(pub.dir(), report);
  } catch (const Interrupted&) {
    throw;  // nothing published
  } catch (...) {
    for (const auto& p : case_page_outputs()) pub.drop(p);
    try {
      pub.commit();
      std::fprintf(stderr, "platalign: wrote %s/report.json only; its pages were not written\n",
                   pub.target().c_str());
    } catch (...) {  // interrupted or the rename failed: the first error is the one to tell
    }
    throw;
  }
}

/// Build a document's pages into pub.dir() with `build` (when `html`), then publish. When
/// the pages cannot be made (gnuplot missing...), the documents already written (named in
/// `documents`, e.g. "budget.json and budget.csv") are published alone -- the work is not
/// lost, and no page of an earlier run stays beside them -- and the error goes on.
std::optional<ReportOutcome> publish_with_pages(Publication& pub, bool html,
                                                const std::vector<fs::path>& page_outputs,
                                                const std::function<ReportOutcome()>& build,
                                                const std::string& documents) {
  std::optional<ReportOutcome> pages;
  if (html) {
    try {
      pages = build();
    } catch (const Interrupted&) {
      throw;  // nothing published
    } catch (...) {
      for (const auto& p : page_outputs) pub.drop(p);
      try {
        pub.commit();
        std::fprintf(stderr, "platalign: wrote %s/%s only; the pages were not written\n",
                     pub.target().c_str(), documents.c_str());
      } catch (...) {  // interrupted or the rename failed: the first error is the one to tell
      }
      throw;
    }
  }
  pub.commit();
  return pages;
}

/// The fixed cost of a report: `run CASE --runs N` without its pages and with them, and
/// `report` (the pages alone, from that report.json), child processes in turn `pairs`
/// times; medians. Outputs into scratch.
json bench_report_cost(const std::string& exe, const std::string& case_file, int runs, int pairs,
                       const std::string& scratch, bool& ok) {
  const std::string n = std::to_string(runs), dir = scratch + "/report-cost";
  std::vector<ProcessSeries> cmds = {
      ProcessSeries::of(
          "run_no_pages", "run --runs " + n + " --no-html", exe,
          {"run", case_file, "--runs", n, "--no-html", "--quiet", "--out", dir + "-json"}, runs),
      ProcessSeries::of("run_with_pages", "run --runs " + n, exe,
                        {"run", case_file, "--runs", n, "--quiet", "--out", dir}, runs),
      ProcessSeries::of("report_pages", "report (the pages alone)", exe, {"report", dir}, runs)};
  for (auto& c : cmds) c.args.push_back("--force");  // the same folders, pair after pair
  bench_in_turn(cmds, pairs);
  std::printf("fixed cost of a report (%d runs; child processes in turn, median of %d):\n", runs,
              pairs);
  json j = {{"runs", runs}, {"pairs", pairs}};
  for (const ProcessSeries& c : cmds) {
    std::printf("  %-28s wall %6.3f s%s\n", c.label.c_str(), c.median_wall_s,
                c.exit_status ? (" (exit " + std::to_string(c.exit_status) + ")").c_str() : "");
    ok = ok && c.exit_status == 0;
    j[c.key] = c.to_json();
  }
  const double pages = cmds[1].median_wall_s - cmds[0].median_wall_s;
  std::printf("  pages (with - without)       wall %6.3f s\n", pages);
  j["pages_wall_s"] = pages;
  return j;
}

/// This build beside a stored one: `run CASE --runs N --threads T --no-html --per-run no`
/// of each in turn, `pairs` times at 1 and 2 threads; per-pair ratios stored / this, of
/// the whole process and of the Monte Carlo's own wall time.
json bench_versus(const std::string& exe, const std::string& stored, const std::string& case_file,
                  int runs, int pairs, const std::string& scratch, bool& ok) {
  json rows = json::array();
  std::printf("this build beside %s (run --no-html --per-run no, %d runs, %d pairs):\n",
              stored.c_str(), runs, pairs);
  for (const int t : {1, 2}) {
    std::vector<ProcessSeries> cmds(2);
    for (int i = 0; i < 2; ++i) {
      const std::string dir = scratch + "/versus-" + std::to_string(i);
      cmds[i] = ProcessSeries::of(
          i ? "this" : "stored", i ? "this build" : "stored build", i ? exe : stored,
          {"run", case_file, "--runs", std::to_string(runs), "--threads", std::to_string(t),
           "--no-html", "--per-run", "no", "--quiet", "--force", "--out", dir},
          runs);
      cmds[i].report_dir = dir;
    }
    bench_in_turn(cmds, pairs);
    for (const auto& c : cmds) ok = ok && c.exit_status == 0;
    const std::vector<double> whole = pair_ratios(cmds[0], cmds[1]);
    const std::vector<double> mc = pair_ratios(cmds[0], cmds[1], true);
    std::printf(
        "  threads %d: Monte Carlo %.3f s (stored %.3f s), ratio per pair median %.2f; "
        "whole process %.3f s (stored %.3f s), ratio %.2f\n",
        t, cmds[1].median_mc_wall_s, cmds[0].median_mc_wall_s, median(mc), cmds[1].median_wall_s,
        cmds[0].median_wall_s, median(whole));
    rows.push_back({{"threads", t},
                    {"stored", cmds[0].to_json()},
                    {"this", cmds[1].to_json()},
                    {"monte_carlo_stored_over_this", mc},
                    {"monte_carlo_stored_over_this_median", median(mc)},
                    {"process_stored_over_this", whole},
                    {"process_stored_over_this_median", median(whole)}});
  }
  return {{"stored_exe", stored}, {"runs", runs}, {"pairs", pairs}, {"rows", rows}};
}

}  // namespace

void set_command_line(int argc, const char* const* argv) {
  std::string line = "platalign";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool plain = !arg.empty() && arg.find_first_not_of(
                                           "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                           "0123456789._-/=:+,@%") == std::string::npos;
    line += " ";
    if (plain) {
      line += arg;
    } else {  // single-quoted for a POSIX shell
      line += "'";
      for (const char ch : arg) line += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
      line += "'";
    }
  }
  command_line() = line;
}

/// `run --method covariance`: report.json from the linear covariance analysis alone.
int cmd_run_covariance(const RunArgs& a, const Case& c, const std::string& dir) {
  OutputGuard().input(a.case_file).folder(dir, {"report.json"}).check();
  Publication pub(dir, {"report.json"}, publish_options(a.record));
  ReportContext ctx;
  ctx.case_file = a.case_file;
  json report;
  try {
    report = build_covariance_report(c, ctx, a.threads.value_or(0));
  } catch (const std::invalid_argument& e) {
    throw CaseError(a.case_file + ": " + e.what());
  }
  report["performance"]["peak_rss_mb"] = peak_rss_mb();  // after the analysis: its peak
  write_file_atomic((pub.dir() / "report.json").string(), report.dump(1) + "\n");
  pub.commit();
  if (!a.quiet) {
    std::printf("%s: linear covariance analysis (method covariance, no Monte Carlo) in %s ms\n",
                c.name.c_str(), fmt(1e3 * report["performance"]["wall_s"].get<double>()).c_str());
    for (const auto& v : report["verdicts"])
      std::printf("  %s: 3-sigma %s\" (bound %s\"): %s\n", v["id"].get<std::string>().c_str(),
                  fmt(v["three_sigma_arcsec"].is_number() ? v["three_sigma_arcsec"].get<double>()
                                                          : std::nan(""))
                      .c_str(),
                  fmt(v["bound_arcsec"].get<double>()).c_str(),
                  v["verdict"].get<std::string>().c_str());
    std::printf("wrote %s/report.json (no pages: they show a Monte Carlo)\n", dir.c_str());
  }
  bool failed = false;
  for (const auto& v : report["verdicts"]) failed = failed || v["verdict"] == "fail";
  return a.strict && failed ? kExitVerdictFailed : kExitOk;
}

namespace {

/// `run --shard I/N`: "I/N" as two integers; InputError naming the flag otherwise.
McShard parse_shard(const std::string& text) {
  McShard s;
  const char* const end = text.data() + text.size();
  const auto i = std::from_chars(text.data(), end, s.index);
  bool ok = i.ec == std::errc() && i.ptr < end && *i.ptr == '/' && i.ptr != text.data() &&
            std::isdigit(static_cast<unsigned char>(text.front()));
  if (ok) {
    const auto n = std::from_chars(i.ptr + 1, end, s.count);
    ok = n.ec == std::errc() && n.ptr == end && i.ptr + 1 < end &&
         std::isdigit(static_cast<unsigned char>(i.ptr[1]));
  }
  if (!ok || s.count < 1 || s.count > kMaxShards || s.index < 0 || s.index >= s.count)
    throw InputError("--shard: expected I/N (decimal integers) with 1 <= N <= " +
                     std::to_string(kMaxShards) + " and 0 <= I < N, got \"" + text + "\"");
  return s;
}

/// `--shard ... --out PART`: PART is a file this command may write, before any work: not a
/// folder, not the input file itself, not inside a validation record (unless --force).
void check_shard_out(const std::string& out, const std::string& input, bool force) {
  if (out.empty()) throw InputError("--shard: --out PART (the shard file) is required");
  if (fs::is_directory(out))
    throw InputError("--out " + out + ": a directory; --shard writes one file");
  std::error_code ec;
  if (fs::exists(out) && fs::equivalent(out, input, ec))
    throw InputError("--out " + out + ": is the input file itself");
  if (fs::path(out).filename() == kValidationRecordFile)
    throw InputError("--out " + out + ": would overwrite a validation record's stamp");
  OutputGuard().input(input).file(out).check();
  check_file_writable(out, force);
}

/// The Monte Carlo's report.json and pages, published; the console summary.
int publish_monte_carlo(const Case& c, const McData& d, const McOptions& opt,
                        const std::string& case_file, const std::string& dir, Publication& pub,
                        bool html, bool quiet, bool strict) {
  ReportContext ctx;
  ctx.case_file = case_file;
  ctx.peak_rss_mb = peak_rss_mb();
  const json report = build_report(c, d, opt, ctx);
  const JsonReader rep(report, "report.json");
  write_file_atomic((pub.dir() / "report.json").string(), report.dump(1) + "\n");
  std::optional<ReportOutcome> pages;
  if (html) pages = build_pages_or_publish_report_alone(pub, rep);
  pub.commit();
  if (!quiet) {
    print_run_summary(c, d, ctx, rep);
    std::printf("wrote %s/report.json\n", dir.c_str());
    if (pages) print_pages_outcome(dir, *pages, true);
  }
  return strict && any_claim_failed(rep) ? kExitVerdictFailed : kExitOk;
}

/// `run --shard I/N --out PART`: shard I's blocks, written as a shard file.
int cmd_run_shard(const RunArgs& a, const Case& c, const McOptions& opt) {
  const McShard shard = parse_shard(*a.shard);
  check_shard_out(a.out_dir, a.case_file, a.record.force);
  if (a.record.record) throw InputError("--record: a shard file is not a validation record");
  ShardIdentity id;
  id.case_file = a.case_file;
  id.case_doc = load_json_file(a.case_file, "case file").doc();
  id.seed = opt.seed;
  id.runs = opt.runs;
  id.engine = opt.engine;
  id.keep_per_run = opt.keep_per_run;
  id.percentile_memory_bytes = opt.percentile_memory_bytes;
  id.shard_count = shard.count;
  id.items = blocks_of(opt.runs);
  const auto [first, last] = shard_blocks(opt.runs, shard);
  if (!a.quiet)
    std::fprintf(stderr, "platalign %s: %s, shard %d/%d: blocks [%d, %d) of %d runs, seed %llu\n",
                 kVersion, c.name.c_str(), shard.index, shard.count, first, last, opt.runs,
                 static_cast<unsigned long long>(opt.seed));
  int next = first;
  const McPart part =
      run_monte_carlo_part(c, opt, [&next, last = last](int) { return next < last ? next++ : -1; });
  write_file_atomic(a.out_dir, shard_file_bytes(id, shard.index, {{0, &part}}));
  if (!a.quiet)
    std::printf("%s: shard %d/%d, %lld runs (%lld failed) in %s s; wrote %s\n", c.name.c_str(),
                shard.index, shard.count, static_cast<long long>(part.partial.runs_done()),
                static_cast<long long>(part.partial.failed()), fmt(part.data.wall_s).c_str(),
                a.out_dir.c_str());
  return kExitOk;
}

/// The options of the Monte Carlo `run` makes of a loaded case and its flags.
McOptions run_options(const RunArgs& a, const Case& c, bool per_run) {
  McOptions opt;
  opt.runs = c.monte_carlo.runs;
  opt.seed = c.monte_carlo.seed;
  opt.threads = a.threads.value_or(0);
  opt.keep_per_run = per_run;
  opt.engine = a.engine == "reference" ? McEngine::kReference : McEngine::kStreamed;
  return opt;
}

/// Under MPI, after every rank prepared (read its input; rank 0 its output folder) with
/// `status` (0 or an exit status) and `error`: 0 when all did, else the exit status of all,
/// with rank 0's message printed once (or a rank's own when rank 0 had none).
int agree_on_setup(int status, const std::string& error) {
  const distributed::Job& job = distributed::job();
  int rank0 = kExitOk;
  const int all = distributed::agree(status, &rank0);
  if (all != kExitOk && status != kExitOk && (job.rank == 0 || rank0 == kExitOk))
    std::fprintf(stderr, "platalign: %serror: %s\n",
                 job.rank == 0 ? "" : ("rank " + std::to_string(job.rank) + ": ").c_str(),
                 error.c_str());
  return all;
}

/// f() on every rank; anything it throws stops the whole job (MPI_Abort) after this rank
/// named itself and the failure: the other ranks may be waiting for it in a collective.
template <class F>
auto or_abort_job(F&& f, const char* what) {
  const int rank = distributed::job().rank;
  try {
    return f();
  } catch (const Interrupted& e) {
    std::fprintf(stderr, "platalign: rank %d: %s\n", rank, e.what());
    distributed::abort_job(128 + e.signal());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "platalign: rank %d: internal error in %s: %s\n", rank, what, e.what());
    distributed::abort_job(kExitInternal);
  }
}

/// `mpirun -np N platalign run CASE`: every rank reads the case, rank 0 checks the output
/// folder; bad input anywhere stops every rank before any work (rank 0's message, or the
/// rank's own when rank 0 had none). Then the Monte Carlo over the ranks
/// (distributed.hpp) and rank 0 publishes. A failure during the Monte Carlo stops the job
/// (MPI_Abort) after its rank named it: nothing is published.
int cmd_run_mpi(const RunArgs& a) {
  const distributed::Job& job = distributed::job();
  std::optional<Case> c;
  std::optional<Publication> pub;
  McOptions opt;
  std::string dir, error;
  int status = kExitOk;
  try {
    if (a.shard)
      throw InputError(
          "--shard: a sharded run is not started by mpirun (the ranks share the "
          "blocks themselves)");
    if (a.method == "covariance")
      throw InputError("--method covariance: no Monte Carlo to distribute; run it without mpirun");
    c = load_with_overrides(a.case_file, a.seed, a.runs);
    const bool per_run = keep_per_run(a.per_run, c->monte_carlo.runs);
    check_memory(*c, a.case_file, per_run);
    opt = run_options(a, *c, per_run);
    dir = a.out_dir.empty() ? default_out(c->name) : a.out_dir;
    if (job.rank == 0) {
      std::vector<fs::path> outputs = case_page_outputs();
      outputs.push_back("report.json");
      OutputGuard().input(a.case_file).folder(dir, outputs).check();
      pub.emplace(dir, outputs, publish_options(a.record));
    }
  } catch (const InputError& e) {
    status = kExitBadInput;
    error = e.what();
  } catch (const std::exception& e) {  // every rank reaches the agreement below
    status = kExitInternal;
    error = std::string("internal error: ") + e.what();
  }
  if (const int all = agree_on_setup(status, error)) return all;
  // The same Monte Carlo on every rank: the case as parsed, the seed, the runs, the engine.
  distributed::check_same(
      fnv1a64(c->echo.dump() + "|" + std::to_string(opt.seed) + "|" + std::to_string(opt.runs) +
              "|" + engine_name(opt.engine) + "|" + (opt.keep_per_run ? "1" : "0") + "|" +
              kVersion + "|" + kGitRevision),
      "case " + a.case_file + " (with its seed, run count, engine and build)");
  if (job.rank == 0 && !a.quiet)
    std::fprintf(stderr, "platalign %s: %s, %d runs, seed %llu, %d MPI ranks x %s thread(s)\n",
                 kVersion, c->name.c_str(), opt.runs, static_cast<unsigned long long>(opt.seed),
                 job.size, opt.threads > 0 ? std::to_string(opt.threads).c_str() : "all");
  const std::optional<McData> d =
      or_abort_job([&] { return distributed::run_monte_carlo(*c, opt); }, "the Monte Carlo");
  if (job.rank != 0) return kExitOk;
  return publish_monte_carlo(*c, *d, opt, a.case_file, dir, *pub, a.html, a.quiet, a.strict);
}

}  // namespace

int cmd_run(const RunArgs& a) {
  if (distributed::job().mpi) return cmd_run_mpi(a);
  const Case c = load_with_overrides(a.case_file, a.seed, a.runs);
  if (a.shard && a.method == "covariance")
    throw InputError("--shard: the covariance method has no runs to share out");
  const std::string dir = a.out_dir.empty() ? default_out(c.name) : a.out_dir;
  if (a.method == "covariance") return cmd_run_covariance(a, c, dir);
  const bool per_run = keep_per_run(a.per_run, c.monte_carlo.runs);
  check_memory(c, a.case_file, per_run);
  McOptions opt = run_options(a, c, per_run);
  if (a.shard) return cmd_run_shard(a, c, opt);
  // The new outputs are built in a staging folder, created now: an unwritable location is
  // reported before the Monte Carlo. Every one of them (report.json, pages, plots) is
  // published together at the end, or none is.
  std::vector<fs::path> outputs = case_page_outputs();
  outputs.push_back("report.json");
  OutputGuard().input(a.case_file).folder(dir, outputs).check();
  Publication pub(dir, outputs, publish_options(a.record));
  if (!a.quiet)
    std::fprintf(stderr, "platalign %s: %s, %d runs, seed %llu\n", kVersion, c.name.c_str(),
                 opt.runs, static_cast<unsigned long long>(opt.seed));
  std::optional<Progress> progress;
  if (!a.quiet) {
    progress.emplace(opt.runs, ::isatty(STDERR_FILENO) != 0);
    opt.progress = [&progress](int done) { progress->update(done); };
  }
  const McData d = run_monte_carlo(c, opt);
  progress.reset();
  return publish_monte_carlo(c, d, opt, a.case_file, dir, pub, a.html, a.quiet, a.strict);
}

int cmd_merge_sweep(const MergeArgs& a, const std::vector<const ShardFile*>& ordered);

int cmd_merge(const MergeArgs& a) {
  std::vector<ShardFile> shards;
  for (const std::string& p : a.parts) shards.push_back(read_shard_file(p));
  const std::vector<const ShardFile*> ordered = check_shard_set(shards);
  const ShardIdentity& id = ordered.front()->id;
  if (id.kind == "sweep") return cmd_merge_sweep(a, ordered);
  Case c = [&] {
    try {
      return shard_case(id);
    } catch (const InputError& e) {
      throw InputError(shards.front().path + ": /identity/case: " + e.what());
    }
  }();
  const McOptions opt = shard_options(id, a.threads.value_or(0));
  const std::string dir = a.out_dir.empty() ? default_out(c.name) : a.out_dir;
  // Every shard read and checked, and the output folder accepted, before the merge.
  std::vector<fs::path> outputs = case_page_outputs();
  outputs.push_back("report.json");
  OutputGuard().inputs(a.parts).folder(dir, outputs).check();
  Publication pub(dir, outputs, publish_options(a.record));
  McData d = merge_shards(ordered, c, opt);
  if (!a.quiet)
    std::fprintf(stderr, "platalign %s: %s, %d runs, seed %llu, merged from %d shards\n", kVersion,
                 c.name.c_str(), opt.runs, static_cast<unsigned long long>(opt.seed), d.shards);
  return publish_monte_carlo(c, d, opt, id.case_file, dir, pub, a.html, a.quiet, a.strict);
}

int cmd_run_one(const RunOneArgs& a) {
  const Case c = load_with_overrides(a.case_file, a.seed, std::nullopt);
  const std::uint64_t index = a.run_index.value_or(0);
  const std::string dir =
      a.out_dir.empty() ? default_out(c.name + "-run" + std::to_string(index)) : a.out_dir;
  PublishOptions publish;
  publish.force = a.force;
  OutputGuard().input(a.case_file).folder(dir, {"run.json", "history.csv"}).check();
  Publication pub(dir, {"run.json", "history.csv"}, publish);  // both or neither
  RunResult r = run_alignment(c, c.monte_carlo.seed, index);
  // The filter's consistency on its own quantities (no truth), as `align` tests it.
  const RecordingConsistency consistency = judge_consistency(c.fine, r.fine, r.ok, r.failure);
  json j = build_run_json(c, r);
  if (consistency.checked) j["consistency"] = consistency.to_json();
  write_file_atomic((pub.dir() / "history.csv").string(), build_history_csv(r));
  write_file_atomic((pub.dir() / "run.json").string(), j.dump(1) + "\n");
  pub.commit();
  std::printf("%s run %llu: %s\n", c.name.c_str(), static_cast<unsigned long long>(index),
              r.ok ? "ok" : r.failure.c_str());
  if (j.contains("coarse")) {
    const Vec3& e = r.score.coarse_abg;
    std::printf("  coarse at %g s: alpha %s\" beta %s\" gamma %s\"\n", c.timing.coarse_duration_s,
                fmt(e(0) / u::arcsec).c_str(), fmt(e(1) / u::arcsec).c_str(),
                fmt(e(2) / u::arcsec).c_str());
  }
  if (!r.score.fine.empty()) {
    const auto& last = r.score.fine.back();
    std::printf("  fine at %g s:   alpha %s\" beta %s\" gamma %s\"\n", last.t_s,
                fmt(last.abg(0) / u::arcsec).c_str(), fmt(last.abg(1) / u::arcsec).c_str(),
                fmt(last.abg(2) / u::arcsec).c_str());
  }
  std::printf("wrote %s/run.json and %s/history.csv\n", dir.c_str(), dir.c_str());
  return r.ok ? kExitOk : kExitInternal;
}

int cmd_align(const AlignArgs& a) {
  const Case c = load_case(a.case_file);
  const std::string dir = a.out_dir.empty() ? default_out(c.name + "-align") : a.out_dir;
  const Recording rec =  // read and accepted before the output folder is created
      load_recording(a.recording, c.timing.torque_period_s, c.gravity.magnitude(c.site));
  OutputGuard()
      .input(a.case_file)
      .input(a.recording)
      .folder(dir, {"run.json", "history.csv"})
      .check();
  PublishOptions publish;
  publish.force = a.force;
  Publication pub(dir, {"run.json", "history.csv"}, publish);  // both or neither
  const AlignedRecording al = align_recording(c, rec);
  write_file_atomic((pub.dir() / "history.csv").string(), build_align_history_csv(al));
  write_file_atomic((pub.dir() / "run.json").string(),
                    build_align_run_json(c, a.case_file, rec, al).dump(1) + "\n");
  pub.commit();
  if (!a.quiet) {
    std::printf("%s: %zu samples (%s), %d used, aligned with %s: %s\n", a.recording.c_str(),
                rec.t_s.size(), rec.form.c_str(), al.meas.periods(), c.name.c_str(),
                al.ok ? "ok" : al.failure.c_str());
    auto print = [](const char* what, double t, const Mat3& C) {
      const Vec3 ang = attitude_angles(C) / u::deg;
      std::printf("  %s at %g s: roll %s deg, pitch %s deg, azimuth %s deg\n", what, t,
                  fmt(ang(0)).c_str(), fmt(ang(1)).c_str(), fmt(ang(2)).c_str());
    };
    if (!al.coarse.history_t_s.empty() || al.ok)
      print("coarse", al.meas.timeline.coarse_end_s(), al.coarse.C_p_n_end);
    if (!al.fine.epochs.empty()) {
      const FineEpoch& last = al.fine.epochs.back();
      print("fine  ", last.t_s, last.C_c_n);
    }
    std::printf("wrote %s/run.json and %s/history.csv\n", dir.c_str(), dir.c_str());
  }
  return al.ok ? kExitOk : kExitInternal;
}

int cmd_check(const std::string& report_file) {
  const JsonReader rep = load_report_json(report_file);
  // Everything is read, in document order, before anything is printed: a bad field is
  // one error naming it (exit 2) and no partial listing.
  const std::string name = rep.text("/case/name");
  const long long requested = rep.integer("/runs/requested");
  const std::uint64_t seed = rep.uint64("/seed");
  verify_report(rep);  // counts, types and every verdict re-judged (report_check.hpp)
  std::string out = report_file + " (" + name + ", " + std::to_string(requested) + " runs, seed " +
                    std::to_string(seed) + ")\n";
  out += runs_and_consistency(rep, requested);
  // A report written before the failed-run allowance existed judged its claims on the
  // successful runs alone: with failed runs, none of its passes stands (allowance 0).
  const long long failed_runs = rep.has("/runs/failed") ? rep.integer("/runs/failed") : 0;
  // A report written before the consistency rule judged its fine claims whatever the NEES:
  // on an inconsistent filter none of its fine passes stands (indeterminate, as today's
  // rule has it; a fail it recorded stays a fail).
  const bool old_inconsistent = rep.has("/phases/fine/nees/consistent") &&
                                !rep.boolean("/phases/fine/nees/consistent") &&
                                !rep.has("/requirements/accept_inconsistent_filter");
  int failed = 0, indeterminate = 0;
  for (std::size_t i = 0; i < rep.size("/verdicts"); ++i) {
    const std::string v = json_child("/verdicts", i);
    const std::string id = rep.text(v + "/id");
    std::string verdict = rep.choice(v + "/verdict", {"pass", "fail", "indeterminate"});
    const std::string phase = rep.text(v + "/phase");
    const std::string quantity = rep.text(v + "/quantity");
    const double three_sigma = rep.number_or_nan(v + "/three_sigma_arcsec");
    const double ci_lo = rep.number_or_nan(v + "/three_sigma_ci95_arcsec/0");
    const double ci_hi = rep.number_or_nan(v + "/three_sigma_ci95_arcsec/1");
    const double bound = rep.number(v + "/bound_arcsec");
    const double by = rep.number(v + "/by_time_s");
    const double margin = rep.number_or_nan(v + "/margin_arcsec");
    const double ttb = rep.number_or_nan(v + "/time_to_bound_s");
    std::string reason = rep.has(v + "/reason") ? rep.text(v + "/reason") : "";
    const bool unjudged = failed_runs > 0 && !rep.has(v + "/failed_run_allowance");
    if (unjudged)
      reason = std::to_string(failed_runs) +
               " run(s) failed and the report predates the failed-run allowance: not passed";
    const bool unjudged_filter = !unjudged && old_inconsistent && phase == "fine" &&
                                 !rep.has(v + "/consistency") && verdict != "fail";
    if (unjudged_filter) {
      verdict = "indeterminate";
      reason = "filter inconsistent: NEES " + fmt(rep.number_or_nan("/phases/fine/nees/mean")) +
               " outside [" + fmt(rep.number_or_nan("/phases/fine/nees/band95/0")) + ", " +
               fmt(rep.number_or_nan("/phases/fine/nees/band95/1")) +
               "] and the report predates the consistency rule: not passed";
    }
    if (verdict == "fail" || unjudged) ++failed;
    if (verdict == "indeterminate" && !unjudged) ++indeterminate;
    char line[512];
    std::snprintf(line, sizeof line,
                  "  %-8s %-16s %-7s %-7s 3sigma %9s\" [%s, %s] bound %s\" by %gs margin %s\" "
                  "time-to-bound %s\n",
                  verdict.c_str(), id.c_str(), phase.c_str(), quantity.c_str(),
                  fmt(three_sigma).c_str(), fmt(ci_lo).c_str(), fmt(ci_hi).c_str(),
                  fmt(bound).c_str(), by, fmt(margin).c_str(),
                  std::isnan(ttb) ? "never" : (fmt(ttb) + " s").c_str());
    out += line;
    if (!reason.empty() && (verdict != "pass" || failed_runs > 0 || on_inconsistent_filter(rep, v)))
      out += "           " + reason + "\n";
  }
  if (rep.size("/verdicts") == 0) out += "  no requirements given: no verdicts\n";
  std::fputs(out.c_str(), stdout);
  // Exit 1 only for a failed claim; an indeterminate one (the bound inside the interval,
  // or a fine verdict on an inconsistent filter) is printed with its reason, exit 0.
  std::printf(
      "%d claim(s) failed, %d indeterminate%s\n", failed, indeterminate,
      failed_runs > 0 ? ("; " + std::to_string(failed_runs) + " run(s) failed").c_str() : "");
  return failed ? kExitVerdictFailed : kExitOk;
}

int cmd_report(const ReportArgs& a) {
  ReportOptions opt;
  opt.plots = a.plots;
  opt.publish = publish_options(a.record);
  OutputGuard().input(fs::path(a.dir) / "report.json").folder(a.dir, case_page_outputs()).check();
  const ReportOutcome o = write_html_report(a.dir, opt);
  print_pages_outcome(a.dir, o, a.plots);
  return a.strict && o.failed ? kExitVerdictFailed : kExitOk;
}

int cmd_compare(const CompareArgs& a) {
  std::vector<fs::path> reports(a.reports.begin(), a.reports.end());
  const std::string dir = a.out_dir.empty() ? default_out("compare") : a.out_dir;
  ReportOptions opt;
  opt.plots = a.plots;
  opt.publish = publish_options(a.record);
  OutputGuard guard;
  for (const fs::path& r : reports) guard.input(resolve_report_file(r));
  guard.folder(dir, comparison_outputs()).check();
  const ReportOutcome o = write_comparison(reports, dir, opt);
  std::printf("%zu case(s), %d claim(s): %d fail, %d indeterminate\n", reports.size(), o.claims,
              o.failed, o.indeterminate);
  std::printf("wrote %s/compare.html and %s/compare.md\n", dir.c_str(), dir.c_str());
  return a.strict && o.failed ? kExitVerdictFailed : kExitOk;
}

int cmd_bench_truth(const std::string& case_file) {
  const Case c = load_case(case_file);
  std::printf("truth benchmark: %s, one %.0f-s run, %d torque periods\n", c.name.c_str(),
              c.timing.total_duration_s, c.torque_periods());
  for (const TruthBenchRow& r : bench_truth(c))
    std::printf("  %-8s wall %9.3f ms  steps %8ld  rhs %8ld  err-test-fails %5ld  solves %6ld%s\n",
                r.integrator.c_str(), r.wall_s * 1e3, r.cvode.steps, r.cvode.rhs_evals,
                r.cvode.error_test_failures, r.cvode.solves,
                r.integrator == "direct"
                    ? ("  max |factored - direct| " + fmt(r.max_diff_rad, 3) + " rad").c_str()
                    : "");
  return kExitOk;
}

int cmd_bench(const BenchArgs& a) {
  const Case c = load_case(a.case_file);
  const int runs = a.runs.value_or(1000);
  check_monte_carlo_memory(c, static_cast<std::uint64_t>(runs), false, "--runs");
  if (!a.out_file.empty()) {  // before the work
    OutputGuard guard;
    guard.input(a.case_file).file(a.out_file);
    if (!a.versus_exe.empty()) guard.input(a.versus_exe);
    guard.check();
    check_file_writable(a.out_file, a.force);
  }
  std::printf(
      "Monte Carlo benchmark: %s, %d runs, %d pair(s) of reference and streamed "
      "engine back to back\n",
      c.name.c_str(), runs, a.pairs);
  const McBench b = bench_monte_carlo(c, runs, {1, 2}, a.pairs);
  for (const McBenchRow& r : b.rows)
    std::printf(
        "  pair %d, %-9s threads %d: wall %.3f s, %5.0f runs/s, speed-up %.2f; "
        "%5.1f ns/torque period, %6.0f ns/filter epoch, coarse %4.0f us/run, "
        "statistics %4.0f us/run\n",
        r.pair + 1, r.engine.c_str(), r.threads, r.wall_s, r.runs_per_s, r.speedup,
        r.ns_per_torque_period, r.ns_per_filter_epoch, r.coarse_us_per_run,
        r.statistics_us_per_run);
  for (const McBenchSummary& s : b.summary) {
    std::string ratios;
    for (double x : s.ratios) ratios += (ratios.empty() ? "" : ", ") + fmt(x, 3);
    std::printf(
        "  threads %d: streamed %.3f s (%.0f runs/s), reference %.3f s; reference / "
        "streamed per pair %s, median %.2f\n",
        s.threads, s.streamed_wall_s, runs / s.streamed_wall_s, s.reference_wall_s, ratios.c_str(),
        s.ratio_median);
  }
  if (b.summary.size() == 2)
    std::printf("  streamed speed-up 2 threads over 1: %.2f\n",
                b.summary[0].streamed_wall_s / b.summary[1].streamed_wall_s);
  std::printf("  peak RSS %.1f MB; identical across thread counts: %s, across engines: %s\n",
              b.peak_rss_mb, b.identical_across_threads ? "yes" : "NO",
              b.identical_across_engines ? "yes" : "NO");
  std::printf("  targets: <= 2 s wall for 1000 runs on 2 cores, <= 100 MB peak RSS\n");
  // The linear covariance analysis of the same case (best of 3): one nominal trajectory,
  // and the default sample of the initial attitudes.
  json lincov = json::object();
  try {
    for (const int n : {1, CovarianceOptions{}.attitude_samples}) {
      double best = 1e300;
      for (int k = 0; k < 3; ++k) best = std::min(best, covariance_analysis(c, {n}).wall_s);
      std::printf("  covariance analysis (%d nominal trajector%s): %.1f ms\n", n,
                  n == 1 ? "y" : "ies", 1e3 * best);
      lincov["wall_s_" + std::to_string(n) + "_attitudes"] = best;
    }
  } catch (const std::exception& e) {
    std::printf("  covariance analysis: not available (%s)\n", e.what());
  }
  json out = b.to_json();
  out["covariance_analysis"] = lincov;
  bool children_ok = true;
  if (!a.scaling.empty() || a.sweep_points > 0 || a.report_runs > 0 || !a.versus_exe.empty()) {
    // Each command in its own process: its peak RSS is its own. The outputs go to a
    // scratch folder, removed afterwards.
    char tmpl[] = "/tmp/platalign-bench-XXXXXX";
    const char* scratch = ::mkdtemp(tmpl);
    if (!scratch) throw std::runtime_error("bench: cannot create a scratch folder in /tmp");
    const std::string exe = fs::read_symlink("/proc/self/exe").string();
    const std::string case_file = fs::absolute(a.case_file).string();
    if (!a.versus_exe.empty())
      out["versus_stored_build"] = bench_versus(exe, fs::absolute(a.versus_exe).string(), case_file,
                                                runs, a.pairs, scratch, children_ok);
    if (a.report_runs > 0)
      out["report_fixed_cost"] =
          bench_report_cost(exe, case_file, a.report_runs, a.pairs, scratch, children_ok);
    if (a.sweep_points > 0) {
      // A study of the case over latitudes (points of about equal cost), every point a
      // full Monte Carlo of --runs runs.
      const std::string study = std::string(scratch) + "/bench_sweep.json";
      const json doc = {
          {"schema", kStudySchema},
          {"name", "bench_sweep"},
          {"description", "the benchmark's sweep: the case over latitudes 0 ... 80 deg N"},
          {"base_case", fs::absolute(a.case_file).string()},
          {"axes",
           json::array(
               {{{"key", "/site/latitude_deg"},
                 {"range",
                  {{"from", 0}, {"to", 80}, {"count", a.sweep_points}, {"spacing", "linear"}}}}})},
          {"runs", runs},
          {"seed", c.monte_carlo.seed}};
      write_file_atomic(study, doc.dump(1) + "\n");
      std::printf("sweep as a child process (%d points x %d runs, all cores):\n", a.sweep_points,
                  runs);
      const ProcessBenchRow r = bench_process(
          exe, "sweep " + std::to_string(a.sweep_points) + " x " + std::to_string(runs),
          {"sweep", study, "--quiet", "--out", std::string(scratch) + "/sweep"},
          static_cast<long long>(a.sweep_points) * runs);
      std::printf("  %d x %d runs: wall %8.1f s, %6.0f runs/s, peak RSS %6.1f MB%s\n",
                  a.sweep_points, runs, r.wall_s, r.runs / r.wall_s, r.peak_rss_mb,
                  r.exit_status ? (" (exit " + std::to_string(r.exit_status) + ")").c_str() : "");
      children_ok = children_ok && r.exit_status == 0;
      json row = r.to_json();
      row["points"] = a.sweep_points;
      row["runs_per_point"] = runs;
      out["sweep"] = row;
    }
    json rows = json::array();
    if (!a.scaling.empty())
      std::printf("run as a child process (statistics streaming, --per-run no):\n");
    for (int n : a.scaling) {
      const std::string dir = std::string(scratch) + "/run-" + std::to_string(n);
      const ProcessBenchRow r =
          bench_process(exe, "run " + std::to_string(n),
                        {"run", a.case_file, "--runs", std::to_string(n), "--no-html", "--per-run",
                         "no", "--quiet", "--out", dir},
                        n);
      std::printf("  %9d runs: wall %8.1f s, %6.0f runs/s, peak RSS %6.1f MB%s\n", n, r.wall_s,
                  n / r.wall_s, r.peak_rss_mb,
                  r.exit_status ? (" (exit " + std::to_string(r.exit_status) + ")").c_str() : "");
      children_ok = children_ok && r.exit_status == 0;
      rows.push_back(r.to_json());
    }
    fs::remove_all(scratch);
    if (!a.scaling.empty()) {
      out["scaling"] = rows;
      out["scaling_target_peak_rss_mb"] = 100.0;
    }
  }
  if (!a.out_file.empty()) write_file_atomic(a.out_file, out.dump(1) + "\n");
  return b.identical_across_threads && b.identical_across_engines && children_ok ? kExitOk
                                                                                 : kExitInternal;
}

int cmd_export_trace(const ExportArgs& a) {
  const Case c = load_with_overrides(a.case_file, a.seed, std::nullopt);
  OutputGuard().input(a.case_file).file(a.out_file).check();
  check_file_writable(a.out_file, a.force);
  const RunResult r = run_alignment(c, c.monte_carlo.seed, a.run_index.value_or(0));
  if (!r.ok) {
    std::fprintf(stderr, "platalign: run failed: %s\n", r.failure.c_str());
    return kExitInternal;
  }
  // nlohmann::json writes doubles round-trip exact (shortest representation that
  // reads back to the same double).
  write_file_atomic(a.out_file, build_trace(c, r).dump() + "\n");
  std::printf("wrote %s (%d samples, %zu filter epochs)\n", a.out_file.c_str(), r.sim.periods(),
              r.fine.epochs.size());
  return kExitOk;
}

namespace {

/// study.json, study.csv and the pages of a finished sweep, published; the console summary.
int publish_sweep(const Study& s, const SweepResult& r, const std::string& dir, Publication& pub,
                  bool html, bool quiet, bool strict) {
  write_file_atomic((pub.dir() / "study.json").string(), r.doc.dump(1) + "\n");
  write_file_atomic((pub.dir() / "study.csv").string(), build_study_csv(r.doc));
  const auto pages = publish_with_pages(
      pub, html, study_page_outputs(), [&] { return build_study_pages(pub.dir()); },
      "study.json and study.csv");
  bool claim_failed = false;
  for (const json& p : r.doc.at("points"))
    if (p.contains("verdicts"))
      for (const json& v : p.at("verdicts"))
        if (v.at("verdict") == "fail") claim_failed = true;
  if (!quiet) {
    std::string layout = std::to_string(r.jobs) + " at a time, " +
                         std::to_string(r.threads_per_point) + " thread(s) each";
    const json& perf = r.doc.at("performance");
    if (perf.at("mpi_ranks") != 1)
      layout = perf.at("mpi_ranks").dump() + " MPI ranks sharing the (point, block) items";
    if (perf.at("shards") != 1) layout = "merged from " + perf.at("shards").dump() + " shards";
    std::printf("%s: %d point(s), %d failed, in %.1f s (%s)\n", s.name.c_str(), r.points, r.failed,
                r.wall_s, layout.c_str());
    for (const json& p : r.doc.at("points")) {
      std::string line = "  point " + std::to_string(p.at("index").get<int>()) + ":";
      for (std::size_t k = 0; k < s.axes.size(); ++k)
        line += " " + s.axes[k].key + " = " + s.axes[k].value_labels[p.at("value_index")[k]];
      if (p.at("status") == "failed") {
        line += "  FAILED: " + p.at("reason").get<std::string>();
      } else {
        for (const json& v : p.at("verdicts")) {
          const double ttb =
              v.at("time_to_bound_s").is_number() ? v.at("time_to_bound_s").get<double>() : NAN;
          line +=
              "  " + v.at("id").get<std::string>() + " " + v.at("verdict").get<std::string>() +
              " (3sigma " +
              fmt(v.at("three_sigma_arcsec").is_number() ? v.at("three_sigma_arcsec").get<double>()
                                                         : NAN) +
              "\", time-to-bound " + (std::isnan(ttb) ? std::string("never") : fmt(ttb) + " s") +
              ")";
        }
      }
      std::printf("%s\n", line.c_str());
    }
    std::printf("wrote %s/study.json, %s/study.csv", dir.c_str(), dir.c_str());
    if (pages)
      std::printf(", %s/index.html, %s/study.md and %zu plot(s)", dir.c_str(), dir.c_str(),
                  pages->files.size() - 2);
    std::printf("\n");
  }
  return strict && claim_failed ? kExitVerdictFailed : kExitOk;
}

std::vector<fs::path> sweep_outputs() {
  std::vector<fs::path> outputs = study_page_outputs();
  outputs.push_back("study.json");
  outputs.push_back("study.csv");
  return outputs;
}

/// `sweep STUDY --shard I/N --out PART`: shard I's share of the (point, block) work items.
int cmd_sweep_shard(const SweepArgs& a, const Study& s) {
  const McShard shard = parse_shard(*a.shard);
  OutputGuard().input(s.base_case_path).file(a.out_dir).check();
  check_shard_out(a.out_dir, a.study_file, a.record.force);
  if (a.record.record) throw InputError("--record: a shard file is not a validation record");
  const SweepPlan plan = plan_sweep(s);
  ShardIdentity id;
  id.kind = "sweep";
  id.study_file = a.study_file;
  id.study_fingerprint = study_fingerprint(s);
  id.seed = s.seed;
  id.runs = s.runs;
  id.keep_per_run = false;
  id.items = plan.items();
  id.shard_count = shard.count;
  const auto [first, last] = shard_range(id.items, shard);
  if (!a.quiet)
    std::fprintf(stderr,
                 "platalign %s: study %s, shard %d/%d: work items [%lld, %lld) of %lld "
                 "(%zu point(s) x %d blocks)\n",
                 kVersion, s.name.c_str(), shard.index, shard.count, static_cast<long long>(first),
                 static_cast<long long>(last), static_cast<long long>(id.items), plan.valid.size(),
                 plan.blocks_per_point);
  std::int64_t next = first;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<std::optional<McPart>> parts =
      run_sweep_items(s, plan, a.threads.value_or(0),
                      [&next, last = last](int) { return next < last ? next++ : -1; });
  std::vector<std::pair<int, const McPart*>> list;
  for (std::size_t p = 0; p < parts.size(); ++p)
    if (parts[p]) list.emplace_back(static_cast<int>(p), &*parts[p]);
  write_file_atomic(a.out_dir, shard_file_bytes(id, shard.index, list));
  if (!a.quiet)
    std::printf(
        "%s: shard %d/%d, %lld work item(s) of %zu point(s) in %s s; wrote %s\n", s.name.c_str(),
        shard.index, shard.count, static_cast<long long>(last - first), list.size(),
        fmt(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()).c_str(),
        a.out_dir.c_str());
  return kExitOk;
}

/// `mpirun -np N platalign sweep STUDY`: as cmd_run_mpi, for a Monte Carlo sweep.
int cmd_sweep_mpi(const SweepArgs& a) {
  const distributed::Job& job = distributed::job();
  std::optional<Study> s;
  std::optional<Publication> pub;
  std::string dir, error;
  int status = kExitOk;
  try {
    if (a.shard)
      throw InputError(
          "--shard: a sharded sweep is not started by mpirun (the ranks share the "
          "work items themselves)");
    if (a.method == "covariance")
      throw InputError("--method covariance: no Monte Carlo to distribute; run it without mpirun");
    s = load_study(a.study_file);
    if (a.runs) s->runs = *a.runs;
    dir = a.out_dir.empty() ? default_out(s->name) : a.out_dir;
    if (job.rank == 0) {
      OutputGuard()
          .input(a.study_file)
          .input(s->base_case_path)
          .folder(dir, sweep_outputs())
          .check();
      pub.emplace(dir, sweep_outputs(), publish_options(a.record));
    }
  } catch (const InputError& e) {
    status = kExitBadInput;
    error = e.what();
  } catch (const std::exception& e) {  // every rank reaches the agreement below
    status = kExitInternal;
    error = std::string("internal error: ") + e.what();
  }
  if (const int all = agree_on_setup(status, error)) return all;
  distributed::check_same(study_fingerprint(*s) ^ fnv1a64(std::string(kVersion) + kGitRevision),
                          "study " + a.study_file + " (with its base case, runs, seed and build)");
  if (job.rank == 0 && !a.quiet)
    std::fprintf(stderr,
                 "platalign %s: study %s, %zu point(s) x %d runs, seed %llu, %d MPI ranks\n",
                 kVersion, s->name.c_str(), study_points(*s).size(), s->runs,
                 static_cast<unsigned long long>(s->seed), job.size);
  const std::optional<SweepResult> r = or_abort_job(
      [&] { return distributed::run_sweep(*s, monte_carlo_method(), a.threads.value_or(0)); },
      "the sweep");
  if (job.rank != 0) return kExitOk;
  return publish_sweep(*s, *r, dir, *pub, a.html, a.quiet, a.strict);
}

}  // namespace

int cmd_merge_sweep(const MergeArgs& a, const std::vector<const ShardFile*>& ordered) {
  const ShardIdentity& id = ordered.front()->id;
  Study s = [&] {
    try {
      return load_study(id.study_file);
    } catch (const InputError& e) {
      throw InputError(ordered.front()->path + ": /identity/study_file: " + e.what());
    }
  }();
  s.runs = id.runs;
  const std::string dir = a.out_dir.empty() ? default_out(s.name) : a.out_dir;
  // Every shard read and checked, and the output folder accepted, before the merge.
  OutputGuard()
      .inputs(a.parts)
      .input(id.study_file)
      .input(s.base_case_path)
      .folder(dir, sweep_outputs())
      .check();
  Publication pub(dir, sweep_outputs(), publish_options(a.record));
  const auto t0 = std::chrono::steady_clock::now();
  const SweepPlan plan = plan_sweep(s);
  // Each point finished as soon as its blocks are in.
  std::vector<json> results(plan.points.size());
  std::vector<double> wall(plan.points.size(), 0.0);
  merge_sweep_shards(ordered, s, plan, [&](int point, McPart&& part) {
    const auto i = static_cast<std::size_t>(point);
    results[i] =
        finish_sweep_point(s, monte_carlo_method(), plan, point, std::move(part), &wall[i]);
  });
  SweepLayout layout;
  layout.shards = static_cast<int>(ordered.size());
  layout.threads_per_point = resolved_threads(a.threads.value_or(0));
  for (const ShardFile* f : ordered) layout.wall_s += f->wall_s;
  layout.wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const SweepResult r =
      finish_sweep(s, monte_carlo_method(), plan, std::move(results), wall, layout);
  if (!a.quiet)
    std::fprintf(stderr, "platalign %s: study %s, merged from %zu shards\n", kVersion,
                 s.name.c_str(), ordered.size());
  return publish_sweep(s, r, dir, pub, a.html, a.quiet, a.strict);
}

int cmd_sweep(const SweepArgs& a) {
  if (distributed::job().mpi) return cmd_sweep_mpi(a);
  Study s = load_study(a.study_file);  // every study-file mistake: exit 2, nothing written
  if (a.runs) s.runs = *a.runs;
  if (a.shard) {
    if (a.method == "covariance")
      throw InputError("--shard: the covariance method has no runs to share out");
    return cmd_sweep_shard(a, s);
  }
  if (a.method == "covariance") {
    // The linear covariance analysis replays the 9-state filter: an augmented base case
    // whose study does not vary /fine/augment has no point it could analyse.
    const nlohmann::json& aug =
        s.base_echo.contains("fine") && s.base_echo["fine"].contains("augment")
            ? s.base_echo["fine"]["augment"]
            : nlohmann::json::array();
    const bool varied = std::any_of(s.axes.begin(), s.axes.end(), [](const auto& ax) {
      return ax.key.rfind("/fine/augment", 0) == 0 || ax.key == "/fine";
    });
    if (aug.is_array() && !aug.empty() && !varied)
      throw InputError(s.base_case_path.string() +
                       ": /fine/augment: --method covariance replays the 9-state filter only "
                       "(docs/algorithm.md §11); sweep an augmented case by Monte Carlo");
  }
  const SweepMethod method = a.method == "covariance" ? covariance_method() : monte_carlo_method();
  const std::string dir = a.out_dir.empty() ? default_out(s.name) : a.out_dir;
  OutputGuard().input(a.study_file).input(s.base_case_path).folder(dir, sweep_outputs()).check();
  Publication pub(dir, sweep_outputs(), publish_options(a.record));
  SweepOptions opt;
  opt.jobs = a.jobs.value_or(0);
  opt.threads = a.threads.value_or(0);
  const std::size_t points = study_points(s).size();
  if (!a.quiet) {
    std::fprintf(stderr, "platalign %s: study %s, %zu point(s) x %d runs, seed %llu, %s%s\n",
                 kVersion, s.name.c_str(), points, s.runs, static_cast<unsigned long long>(s.seed),
                 method.id.c_str(),
                 method.id == "covariance"
                     ? " (no runs are made: the runs set the attitude sample and the NEES band)"
                     : "");
    const auto start = std::chrono::steady_clock::now();
    opt.progress = [start](int done, int total, int index, bool failed) {
      const double t =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::fprintf(stderr, "  point %d done%s (%d of %d, %.1f s)\n", index,
                   failed ? ", FAILED" : "", done, total, t);
    };
  }
  const SweepResult r = run_sweep(s, method, opt);
  return publish_sweep(s, r, dir, pub, a.html, a.quiet, a.strict);
}

namespace {

/// The console summary of a budget: per epoch and axis the full 3-sigma, the three
/// largest shares and the RSS verdict.
void print_budget_summary(const JsonReader& b) {
  std::printf("%s: error budget, %zu sources, %zu Monte Carlos of %lld runs (seed %llu), %s s\n",
              b.text("/case/name").c_str(), b.size("/sources"), b.size("/monte_carlos"),
              b.integer("/runs"), static_cast<unsigned long long>(b.uint64("/seed")),
              fmt(b.number("/performance/wall_s"), 3).c_str());
  if (b.integer("/failed_runs_total") > 0)
    std::printf("  %lld failed runs in all (the statistics are over the successful runs)\n",
                b.integer("/failed_runs_total"));
  for (std::size_t e = 0; e < b.size("/evaluations"); ++e) {
    const std::string p = json_child("/evaluations", e);
    std::printf("  %s at %s s:\n", b.text(p + "/phase").c_str(), fmt(b.number(p + "/t_s")).c_str());
    for (const char* axis : {"alpha", "beta", "gamma"}) {
      const std::string ax = p + "/axes/" + axis;
      std::vector<std::pair<double, std::string>> shares;
      for (std::size_t i = 0; i < b.size(ax + "/terms"); ++i) {
        const std::string t = json_child(ax + "/terms", i);
        const double s = b.number_or_nan(t + "/share");
        shares.emplace_back(std::isfinite(s) ? s : -1.0,
                            b.text(t + "/source") + " " +
                                fmt(b.number_or_nan(t + "/alone_three_sigma_arcsec")) + "\" (" +
                                fmt(100.0 * s, 3) + " %)");
      }
      std::stable_sort(shares.begin(), shares.end(),
                       [](const auto& x, const auto& y) { return x.first > y.first; });
      std::string top;
      for (std::size_t i = 0; i < shares.size() && i < 3; ++i)
        top += (i ? ", " : "") + shares[i].second;
      std::printf(
          "    %-5s full 3sigma %s\" RSS/full %s (%s); top: %s\n", axis,
          fmt(b.number_or_nan(ax + "/full/three_sigma_arcsec")).c_str(),
          fmt(b.number_or_nan(ax + "/rss_ratio")).c_str(),
          b.at(ax + "/linear").is_boolean() && b.boolean(ax + "/linear") ? "linear" : "NOT linear",
          top.c_str());
    }
  }
}

}  // namespace

int cmd_budget(const BudgetArgs& a) {
  const Case c = load_with_overrides(a.case_file, a.seed, a.runs);
  check_memory(c, a.case_file, false);
  const std::size_t n_sources = budget_sources(c, a.keep, a.case_file).size();
  const std::string dir = a.out_dir.empty() ? default_out(c.name + "-budget") : a.out_dir;
  std::vector<fs::path> outputs = budget_page_outputs();
  outputs.push_back("budget.json");
  outputs.push_back("budget.csv");
  OutputGuard().input(a.case_file).folder(dir, outputs).check();
  Publication pub(dir, outputs, publish_options(a.record));
  BudgetOptions opt;
  opt.runs = c.monte_carlo.runs;
  opt.seed = c.monte_carlo.seed;
  opt.threads = a.threads.value_or(0);
  opt.case_file = a.case_file;
  opt.keep = a.keep;
  if (!a.quiet) {
    std::fprintf(stderr, "platalign %s: budget of %s, %zu sources, %d runs each, seed %llu\n",
                 kVersion, c.name.c_str(), n_sources, opt.runs,
                 static_cast<unsigned long long>(opt.seed));
    opt.progress = [](int done, int total, const std::string& label, double wall_s) {
      std::fprintf(stderr, "  [%d/%d] %s: %.2f s\n", done, total, label.c_str(), wall_s);
    };
    opt.covariance_progress = [](const std::string& label, double wall_s) {
      std::fprintf(stderr, "  [covariance] %s: %.3f s\n", label.c_str(), wall_s);
    };
  }
  const json budget = build_budget(c, opt);
  write_file_atomic((pub.dir() / "budget.json").string(), budget.dump(1) + "\n");
  write_file_atomic((pub.dir() / "budget.csv").string(), budget_csv(budget));
  const auto pages = publish_with_pages(
      pub, a.html, budget_page_outputs(), [&] { return build_budget_pages(pub.dir()); },
      "budget.json and budget.csv");
  if (!a.quiet) {
    print_budget_summary(JsonReader(budget, "budget.json"));
    std::printf("wrote %s/budget.json, %s/budget.csv%s\n", dir.c_str(), dir.c_str(),
                pages ? (", " + dir + "/index.html, " + dir + "/budget.md and plots").c_str() : "");
  }
  return kExitOk;
}

int cmd_observability(const ObservabilityArgs& a) {
  std::vector<Case> cases;
  for (const std::string& f : a.case_files) cases.push_back(load_case(f));
  const std::string dir =
      a.out_dir.empty() ? default_out(cases.front().name + "-observability") : a.out_dir;
  std::vector<fs::path> outputs = observability_page_outputs();
  outputs.push_back("observability.json");
  outputs.push_back("observability.csv");
  OutputGuard().inputs(a.case_files).folder(dir, outputs).check();
  Publication pub(dir, outputs, publish_options(a.record));
  std::vector<ObservabilityCase> analysed;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    ObservabilityCase oc;
    oc.c = &cases[i];
    oc.file = a.case_files[i];
    try {
      oc.model = observability_model(cases[i]);
    } catch (const std::invalid_argument& e) {  // a case the linearisation does not cover
      throw CaseError(a.case_files[i] + ": " + e.what());
    }
    try {
      oc.result = analyse_observability(oc.model);
    } catch (const std::invalid_argument& e) {  // a zero prior sigma: the state is known exactly
      throw CaseError(a.case_files[i] + ": /fine/P0: " + e.what() +
                      " (the analysis weighs the measurements against each state's prior)");
    }
    oc.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    analysed.push_back(std::move(oc));
  }
  const json doc = observability_document(analysed);
  write_file_atomic((pub.dir() / "observability.json").string(), doc.dump(1) + "\n");
  write_file_atomic((pub.dir() / "observability.csv").string(), observability_csv(doc));
  publish_with_pages(
      pub, a.html, observability_page_outputs(),
      [&] { return build_observability_pages(pub.dir()); },
      "observability.json and observability.csv");
  if (!a.quiet) {
    for (const ObservabilityCase& oc : analysed) {
      const ObservabilityResult& r = oc.result;
      std::printf(
          "%s (%s): structural rank %d of %d, %d directions observable (lambda >= 1) in "
          "%.0f s of fine alignment\n",
          oc.c->name.c_str(), describe_schedule(oc.c->fine_schedule).c_str(), r.structural_rank,
          oc.model.states(), r.observable_directions,
          r.t_s.empty() ? 0.0 : r.t_s.back() - oc.model.t0_s);
      for (auto it = r.directions.rbegin(); it != r.directions.rend(); ++it) {
        if (it->lambda >= kObservableInformationRatio) break;
        std::printf("  not observable: %s (lambda %s, sigma kept %s of the prior)\n",
                    it->name.c_str(), format_number(it->lambda, 3).c_str(),
                    format_number(it->sigma_ratio, 3).c_str());
      }
    }
    std::printf(
        "wrote %s/observability.json, %s/observability.csv%s\n", dir.c_str(), dir.c_str(),
        a.html ? (", " + dir + "/index.html, " + dir + "/observability.md and plots").c_str() : "");
  }
  return kExitOk;
}

int cmd_design(const DesignArgs& a) {
  const Case c = load_with_overrides(a.case_file, a.seed, a.runs);
  const json base_doc = load_json_file(a.case_file, "case").doc();
  const std::string dir = a.out_dir.empty() ? default_out(c.name + "-design") : a.out_dir;
  std::vector<fs::path> outputs = design_page_outputs();
  outputs.push_back("design.json");
  outputs.push_back("designed_case.json");
  OutputGuard().input(a.case_file).folder(dir, outputs).check();
  Publication pub(dir, outputs, publish_options(a.record));
  DesignOptions opt;
  opt.max_rate_deg_per_s = a.max_rate_deg_per_s;
  opt.confirm_runs = c.monte_carlo.runs;
  opt.seed = c.monte_carlo.seed;
  opt.threads = a.threads.value_or(0);
  opt.case_file = a.case_file;
  if (!a.quiet) {
    std::fprintf(stderr, "platalign %s: schedule design for %s within %s deg/s\n", kVersion,
                 c.name.c_str(), fmt(a.max_rate_deg_per_s).c_str());
    opt.progress = [](const std::string& stage, int done, int total) {
      if (done == total || done % 50 == 0 || stage == "confirm")
        std::fprintf(stderr, "  %s: %d/%d\n", stage.c_str(), done, total);
    };
  }
  const json design = design_schedule(base_doc, opt);
  write_file_atomic((pub.dir() / "design.json").string(), design.dump(1) + "\n");
  write_file_atomic((pub.dir() / "designed_case.json").string(),
                    designed_case(base_doc, design).dump(2) + "\n");
  publish_with_pages(
      pub, a.html, design_page_outputs(), [&] { return build_design_pages(pub.dir()); },
      "design.json and designed_case.json");
  if (!a.quiet) {
    auto line = [&](const char* role, const json& cand) {
      const json& t = cand.at("time_to_bound_s");
      std::printf("  %s: %s, fine claims by %s\n", role,
                  cand.at("label").get<std::string>().c_str(),
                  t.is_null() ? "never" : (fmt(t.get<double>()) + " s").c_str());
    };
    std::printf("%s: %d candidates within %s deg/s (covariance analysis)\n", c.name.c_str(),
                design.at("family").at("candidates").get<int>(), fmt(a.max_rate_deg_per_s).c_str());
    if (design.at("best").at("time_to_bound_s").is_null())
      std::printf(
          "  no candidate meets every fine claim; the closest (smallest margin / bound "
          "%s):\n",
          design.at("best").at("min_relative_margin").is_number()
              ? fmt(design.at("best").at("min_relative_margin").get<double>()).c_str()
              : "n/a: every candidate failed");
    line("designed", design.at("best"));
    line("own     ", design.at("own"));
    for (const char* which : {"best", "own"}) {
      if (!design.at("confirmation").contains(which)) continue;
      const json& m = design.at("confirmation").at(which);
      std::printf("  Monte Carlo (%s, %d runs, %d failed):", which,
                  m.at("runs").at("requested").get<int>(), m.at("runs").at("failed").get<int>());
      for (const json& v : m.at("verdicts"))
        std::printf(" %s %s;", v.at("id").get<std::string>().c_str(),
                    v.at("verdict").get<std::string>().c_str());
      std::printf("\n");
    }
    std::printf(
        "wrote %s/design.json, %s/designed_case.json%s\n", dir.c_str(), dir.c_str(),
        a.html ? (", " + dir + "/index.html, " + dir + "/design.md and plots").c_str() : "");
  }
  return kExitOk;
}

int cmd_expand(const std::string& case_file) {
  const Case c = load_case(case_file);
  const std::string text = c.echo.dump(2) + "\n";
  if (std::fwrite(text.data(), 1, text.size(), stdout) != text.size() || std::fflush(stdout) != 0)
    throw std::runtime_error("cannot write the expanded case to standard output");
  std::fprintf(stderr, "%s: filter tuning (%s)\n", c.name.c_str(),
               c.grade.empty() ? "no grade preset" : ("grade " + c.grade).c_str());
  for (const TuningEntry& e : c.tuning)
    std::fprintf(
        stderr, "  %-40s %12s %-12s %s\n", e.key.c_str(), fmt(e.used).c_str(), e.unit.c_str(),
        e.from_sensors ? "from_sensors" : ("explicit; truth model " + fmt(e.truth_model)).c_str());
  for (const std::string& w : tuning_warnings(c))
    std::fprintf(stderr, "  warning, filter tuning: %s\n", w.c_str());
  return kExitOk;
}

int cmd_schema(const SchemaArgs& a) {
  const std::string text = a.json_schema ? case_json_schema_text()
                           : a.markdown  ? case_reference_markdown()
                                         : case_reference_text();
  // A full disk or a closed pipe is an I/O failure, not a silent success.
  if (std::fwrite(text.data(), 1, text.size(), stdout) != text.size() || std::fflush(stdout) != 0)
    throw std::runtime_error("cannot write the case reference to standard output");
  return kExitOk;
}

}  // namespace platalign::cli
