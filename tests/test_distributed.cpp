#define BOOST_TEST_MODULE distributed
// The distributed paths end to end, through the executable (label `distributed`): shards
// and `merge` against the single-process `run`, the merge's refusals, and with the MPI
// backend (PLATALIGN_TEST_MPIEXEC: the build has it) `mpirun -np 1, 2, 3` against the
// single-process run, bad input under mpirun, and a rank killed in the middle.
#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/run_cli.hpp"
#include "support/temp_dir.hpp"

using nlohmann::json;
using platalign::test::CliResult;
using platalign::test::run_cli;
using platalign::test::run_shell;
using platalign::test::TempDir;
namespace fs = std::filesystem;

namespace {

/// A short baseline case (10 s coarse + 40 s fine) of `runs` runs in dir/short.json.
std::string short_case(const TempDir& dir, int runs = 100) {
  const json doc = {
      {"schema", "platalign-case/1"},
      {"name", "distributed-test"},
      {"site", {{"latitude_deg", 28.2}, {"longitude_deg", 112.9}, {"height_m", 50.0}}},
      {"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 50.0}}},
      {"monte_carlo", {{"runs", runs}, {"seed", 314}}}};
  return dir.write("short.json", doc.dump(1));
}

/// A study of 6 points over dir/short.json (40 runs each): coarse window x solver, with a
/// window out of range (two points that fail before any run).
std::string small_study(const TempDir& dir) {
  short_case(dir);
  return dir.write("study.json", R"({"schema": "platalign-study/1", "name": "distributed-study",
      "base_case": "short.json",
      "axes": [{"key": "/timing/coarse_duration_s", "values": [8, 10, -1]},
               {"key": "/coarse/solver", "values": ["paper", "triad"]}],
      "combine": "grid", "runs": 40})");
}

/// study.json of a folder without /performance and /generated_utc.
json comparable_study(const fs::path& dir) {
  std::ifstream in(dir / "study.json");
  json r = json::parse(in);
  r.erase("performance");
  r.erase("generated_utc");
  return r;
}

/// report.json of a folder without what depends on the machine, the process layout and the
/// time of writing.
json comparable_report(const fs::path& dir) {
  std::ifstream in(dir / "report.json");
  json r = json::parse(in);
  r.erase("performance");
  r.erase("generated_utc");
  return r;
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

/// A message for a failed comparison: the first top-level key that differs.
std::string first_difference(const json& a, const json& b) {
  for (const auto& [key, value] : a.items())
    if (!b.contains(key) || b.at(key) != value) return "/" + key;
  return a.size() == b.size() ? "" : "(key count)";
}

}  // namespace

// `run --shard I/N` for N = 1, 2, 3 and 9 (more shards than the 7 blocks: empty shards),
// merged in a shuffled order: the single-process report, bit for bit, pages included.
BOOST_AUTO_TEST_CASE(shards_merge_to_the_single_process_report) {
  const TempDir dir;
  const std::string c = short_case(dir);
  const fs::path whole = dir.path / "whole";
  BOOST_REQUIRE(run_cli("run " + c + " --quiet --threads 2 --out " + whole.string()).status == 0);
  const json want = comparable_report(whole);
  BOOST_TEST(want.size() > 10u);
  for (const int n : {1, 2, 3, 9}) {
    std::string parts;
    for (int i = n - 1; i >= 0; --i) {
      const std::string part = (dir.path / ("part" + std::to_string(i))).string();
      const CliResult r = run_cli("run " + c + " --quiet --threads 1 --shard " + std::to_string(i) +
                                  "/" + std::to_string(n) + " --out " + part);
      BOOST_REQUIRE_MESSAGE(r.status == 0, r.output);
      parts += " " + part;
    }
    const fs::path merged = dir.path / ("merged" + std::to_string(n));
    const CliResult m = run_cli("merge" + parts + " --quiet --out " + merged.string());
    BOOST_REQUIRE_MESSAGE(m.status == 0, m.output);
    const json got = comparable_report(merged);
    BOOST_TEST(got == want, n << " shards: " << first_difference(want, got));
    BOOST_TEST(fs::exists(merged / "index.html"));
    std::ifstream in(merged / "report.json");
    BOOST_TEST(json::parse(in).at("performance").at("shards") == n);
    for (int i = 0; i < n; ++i) fs::remove(dir.path / ("part" + std::to_string(i)));
  }
  // Another seed: another report (the comparison can fail).
  const std::string p0 = (dir.path / "s0").string(), p1 = (dir.path / "s1").string();
  BOOST_REQUIRE(run_cli("run " + c + " --quiet --seed 315 --shard 0/2 --out " + p0).status == 0);
  BOOST_REQUIRE(run_cli("run " + c + " --quiet --seed 315 --shard 1/2 --out " + p1).status == 0);
  BOOST_REQUIRE(run_cli("merge " + p0 + " " + p1 + " --quiet --no-html --out " +
                        (dir.path / "other").string())
                    .status == 0);
  BOOST_TEST(comparable_report(dir.path / "other") != want);
}

// `sweep --shard I/N` for N = 2 and 5 (the work items of 4 points x 3 blocks split across
// points), merged: the single-process study bit for bit, failed points included; a sweep's
// shard does not merge with a run's.
BOOST_AUTO_TEST_CASE(sweep_shards_merge_to_the_single_process_study) {
  const TempDir dir;
  const std::string study = small_study(dir);
  const fs::path whole = dir.path / "whole";
  BOOST_REQUIRE(run_cli("sweep " + study + " --quiet --no-html --out " + whole.string()).status ==
                0);
  const json want = comparable_study(whole);
  BOOST_TEST(want.at("summary").at("failed") == 2);
  for (const int n : {2, 5}) {
    std::string parts;
    for (int i = 0; i < n; ++i) {
      const std::string part =
          (dir.path / ("sp" + std::to_string(n) + "_" + std::to_string(i))).string();
      const CliResult r = run_cli("sweep " + study + " --quiet --threads 2 --shard " +
                                  std::to_string(i) + "/" + std::to_string(n) + " --out " + part);
      BOOST_REQUIRE_MESSAGE(r.status == 0, r.output);
      parts += " " + part;
    }
    const fs::path merged = dir.path / ("merged" + std::to_string(n));
    const CliResult m = run_cli("merge" + parts + " --quiet --no-html --out " + merged.string());
    BOOST_REQUIRE_MESSAGE(m.status == 0, m.output);
    const json got = comparable_study(merged);
    BOOST_TEST(got == want, n << " shards: " << first_difference(want, got));
  }
  const std::string run_part = (dir.path / "run_part").string();
  BOOST_REQUIRE(run_cli("run " + (dir.path / "short.json").string() +
                        " --quiet --shard 0/2 --out " + run_part)
                    .status == 0);
  const CliResult mixed = run_cli("merge " + (dir.path / "sp2_0").string() + " " + run_part +
                                  " --out " + (dir.path / "mixed").string());
  BOOST_TEST(mixed.status == 2, mixed.output);
  BOOST_TEST(contains(mixed.output, "/identity/kind"), mixed.output);
  BOOST_TEST(!fs::exists(dir.path / "mixed"));
}

// What merge refuses, exit 2 with the file and the field named and nothing written: a
// shard missing, a shard twice, a shard of another seed, a file that is not a shard.
// Bad --shard values are refused before any work.
BOOST_AUTO_TEST_CASE(merge_and_shard_refusals) {
  const TempDir dir;
  const std::string c = short_case(dir, 40);
  std::string p[3];
  for (int i = 0; i < 3; ++i) {
    p[i] = (dir.path / ("p" + std::to_string(i))).string();
    BOOST_REQUIRE(
        run_cli("run " + c + " --quiet --shard " + std::to_string(i) + "/3 --out " + p[i]).status ==
        0);
  }
  const std::string seed = (dir.path / "seed").string();
  BOOST_REQUIRE(run_cli("run " + c + " --quiet --seed 9 --shard 1/3 --out " + seed).status == 0);
  const fs::path out = dir.path / "out";
  struct Refusal {
    std::string args, expected;
  };
  const Refusal refusals[] = {
      {p[0] + " " + p[2], "missing (shard 1)"},
      {p[0] + " " + p[1] + " " + p[1] + " " + p[2], "/shard_index: shard 1/3 is given twice"},
      {p[0] + " " + seed + " " + p[2], seed + ": /identity/seed"},
      {p[0] + " " + c, c + ": not a shard file"},
  };
  for (const Refusal& r : refusals) {
    const CliResult m = run_cli("merge " + r.args + " --out " + out.string());
    BOOST_TEST(m.status == 2, r.args << ": " << m.output);
    BOOST_TEST(contains(m.output, r.expected), m.output);
    BOOST_TEST(!fs::exists(out));
  }
  for (const std::string shard : {"3/3", "-1/3", "1/0", "x", "1/2/3", "1/", "' 1/2'", "+1/2",
                                  "'1/ 2'", "''", "4294967297/2"}) {
    const CliResult r =
        run_cli("run " + c + " --quiet --shard " + shard + " --out " + (dir.path / "bad").string());
    BOOST_TEST(r.status == 2, shard << ": " << r.output);
    BOOST_TEST(contains(r.output, "--shard"), r.output);
    BOOST_TEST(!fs::exists(dir.path / "bad"));
  }
  const CliResult self = run_cli("run " + c + " --quiet --shard 0/2 --out " + c);
  BOOST_TEST(self.status == 2, self.output);
  BOOST_TEST(contains(self.output, "is the input file itself"), self.output);
  BOOST_TEST(contains(platalign::test::slurp(c), "distributed-test"));  // untouched
  const CliResult no_out = run_cli("run " + c + " --quiet --shard 0/2");
  BOOST_TEST(no_out.status == 2);
  BOOST_TEST(contains(no_out.output, "--out PART"), no_out.output);
  BOOST_TEST(run_cli("merge " + p[0] + " " + p[1] + " " + p[2] + " --quiet --no-html --out " +
                     out.string())
                 .status == 0);  // the refusals were the changes'
}

#ifdef PLATALIGN_TEST_MPIEXEC

namespace {

/// `mpirun --oversubscribe -np N platalign ARGS` (Open MPI: may run as root in CI, the
/// environment of the test allows it).
CliResult mpirun(int ranks, const std::string& args) {
  return run_shell(std::string(PLATALIGN_TEST_MPIEXEC) + " --oversubscribe -np " +
                   std::to_string(ranks) + " " + platalign::test::cli_path() + " " + args);
}

}  // namespace

// mpirun -np 1, 2, 3 (ranks of 1 and 2 threads): the single-process report bit for bit,
// the rank count recorded.
BOOST_AUTO_TEST_CASE(mpi_ranks_give_the_single_process_report) {
  const TempDir dir;
  const std::string c = short_case(dir, 150);
  const fs::path whole = dir.path / "whole";
  BOOST_REQUIRE(
      run_cli("run " + c + " --quiet --no-html --threads 1 --out " + whole.string()).status == 0);
  const json want = comparable_report(whole);
  for (const int n : {1, 2, 3}) {
    const fs::path out = dir.path / ("mpi" + std::to_string(n));
    const CliResult r = mpirun(n, "run " + c + " --no-html --threads " + std::to_string(1 + n % 2) +
                                      " --out " + out.string());
    BOOST_REQUIRE_MESSAGE(r.status == 0, r.output);
    BOOST_TEST(contains(r.output, std::to_string(n) + " MPI ranks"), r.output);
    const json got = comparable_report(out);
    BOOST_TEST(got == want, n << " ranks: " << first_difference(want, got));
    std::ifstream in(out / "report.json");
    BOOST_TEST(json::parse(in).at("performance").at("mpi_ranks") == n);
  }
}

// mpirun -np 1, 2, 3 sweep: the single-process study bit for bit (the items of a point
// spread over ranks, failed points included), the rank count recorded.
BOOST_AUTO_TEST_CASE(mpi_sweep_gives_the_single_process_study) {
  const TempDir dir;
  const std::string study = small_study(dir);
  const fs::path whole = dir.path / "whole";
  BOOST_REQUIRE(run_cli("sweep " + study + " --quiet --no-html --out " + whole.string()).status ==
                0);
  const json want = comparable_study(whole);
  for (const int n : {1, 2, 3}) {
    const fs::path out = dir.path / ("mpi" + std::to_string(n));
    const CliResult r =
        mpirun(n, "sweep " + study + " --no-html --threads 1 --out " + out.string());
    BOOST_REQUIRE_MESSAGE(r.status == 0, r.output);
    const json got = comparable_study(out);
    BOOST_TEST(got == want, n << " ranks: " << first_difference(want, got));
    std::ifstream in(out / "study.json");
    BOOST_TEST(json::parse(in).at("performance").at("mpi_ranks") == n);
  }
}

// Bad input under mpirun: exit 2, the message once (rank 0's), nothing written; a command
// that is not distributed is refused rather than run once per rank.
BOOST_AUTO_TEST_CASE(mpi_bad_input_stops_every_rank_before_work) {
  const TempDir dir;
  const std::string bad = dir.write("bad.json", R"({"schema": "platalign-case/1", "name": "b",
      "site": {"latitude_deg": 28.2, "longitude_deg": 112.9, "height_m": 50.0},
      "monte_carlo": {"runs": -5}})");
  const fs::path out = dir.path / "out";
  const CliResult r = mpirun(3, "run " + bad + " --out " + out.string());
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(contains(r.output, "/monte_carlo/runs"), r.output);
  const auto first = r.output.find("/monte_carlo/runs");
  BOOST_TEST(r.output.find("/monte_carlo/runs", first + 1) == std::string::npos, r.output);
  BOOST_TEST(!fs::exists(out));
  const CliResult one = mpirun(2, "run-one " + short_case(dir) + " --out " + out.string());
  BOOST_TEST(one.status == 2, one.output);
  BOOST_TEST(contains(one.output, "only `run` and `sweep` are"), one.output);
  BOOST_TEST(!fs::exists(out));
}

// A rank whose command line fails (its case file missing on its node) exits before MPI
// starts: the launcher stops the job instead of leaving the others waiting in a collective;
// nothing is published.
BOOST_AUTO_TEST_CASE(a_rank_whose_command_line_fails_stops_the_job) {
  const TempDir dir;
  const std::string c = short_case(dir);
  const fs::path out = dir.path / "out";
  const CliResult r =
      run_shell("timeout -k 5 120 " + std::string(PLATALIGN_TEST_MPIEXEC) +
                " --oversubscribe -np 1 " + platalign::test::cli_path() + " run " + c + " --out " +
                out.string() + " : -np 1 " + platalign::test::cli_path() + " run " +
                (dir.path / "absent.json").string() + " --out " + out.string());
  BOOST_TEST(r.status != 0, r.output);
  BOOST_TEST(r.status != 124, "the job hung: " << r.output);
  BOOST_TEST(contains(r.output, "absent.json"), r.output);
  BOOST_TEST(!fs::exists(out / "report.json"));
}

// A rank killed (SIGKILL) in the middle of the Monte Carlo: the job exits non-zero, the
// launcher names the rank, rank 0 names the work items in flight (the killed rank's among
// them), and no report is published.
BOOST_AUTO_TEST_CASE(a_killed_rank_fails_the_job_and_publishes_nothing) {
  const TempDir dir;
  const std::string c = short_case(dir, 40000);
  const fs::path out = dir.path / "killed";
  const std::string log = (dir.path / "log").string();
  // Start the job, wait until its Monte Carlo runs (rank 0's start line), let it work a
  // second, then SIGKILL the process whose Open MPI rank is 1.
  const std::string script =
      "( " + std::string(PLATALIGN_TEST_MPIEXEC) + " --oversubscribe -np 3 " +
      platalign::test::cli_path() + " run " + c + " --threads 1 --no-html --out " + out.string() +
      " > " + log + " 2>&1; echo \"exit $?\" >> " + log + " ) & " +
      "for i in $(seq 1 300); do grep -q 'MPI ranks' " + log +
      " 2>/dev/null && break; sleep 0.1; done; " + "sleep 1; for p in $(pgrep -f 'run " + c +
      "'); do " +
      "if tr '\\0' '\\n' < /proc/$p/environ 2>/dev/null | grep -qx OMPI_COMM_WORLD_RANK=1; then "
      "kill -9 $p; fi; done; wait; cat " +
      log;
  const CliResult r = run_shell(script);
  BOOST_TEST(!contains(r.output, "exit 0"), r.output);
  BOOST_TEST(contains(r.output, "exit "), r.output);
  BOOST_TEST(contains(r.output, "rank 1"), r.output);
  BOOST_TEST(contains(r.output, "signal 9"), r.output);
  BOOST_TEST(contains(r.output, "work items in flight"), r.output);
  BOOST_TEST(contains(r.output, "rank 1 block "), r.output);
  BOOST_TEST(!fs::exists(out / "report.json"));
}

#endif
