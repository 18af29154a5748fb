#define BOOST_TEST_MODULE cli
// The `platalign` executable end to end: exit codes (0 ok, 1 verdict failed, 2 bad input,
// 3 internal error), one message naming the file and key path, no half-written output.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

#include "case_reference.hpp"
#include "support/run_cli.hpp"
#include "support/temp_dir.hpp"
#include "support/xml_check.hpp"
#include "version.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using platalign::test::CliResult;
using platalign::test::run_cli;
using platalign::test::slurp;
using platalign::test::TempDir;

json short_case() {
  return {{"name", "cli_short"},
          {"site", {{"latitude_deg", 28.2}, {"longitude_deg", 112.9}}},
          {"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 40.0}}},
          {"claims",
           {{{"id", "fine_azimuth"},
             {"phase", "fine"},
             {"quantity", "azimuth"},
             {"bound_arcsec", 2000.0},
             {"by_time_s", 40.0}}}},
          {"monte_carlo", {{"seed", 3}, {"runs", 8}}}};
}

/// A bad case: exit 2, the key path named, and nothing written to --out.
void expect_rejected(const json& doc, const std::string& key_path) {
  TempDir d;
  const std::string file = d.write("case.json", doc.dump());
  const fs::path out = d.path / "out";
  const CliResult r = run_cli("run " + file + " --out " + out.string() + " --quiet");
  BOOST_TEST(r.status == 2, "exit status " << r.status << " for " << key_path << ": " << r.output);
  BOOST_TEST(r.output.find(key_path) != std::string::npos,
             "message does not name " << key_path << ": " << r.output);
  BOOST_TEST(r.output.find(file) != std::string::npos,
             "message does not name the file: " << r.output);
  BOOST_TEST(!fs::exists(out), "output written for a rejected case");
}

}  // namespace

BOOST_AUTO_TEST_CASE(version_and_help) {
  const CliResult v = run_cli("--version");
  BOOST_TEST(v.status == 0);
  // The semantic version of CMakeLists.txt project() and the git revision built.
  BOOST_TEST(v.output == "platalign " + std::string(platalign::kProjectVersion) + " (git " +
                             platalign::kGitRevision + ")\n");
  BOOST_TEST(
      std::regex_match(
          v.output,
          std::regex(R"(platalign \d+\.\d+\.\d+ \(git ([0-9a-f]{7,}(-dirty)?|unknown)\)\n)")),
      v.output);
  const CliResult h = run_cli("run --help");
  BOOST_TEST(h.status == 0);
  BOOST_TEST(h.output.find("--runs") != std::string::npos);
  const CliResult none = run_cli("");
  BOOST_TEST(none.status == 2);  // a subcommand is required
  const CliResult bad = run_cli("run --no-such-option x");
  BOOST_TEST(bad.status == 2);
}

// `platalign schema` prints every case key, then its type, unit, range and default on
// one line and its meaning; --markdown and --json-schema print the committed files.
BOOST_AUTO_TEST_CASE(schema_prints_every_case_key) {
  const CliResult t = run_cli("schema");
  BOOST_TEST(t.status == 0, t.output);
  std::istringstream lines(t.output);
  std::map<std::string, std::string> facts;  // key -> the line after it
  for (std::string line, previous; std::getline(lines, line); previous = line)
    if (!previous.empty() && previous[0] == '/') facts[previous] = line;
  BOOST_TEST(facts.size() == platalign::case_keys().size());
  for (const platalign::CaseKey& row : platalign::case_keys()) {
    BOOST_TEST_REQUIRE(facts.count(row.key) == 1u, row.key << " not printed");
    BOOST_TEST(facts[row.key].find(platalign::case_key_type_text(row)) != std::string::npos,
               row.key << ": " << facts[row.key]);
  }
  BOOST_TEST(facts["/site/latitude_deg"] == "    number | unit deg | range [-90, 90] | required");
  BOOST_TEST(facts["/schedule/*/segment_s"] ==
             "    number | unit s | range (0, 86400] | required | preset multi_axis");
  BOOST_TEST(facts["/fine/R/sigma_ug"] ==
             "    number or \"from_sensors\" | unit ug | range (0, 100000] | default "
             "\"from_sensors\"");
  BOOST_TEST(t.output.find("\n/schedule/*/segment_s\n") != std::string::npos);

  const fs::path docs = fs::path(PLATALIGN_SOURCE_DIR) / "docs";
  const CliResult md = run_cli("schema --markdown");
  BOOST_TEST(md.status == 0);
  BOOST_TEST(md.output == slurp(docs / "case-reference.md"));
  const CliResult js = run_cli("schema --json-schema");
  BOOST_TEST(js.status == 0);
  BOOST_TEST(js.output == slurp(docs / "case.schema.json"));
  BOOST_TEST(json::parse(js.output).at("$schema") ==
             "https://json-schema.org/draft/2020-12/schema");

  BOOST_TEST(run_cli("schema --markdown --json-schema").status == 2);  // one form at a time
  BOOST_TEST(run_cli("schema cases/paper_baseline.json").status == 2);
  // Output that cannot be written is an I/O error, not a silent success.
  BOOST_TEST(
      platalign::test::run_shell(platalign::test::cli_path() + " schema > /dev/full").status == 3);
}

BOOST_AUTO_TEST_CASE(bad_cases_are_rejected_with_the_key_path) {
  json j = short_case();
  j["site"]["latitud_deg"] = 1.0;
  expect_rejected(j, "/site/latitud_deg");  // unknown key
  j = short_case();
  j["timing"]["torque_period_s"] = "0.1";
  expect_rejected(j, "/timing/torque_period_s");  // wrong type
  j = short_case();
  j["timing"]["torque_period_s"] = -0.1;
  expect_rejected(j, "/timing/torque_period_s");  // non-positive period
  j = short_case();
  j["site"]["latitude_deg"] = 90.0;
  expect_rejected(j, "/site/latitude_deg");  // pole: coarse solve singular
  j = short_case();
  j["monte_carlo"]["runs"] = 0;
  expect_rejected(j, "/monte_carlo/runs");  // non-positive run count
  j = short_case();
  j.erase("name");
  expect_rejected(j, "/name");  // missing required
}

BOOST_AUTO_TEST_CASE(malformed_json_and_bad_flags) {
  TempDir d;
  const std::string file = d.write("broken.json", "{\"name\": \"x\", ");
  const CliResult r = run_cli("run " + file + " --out " + (d.path / "o").string());
  BOOST_TEST(r.status == 2);
  BOOST_TEST(r.output.find("malformed JSON") != std::string::npos);
  BOOST_TEST(r.output.find(file) != std::string::npos);
  BOOST_TEST(!fs::exists(d.path / "o"));
  const std::string good = d.write("good.json", short_case().dump());
  const CliResult z = run_cli("run " + good + " --runs 0 --out " + (d.path / "o").string());
  BOOST_TEST(z.status == 2);
  BOOST_TEST(z.output.find("--runs") != std::string::npos);
  BOOST_TEST(!fs::exists(d.path / "o"));
}

BOOST_AUTO_TEST_CASE(run_then_check_exit_codes) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  const CliResult r = run_cli("run " + file + " --out " + (d.path / "rep").string() + " --quiet");
  BOOST_TEST(r.status == 0, r.output);
  const std::string report = (d.path / "rep" / "report.json").string();
  BOOST_REQUIRE(fs::exists(report));
  const CliResult ok = run_cli("check " + report);
  BOOST_TEST(ok.status == 0, ok.output);
  BOOST_TEST(ok.output.find("pass") != std::string::npos);
  // An impossible bound: the same data now fails the claim -> exit 1.
  json failing = short_case();
  failing["claims"][0]["bound_arcsec"] = 1e-6;
  const std::string f2 = d.write("failing.json", failing.dump());
  BOOST_TEST(run_cli("run " + f2 + " --out " + (d.path / "rep2").string() + " --quiet").status ==
             0);
  const CliResult bad = run_cli("check " + (d.path / "rep2" / "report.json").string());
  BOOST_TEST(bad.status == 1, bad.output);
  BOOST_TEST(bad.output.find("fail") != std::string::npos);
  // Not a report -> bad input.
  const std::string notrep = d.write("not_a_report.json", "{\"schema\": \"x\"}");
  BOOST_TEST(run_cli("check " + notrep).status == 2);
}

// run --method covariance: report.json alone, from the covariance analysis, with verdicts
// that `check` reads; a period-mean case is bad input naming the file, nothing written;
// an unknown method is refused.
BOOST_AUTO_TEST_CASE(run_method_covariance) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  const fs::path out = d.path / "cov";
  const CliResult r = run_cli("run " + file + " --method covariance --out " + out.string());
  BOOST_TEST(r.status == 0, r.output);
  BOOST_TEST(r.output.find("method covariance") != std::string::npos, r.output);
  BOOST_REQUIRE(fs::exists(out / "report.json"));
  BOOST_TEST(!fs::exists(out / "index.html"));
  const json rep = json::parse(slurp(out / "report.json"));
  BOOST_TEST(rep["method"] == "covariance");
  BOOST_TEST(rep["runs"]["requested"] == 0);
  BOOST_TEST(rep["covariance_analysis"]["available"] == true);
  BOOST_TEST(!rep["covariance_analysis"].contains("wall_s"));  // the machine's: /performance
  BOOST_TEST(rep["performance"]["wall_s"].get<double>() > 0.0);
  BOOST_TEST(rep["performance"]["peak_rss_mb"].get<double>() > 1.0);  // was 0: set too early
  BOOST_TEST(rep["verdicts"].size() == 1u);
  BOOST_TEST(rep["verdicts"][0]["three_sigma_arcsec"] ==
             rep["covariance_analysis"]["verdicts"][0]["three_sigma_arcsec"]);
  const CliResult ok = run_cli("check " + (out / "report.json").string());
  BOOST_TEST(ok.status == 0, ok.output);
  json pm = short_case();
  pm["accelerometer"] = {{"sample", "period_mean"}};
  const std::string f2 = d.write("pm.json", pm.dump());
  const CliResult bad =
      run_cli("run " + f2 + " --method covariance --out " + (d.path / "pm").string() + " --quiet");
  BOOST_TEST(bad.status == 2, bad.output);
  BOOST_TEST(bad.output.find(f2) != std::string::npos, bad.output);
  BOOST_TEST(!fs::exists(d.path / "pm"));
  BOOST_TEST(run_cli("run " + file + " --method bogus --quiet").status == 2);
}

/// `platalign <args>` must exit 2 with one message naming the file and every fragment.
void expect_bad_input(const std::string& args, const std::string& file,
                      const std::vector<std::string>& fragments) {
  const CliResult r = run_cli(args);
  BOOST_TEST(r.status == 2, "exit status " << r.status << " for " << args << ": " << r.output);
  BOOST_TEST(r.output.find("platalign: error: " + file + ": ") != std::string::npos,
             "file not named: " << r.output);
  for (const auto& f : fragments)
    BOOST_TEST(r.output.find(f) != std::string::npos, "'" << f << "' not in: " << r.output);
  BOOST_TEST(r.output.find("json.exception") == std::string::npos,
             "a raw nlohmann error: " << r.output);
}

BOOST_AUTO_TEST_CASE(check_names_the_missing_or_mistyped_field) {
  TempDir d;
  const std::string bare =
      d.write("bare.json", R"({"schema":"platalign-report/1","verdicts":[{"verdict":"pass"}]})");
  expect_bad_input("check " + bare, bare, {"/case: missing"});
  const json head = json::parse(
      R"({"schema":"platalign-report/1","case":{"name":"x"},"runs":{"requested":4},"seed":1})");
  json no_id = head;
  no_id["verdicts"] = json::parse(R"([{"verdict":"pass"}])");
  const std::string f1 = d.write("no_id.json", no_id.dump());
  expect_bad_input("check " + f1, f1, {"/verdicts/0/id: missing"});
  json typed = head;
  typed["verdicts"] = json::parse(R"([{"verdict":"pass","id":"a","phase":"fine","quantity":"level",
    "three_sigma_arcsec":1,"three_sigma_ci95_arcsec":[1,2],"bound_arcsec":"five","by_time_s":4,
    "margin_arcsec":4,"time_to_bound_s":null}])");
  const std::string f2 = d.write("typed.json", typed.dump());
  expect_bad_input("check " + f2, f2, {"/verdicts/0/bound_arcsec: expected a number, got string"});
  typed["verdicts"][0]["bound_arcsec"] = 5;
  typed["verdicts"][0]["verdict"] = "maybe";
  const std::string f3 = d.write("verdict.json", typed.dump());
  expect_bad_input("check " + f3, f3, {"/verdicts/0/verdict", "maybe"});
  typed["verdicts"][0]["verdict"] = "pass";
  const std::string f4 = d.write("good.json", typed.dump());
  const CliResult ok = run_cli("check " + f4);
  BOOST_TEST(ok.status == 0, ok.output);
  BOOST_TEST(ok.output.find("time-to-bound never") != std::string::npos, ok.output);
}

BOOST_AUTO_TEST_CASE(numbers_outside_double_range_are_bad_input_with_the_key) {
  TempDir d;
  std::string text = short_case().dump();
  const std::string lat = "\"latitude_deg\":28.2";
  BOOST_REQUIRE(text.find(lat) != std::string::npos);
  text.replace(text.find(lat), lat.size(), "\"latitude_deg\":1e400");
  const std::string c = d.write("huge.json", text);
  expect_bad_input("run " + c + " --out " + (d.path / "o").string() + " --quiet", c,
                   {"/site/latitude_deg: number out of double range"});
  BOOST_TEST(!fs::exists(d.path / "o"));
  const std::string r =
      d.write("report.json", R"({"schema":"platalign-report/1","case":{"name":"x"},
    "runs":{"requested":4},"seed":1,"verdicts":[{"verdict":"pass","bound_arcsec":-1e400}]})");
  expect_bad_input("check " + r, r, {"/verdicts/0/bound_arcsec: number out of double range"});
  expect_bad_input("report " + d.path.string() + " --no-plots", r,
                   {"/verdicts/0/bound_arcsec: number out of double range"});
  BOOST_TEST(!fs::exists(d.path / "index.html"));
}

BOOST_AUTO_TEST_CASE(run_one_writes_run_json_and_history_csv) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  const fs::path out = d.path / "one";
  const CliResult r = run_cli("run-one " + file + " --seed 4 --out " + out.string());
  BOOST_TEST(r.status == 0, r.output);
  std::ifstream in(out / "run.json");
  const json j = json::parse(in);
  BOOST_TEST(j["seed"].get<int>() == 4);
  BOOST_TEST(j["ok"].get<bool>());
  BOOST_TEST(j.contains("cvode"));
  BOOST_TEST(j["fine"]["t_s"].get<double>() == 40.0);
  std::ifstream csv(out / "history.csv");
  std::string header, line;
  std::getline(csv, header);
  BOOST_TEST(header.rfind("phase_id,t_s,alpha_arcsec,beta_arcsec,gamma_arcsec", 0) == 0);
  int coarse = 0, fine = 0, other = 0;  // phase_id 0 = coarse, 1 = fine
  while (std::getline(csv, line))
    (line.rfind("0,", 0) == 0 ? coarse : line.rfind("1,", 0) == 0 ? fine : other)++;
  BOOST_TEST(coarse == 20);  // every 0.5 s of the 10 s window
  BOOST_TEST(fine == 30);    // every 1 s of the 30 s fine phase
  BOOST_TEST(other == 0);
}

// Absurd physical values are bad input before any work (exit 2, key
// path, nothing written): 1e6 deg/s and segments rates included.
BOOST_AUTO_TEST_CASE(absurd_physical_values_are_bad_input) {
  json j = short_case();
  j["schedule"]["fine"] = {{"preset", "single_axis"}, {"axis", "y"}, {"rate_deg_per_s", 1e6}};
  expect_rejected(j, "/schedule/fine/rate_deg_per_s");
  j = short_case();
  j["schedule"]["fine"] = {
      {"preset", "segments"},
      {"segments", json::array({{{"duration_s", 1.0}, {"rate_deg_per_s", {0, 1e200, 0}}}})}};
  expect_rejected(j, "/schedule/fine/segments/0/rate_deg_per_s/1");
  j = short_case();
  j["accelerometer"] = {{"bias_ug", {{"mean", 1e12}}}};
  expect_rejected(j, "/accelerometer/bias_ug/mean/0");
  j = short_case();
  j["truth"] = {{"rtol", 0.5}};
  expect_rejected(j, "/truth/rtol");
}

// Class 9: a name that would resolve outside the output root is bad input; with no --out
// nothing appears in the working directory (the old code wrote ./report.json for "..").
BOOST_AUTO_TEST_CASE(case_names_are_single_safe_path_components) {
  for (const char* bad : {"..", ".", "a/b", "-x", "x y"}) {
    json j = short_case();
    j["name"] = bad;
    expect_rejected(j, "/name");
  }
  TempDir d;
  json j = short_case();
  j["name"] = "..";
  const std::string file = d.write("dotdot.json", j.dump());
  const CliResult r = run_cli("run " + file + " --quiet --no-html");
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(r.output.find(file + ": /name: ") != std::string::npos, r.output);
  BOOST_TEST(!fs::exists("report.json"), "wrote report.json into the working directory");
  BOOST_TEST(!fs::exists("reports/../report.json"));
  BOOST_TEST(!fs::exists("platalign-out/../report.json"));
}

// Class 7: a run count whose Monte Carlo cannot fit in memory is refused before any work,
// with the estimate, naming /monte_carlo/runs or --runs. The statistics stream; what grows
// is the per-run output (--per-run yes: about 360 bytes a run).
BOOST_AUTO_TEST_CASE(monte_carlo_memory_is_checked_before_any_work) {
  TempDir d;
  json j = short_case();
  j["timing"]["total_duration_s"] = 480.0;
  const std::string ok = d.write("ok.json", j.dump());
  j["monte_carlo"]["runs"] = 10000000;  // per-run output of about 3.6 GB
  const std::string file = d.write("huge.json", j.dump());
  const fs::path out = d.path / "out";
  ::setenv("PLATALIGN_MAX_MEMORY_MB", "1024", 1);
  const CliResult r = run_cli("run " + file + " --per-run yes --out " + out.string() + " --quiet");
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(r.output.find(file + ": /monte_carlo/runs: 10000000 runs need an estimated ") !=
                 std::string::npos,
             r.output);
  BOOST_TEST(!fs::exists(out));
  const CliResult o =
      run_cli("run " + ok + " --runs 10000000 --per-run yes --out " + out.string() + " --quiet");
  ::unsetenv("PLATALIGN_MAX_MEMORY_MB");
  BOOST_TEST(o.status == 2, o.output);
  BOOST_TEST(o.output.find("--runs: 10000000 runs need an estimated ") != std::string::npos,
             o.output);
  BOOST_TEST(!fs::exists(out));
  // The documented override of the limit.
  ::setenv("PLATALIGN_MAX_MEMORY_MB", "1", 1);
  const CliResult s = run_cli("run " + ok + " --runs 100 --out " + out.string() + " --quiet");
  ::unsetenv("PLATALIGN_MAX_MEMORY_MB");
  BOOST_TEST(s.status == 2, s.output);
  BOOST_TEST(s.output.find("PLATALIGN_MAX_MEMORY_MB") != std::string::npos, s.output);
  BOOST_TEST(!fs::exists(out));
}

// Failed runs are not invisible: with every run diverged (flipped feedback) the claim
// cannot pass, so `run --strict` and `check` exit 1 and say how many runs failed; the
// report the tool wrote (run 0 failed, no sample run) renders.
BOOST_AUTO_TEST_CASE(failed_runs_fail_the_claims_and_the_report_still_renders) {
  TempDir d;
  json diverging = short_case();
  diverging["fine"] = {{"feedback_sign", -1}};
  const std::string file = d.write("diverging.json", diverging.dump());
  const fs::path out = d.path / "rep";
  const CliResult strict =
      run_cli("run " + file + " --out " + out.string() + " --quiet --no-html --strict");
  BOOST_TEST(strict.status == 1, strict.output);
  const std::string report = (out / "report.json").string();
  BOOST_REQUIRE(fs::exists(report));
  const json j = json::parse(std::ifstream(report));
  BOOST_TEST(j["runs"]["failed"].get<int>() == 8);
  BOOST_TEST(j["verdicts"][0]["verdict"] == "fail");
  const CliResult check = run_cli("check " + report);
  BOOST_TEST(check.status == 1, check.output);
  BOOST_TEST(check.output.find("8 failed") != std::string::npos, check.output);
  BOOST_TEST(check.output.find("1 claim(s) failed") != std::string::npos, check.output);
  BOOST_TEST(check.output.find("8 of 8 runs failed") != std::string::npos, check.output);
  // `report DIR` renders it (it used to stop at /sample_run/coarse: missing, exit 2).
  const CliResult rep = run_cli("report " + out.string() + " --no-plots");
  BOOST_TEST(rep.status == 0, rep.output);
  BOOST_TEST(fs::exists(out / "index.html"));
  BOOST_TEST(run_cli("report " + out.string() + " --no-plots --strict").status == 1);
  // The whole `run`, HTML and plots included, completes; --strict exits 1.
  const CliResult full =
      run_cli("run " + file + " --out " + (d.path / "full").string() + " --quiet --strict");
  BOOST_TEST(full.status == 1, full.output);
  BOOST_TEST(fs::exists(d.path / "full" / "index.html"));
  // Allowing every run to fail: nothing is left to judge on, indeterminate, exit 0.
  diverging["monte_carlo"]["failed_run_allowance"] = 1.0;
  const std::string allowed = d.write("allowed.json", diverging.dump());
  const fs::path out3 = d.path / "allowed";
  BOOST_TEST(run_cli("run " + allowed + " --out " + out3.string() + " --quiet --no-html --strict")
                 .status == 0);
  const json j3 = json::parse(std::ifstream(out3 / "report.json"));
  BOOST_TEST(j3["verdicts"][0]["verdict"] == "indeterminate");
}

// A check of a report written before the allowance existed: its passes over failed runs
// do not stand.
BOOST_AUTO_TEST_CASE(check_does_not_pass_an_old_report_with_failed_runs) {
  TempDir d;
  const json old = json::parse(
      R"({"schema":"platalign-report/1","case":{"name":"x"},"seed":1,
      "runs":{"requested":100,"succeeded":55,"failed":45},
      "verdicts":[{"verdict":"pass","id":"a","phase":"fine","quantity":"level",
      "three_sigma_arcsec":1,"three_sigma_ci95_arcsec":[1,2],"bound_arcsec":5,"by_time_s":4,
      "margin_arcsec":4,"time_to_bound_s":null}]})");
  const CliResult r = run_cli("check " + d.write("old.json", old.dump()));
  BOOST_TEST(r.status == 1, r.output);
  BOOST_TEST(r.output.find("45 failed") != std::string::npos, r.output);
  BOOST_TEST(r.output.find("predates the failed-run allowance") != std::string::npos, r.output);
}

BOOST_AUTO_TEST_CASE(failed_run_allowance_is_a_fraction) {
  for (const json& bad : {json(-0.1), json(1.5), json("0.1")}) {
    json j = short_case();
    j["monte_carlo"]["failed_run_allowance"] = bad;
    expect_rejected(j, "/monte_carlo/failed_run_allowance");
  }
}

// `bench` on a case whose runs all fail: NaN results compared bit for bit are identical,
// not a false alarm (exit 0, "yes").
BOOST_AUTO_TEST_CASE(bench_with_failed_runs_reports_identical) {
  TempDir d;
  json diverging = short_case();
  diverging["fine"] = {{"feedback_sign", -1}};
  const CliResult r =
      run_cli("bench " + d.write("diverging.json", diverging.dump()) + " --runs 4 --report-runs 0");
  BOOST_TEST(r.status == 0, r.output);
  BOOST_TEST(r.output.find("identical across thread counts: yes") != std::string::npos, r.output);
}

// `bench --scaling N --sweep-points P`: `run` and a P-point `sweep` timed as child
// processes, each with its own exit status, run count and peak RSS in the JSON.
BOOST_AUTO_TEST_CASE(bench_times_run_and_sweep_as_child_processes) {
  TempDir d;
  const std::string file = d.write("c.json", short_case().dump());
  const fs::path out = d.path / "bench.json";
  // --versus this very build: both series run, with their Monte Carlo times read back.
  const CliResult r = run_cli("bench " + file +
                              " --runs 2 --pairs 2 --scaling 3 --sweep-points 2 --report-runs 3 "
                              "--versus " +
                              platalign::test::cli_path() + " --out " + out.string());
  BOOST_TEST_REQUIRE(r.status == 0, r.output);
  std::ifstream in(out);
  const json b = json::parse(in);
  // The fixed cost of a report: three commands, each timed once per pair.
  const json& rc = b.at("report_fixed_cost");
  BOOST_TEST(rc.at("runs").get<int>() == 3);
  for (const char* k : {"run_no_pages", "run_with_pages", "report_pages"}) {
    BOOST_TEST(rc.at(k).at("exit_status").get<int>() == 0, k);
    BOOST_TEST(rc.at(k).at("wall_s").size() == 2u, k);
  }
  BOOST_TEST(rc.at("pages_wall_s").get<double>() ==
             rc.at("run_with_pages").at("median_wall_s").get<double>() -
                 rc.at("run_no_pages").at("median_wall_s").get<double>());
  const json& vs = b.at("versus_stored_build");
  BOOST_TEST_REQUIRE(vs.at("rows").size() == 2u);  // 1 and 2 threads
  for (const json& row : vs.at("rows")) {
    BOOST_TEST(row.at("monte_carlo_stored_over_this").size() == 2u);
    for (const char* who : {"stored", "this"}) {
      const json& w = row.at(who).at("monte_carlo_wall_s");
      BOOST_TEST_REQUIRE(w.size() == 2u);
      // The child's own Monte Carlo time is inside its whole-process time.
      for (int p = 0; p < 2; ++p)
        BOOST_TEST(w.at(p).get<double>() < row.at(who).at("wall_s").at(p).get<double>());
    }
  }
  BOOST_TEST(r.output.find("fixed cost of a report (3 runs") != std::string::npos, r.output);
  BOOST_TEST_REQUIRE(b.at("scaling").size() == 1u);
  const json& run = b.at("scaling").at(0);
  BOOST_TEST(run.at("exit_status").get<int>() == 0);
  BOOST_TEST(run.at("runs").get<long long>() == 3);
  BOOST_TEST(run.at("peak_rss_mb").get<double>() > 1.0);
  const json& sweep = b.at("sweep");
  BOOST_TEST(sweep.at("exit_status").get<int>() == 0);
  BOOST_TEST(sweep.at("points").get<int>() == 2);
  BOOST_TEST(sweep.at("runs").get<long long>() == 4);  // points x runs
  BOOST_TEST(sweep.at("wall_s").get<double>() > 0.0);
  BOOST_TEST(r.output.find("2 x 2 runs: wall") != std::string::npos, r.output);
  // One point is not a sweep.
  const CliResult bad = run_cli("bench " + file + " --runs 2 --sweep-points 1");
  const CliResult no_exe = run_cli("bench " + file + " --runs 2 --versus " + file + ".missing");
  BOOST_TEST(no_exe.status == 2, no_exe.output);
  BOOST_TEST(no_exe.output.find("--versus") != std::string::npos, no_exe.output);
  BOOST_TEST(bad.status == 2, bad.output);
  BOOST_TEST(bad.output.find("--sweep-points") != std::string::npos, bad.output);
}

// ---------------------------------------------------------------------------------------
// Integer flags: the full documented range, and nothing else.

namespace {

const char* const k2_63 = "9223372036854775808";
const char* const k2_64_minus_1 = "18446744073709551615";
const char* const k2_64 = "18446744073709551616";

/// `args` must be refused: exit 2, a message naming `flag`, nothing written to `out`.
void expect_flag_rejected(const std::string& args, const std::string& flag, const fs::path& out) {
  const CliResult r = run_cli(args + " --out " + out.string());
  BOOST_TEST(r.status == 2, "exit status " << r.status << " for " << args << ": " << r.output);
  BOOST_TEST(r.output.find("platalign: error: " + flag + ": ") != std::string::npos,
             "message does not name " << flag << ": " << r.output);
  BOOST_TEST(!fs::exists(out), "output written for " << args);
}

json read_json(const fs::path& file) {
  std::ifstream in(file);
  return json::parse(in);
}

}  // namespace

BOOST_AUTO_TEST_CASE(integer_flags_reject_everything_outside_their_range) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  const fs::path out = d.path / "out";
  for (const std::string bad : {"-1", "-2", k2_64, "12abc", "''", "1e3", "+5", "0x10", "' 5'"}) {
    expect_flag_rejected("run-one " + file + " --seed " + bad, "--seed", out);
    expect_flag_rejected("run " + file + " --quiet --seed " + bad, "--seed", out);
    expect_flag_rejected("run-one " + file + " --run " + bad, "--run", out);
    expect_flag_rejected("export-trace " + file + " --run " + bad, "--run", out);
    expect_flag_rejected("run " + file + " --quiet --threads " + bad, "--threads", out);
  }
  for (const std::string bad :
       {"-1", "-2", "0", k2_63, k2_64_minus_1, k2_64, "12abc", "''", "1e3", "10000001"})
    expect_flag_rejected("run " + file + " --quiet --runs " + bad, "--runs", out);
  expect_flag_rejected("run " + file + " --quiet --threads 257", "--threads", out);
  const CliResult b = run_cli("bench " + file + " --runs -1");
  BOOST_TEST(b.status == 2, b.output);
  BOOST_TEST(b.output.find("--runs") != std::string::npos, b.output);
}

BOOST_AUTO_TEST_CASE(integer_flags_accept_their_whole_range_unchanged) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  for (const std::string seed : {"0", k2_63, k2_64_minus_1}) {
    const fs::path one = d.path / ("one" + seed);
    const CliResult r = run_cli("run-one " + file + " --seed " + seed + " --run " + k2_64_minus_1 +
                                " --out " + one.string());
    BOOST_TEST(r.status == 0, r.output);
    const json j = read_json(one / "run.json");
    BOOST_TEST(j["seed"].get<std::uint64_t>() == std::stoull(seed));
    BOOST_TEST(j["run_index"].get<std::uint64_t>() == std::stoull(k2_64_minus_1));
    const fs::path rep = d.path / ("rep" + seed);
    const CliResult m = run_cli("run " + file + " --quiet --no-html --runs 1 --threads 1 --seed " +
                                seed + " --out " + rep.string());
    BOOST_TEST(m.status == 0, m.output);
    const json report = read_json(rep / "report.json");
    BOOST_TEST(report["seed"].get<std::uint64_t>() == std::stoull(seed));
    BOOST_TEST(report["runs"]["requested"].get<int>() == 1);
  }
}

// ---------------------------------------------------------------------------------------
// Worker threads: bounded, and a thread that cannot be created is an error.

BOOST_AUTO_TEST_CASE(a_thread_that_cannot_be_created_is_an_error_not_an_abort) {
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer reserves terabytes of shadow memory at start-up, so no sanitized
  // process can run under `ulimit -v` at all; the Release build runs this test.
  BOOST_TEST_MESSAGE(
      "skipped under AddressSanitizer: it cannot start under an address-space limit");
  return;
#endif
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  const fs::path out = d.path / "out";
  // 256 threads of 8 MB stacks do not fit in 1 GB of address space.
  const CliResult r = platalign::test::run_shell(
      "ulimit -s 8192; ulimit -v 1000000; " + platalign::test::cli_path() + " run " + file +
      " --quiet --no-html --runs 2000 --threads 256 --out " + out.string());
  BOOST_TEST(r.status == 3, "exit status " << r.status << ": " << r.output);
  BOOST_TEST(r.output.find("cannot start Monte Carlo worker thread") != std::string::npos,
             r.output);
  BOOST_TEST(r.output.find("terminate") == std::string::npos, r.output);
  BOOST_TEST(!fs::exists(out));
  for (const auto& e : fs::directory_iterator(d.path))
    BOOST_TEST(e.path().filename() == "case.json", "left behind: " << e.path());
}

// ---------------------------------------------------------------------------------------
// Outputs published as one unit: never mixed with an earlier run's, no scratch left, an
// unwritable location refused before the work, SIGINT/SIGTERM clean.

namespace {

/// The outputs of an "earlier run" in dir (with a scratch folder of a killed gnuplot in its
/// plots/), a file of the user's named like scratch, and a file of the user's.
void write_old_outputs(const fs::path& dir) {
  fs::create_directories(dir / "plots" / ".gnuplot-tmp-4242-0");
  for (const char* f : {"report.json", "index.html", "report.md", "plots/old_plot.svg",
                        "plots/.gnuplot-tmp-4242-0/plot0_0.dat", "report.json.tmp.4242"})
    std::ofstream(dir / f) << "OLD\n";
  std::ofstream(dir / "notes.txt") << "mine\n";
}

/// Scratch or staging of platalign left anywhere under root: its staging folders and
/// temporaries (`.platalign-*`), gnuplot's scratch. (A user's `report.json.tmp.4242` is
/// the user's: kept.)
std::vector<std::string> scratch_under(const fs::path& root) {
  std::vector<std::string> found;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const std::string name = e.path().filename().string();
    if (name.find(".gnuplot-tmp-") != std::string::npos ||
        name.find(".platalign-") != std::string::npos)
      found.push_back(e.path().string());
  }
  return found;
}

void expect_no_scratch(const fs::path& root) {
  for (const auto& f : scratch_under(root)) BOOST_ERROR("scratch left behind: " << f);
}

CliResult run_shell_gnuplot_missing(const std::string& args) {
  return platalign::test::run_shell("PLATALIGN_GNUPLOT=/nonexistent/gnuplot " +
                                    platalign::test::cli_path() + " " + args);
}

}  // namespace

BOOST_AUTO_TEST_CASE(run_no_html_leaves_no_page_of_an_earlier_run) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  const fs::path out = d.path / "out";
  write_old_outputs(out);
  const CliResult r = run_cli("run " + file + " --quiet --no-html --out " + out.string());
  BOOST_TEST(r.status == 0, r.output);
  BOOST_TEST(read_json(out / "report.json")["case"]["name"] == "cli_short");
  for (const char* stale : {"index.html", "report.md", "plots"})
    BOOST_TEST(!fs::exists(out / stale), stale << " of the earlier run beside the new report.json");
  BOOST_TEST(slurp(out / "notes.txt") == "mine\n");  // not ours: kept
  expect_no_scratch(d.path);
}

BOOST_AUTO_TEST_CASE(run_replaces_every_page_and_plot_of_an_earlier_run) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  const fs::path out = d.path / "out";
  write_old_outputs(out);
  const CliResult r = run_cli("run " + file + " --quiet --out " + out.string());
  BOOST_TEST(r.status == 0, r.output);
  BOOST_TEST(slurp(out / "index.html").find("cli_short") != std::string::npos);
  BOOST_TEST(slurp(out / "report.md") != "OLD\n");
  BOOST_TEST(!fs::exists(out / "plots" / "old_plot.svg"));
  BOOST_TEST(fs::exists(out / "plots" / "nees_fine.svg"));
  BOOST_TEST(slurp(out / "notes.txt") == "mine\n");
  expect_no_scratch(d.path);
}

BOOST_AUTO_TEST_CASE(failed_pages_publish_report_json_alone_and_no_scratch) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  const fs::path out = d.path / "out";
  write_old_outputs(out);
  const CliResult r = run_shell_gnuplot_missing("run " + file + " --quiet --out " + out.string());
  BOOST_TEST(r.status == 3, r.output);
  BOOST_TEST(r.output.find("gnuplot not found") != std::string::npos, r.output);
  BOOST_TEST(read_json(out / "report.json")["case"]["name"] == "cli_short");  // results kept
  for (const char* stale : {"index.html", "report.md", "plots"})
    BOOST_TEST(!fs::exists(out / stale), stale << " left beside a report.json it does not show");
  expect_no_scratch(d.path);
  // `report DIR` failing the same way changes nothing.
  const CliResult ok = run_cli("report " + out.string());
  BOOST_TEST(ok.status == 0, ok.output);
  const std::string page = slurp(out / "index.html");
  const CliResult rep = run_shell_gnuplot_missing("report " + out.string());
  BOOST_TEST(rep.status == 3, rep.output);
  BOOST_TEST(slurp(out / "index.html") == page);
  BOOST_TEST(fs::exists(out / "plots" / "nees_fine.svg"));
  BOOST_TEST(fs::exists(out / "report.json"));
  expect_no_scratch(d.path);
  // --no-plots: the pages say so, and no plot of the earlier pages stays beside them.
  const CliResult np = run_cli("report " + out.string() + " --no-plots");
  BOOST_TEST(np.status == 0, np.output);
  BOOST_TEST(!fs::exists(out / "plots"));
  BOOST_TEST(read_json(out / "report.json")["case"]["name"] == "cli_short");
  expect_no_scratch(d.path);
}

BOOST_AUTO_TEST_CASE(run_one_publishes_run_json_and_history_csv_together) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  const fs::path out = d.path / "one";
  // An earlier history.csv, and a folder where run.json goes: the old code wrote the new
  // history.csv, then failed on run.json, leaving the csv of one run without its record.
  fs::create_directories(out / "run.json" / "x");
  std::ofstream(out / "history.csv") << "OLD\n";
  const CliResult r = run_cli("run-one " + file + " --out " + out.string());
  if (r.status == 0) {
    BOOST_TEST(fs::is_regular_file(out / "run.json"));
    BOOST_TEST(read_json(out / "run.json")["ok"].get<bool>());
    BOOST_TEST(slurp(out / "history.csv") != "OLD\n");
  } else {  // neither changed
    BOOST_TEST(fs::is_directory(out / "run.json"), r.output);
    BOOST_TEST(slurp(out / "history.csv") == "OLD\n", r.output);
  }
  expect_no_scratch(d.path);
}

BOOST_AUTO_TEST_CASE(an_unwritable_output_location_is_refused_before_the_work) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  const std::string blocker = d.write("a_file", "x");
  for (const std::string& out : {blocker + "/sub", blocker}) {
    const auto t0 = std::chrono::steady_clock::now();
    const CliResult r = run_cli("run " + file + " --runs 3000 --out " + out);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    BOOST_TEST(r.status == 2,
               "exit status " << r.status << " for --out " << out << ": " << r.output);
    BOOST_TEST(r.output.find(out) != std::string::npos, "location not named: " << r.output);
    BOOST_TEST(r.output.find("runs/s") == std::string::npos, "the Monte Carlo ran: " << r.output);
    BOOST_TEST(s < 5.0);
    const CliResult one = run_cli("run-one " + file + " --out " + out);
    BOOST_TEST(one.status == 2, one.output);
    const CliResult ex = run_cli("export-trace " + file + " --out " + out + "/trace.json");
    BOOST_TEST(ex.status == 2, ex.output);
  }
  const CliResult rep = run_cli("report " + blocker);
  BOOST_TEST(rep.status == 2, rep.output);
  BOOST_TEST(slurp(blocker) == "x");
  expect_no_scratch(d.path);
}

// ---------------------------------------------------------------------------------------
// Where outputs go by default, and the committed validation record.

namespace {

/// Every entry under dir (relative path: content; folders as "path/"), sorted.
std::string tree(const fs::path& dir) {
  std::set<std::string> entries;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = e.path().lexically_relative(dir).string();
    entries.insert(e.is_directory() ? rel + "/" : rel + ": " + slurp(e.path()));
  }
  std::string s;
  for (const auto& n : entries) s += n + "\n";
  return s;
}

/// Names in dir (not recursive), sorted, each followed by a space.
std::string listing_of(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  std::string s;
  for (const auto& n : names) s += n + " ";
  return s;
}

/// `platalign <args>` with `dir` as the working directory.
CliResult run_cli_in(const fs::path& dir, const std::string& args) {
  return platalign::test::run_shell("cd " + dir.string() + " && " + platalign::test::cli_path() +
                                    " " + args);
}

}  // namespace

// Without --out every command writes under platalign-out/ in the working directory, and
// nothing into reports/ (the committed record); --help says so.
BOOST_AUTO_TEST_CASE(default_output_folders_share_the_platalign_out_root) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  fs::create_directories(d.path / "work");
  const fs::path work = d.path / "work";
  const CliResult run = run_cli_in(work, "run " + file + " --quiet --no-html");
  BOOST_TEST(run.status == 0, run.output);
  BOOST_TEST(read_json(work / "platalign-out" / "cli_short" / "report.json")["case"]["name"] ==
             "cli_short");
  const CliResult one = run_cli_in(work, "run-one " + file + " --run 2");
  BOOST_TEST(one.status == 0, one.output);
  BOOST_TEST(one.output.find("wrote platalign-out/cli_short-run2/run.json") != std::string::npos,
             one.output);
  BOOST_TEST(read_json(work / "platalign-out" / "cli_short-run2" / "run.json")["run_index"] == 2);
  BOOST_TEST(fs::is_regular_file(work / "platalign-out" / "cli_short-run2" / "history.csv"));
  const CliResult cmp = run_cli_in(work, "compare platalign-out/cli_short --no-plots");
  BOOST_TEST(cmp.status == 0, cmp.output);
  BOOST_TEST(fs::is_regular_file(work / "platalign-out" / "compare" / "compare.html"));
  BOOST_TEST(listing_of(work) == "platalign-out ");
  BOOST_TEST(listing_of(work / "platalign-out") == "cli_short cli_short-run2 compare ");
  for (const char* cmd : {"run", "run-one", "budget", "compare"}) {
    const CliResult h = run_cli(std::string(cmd) + " --help");
    BOOST_TEST(h.output.find("platalign-out/") != std::string::npos, cmd << ": " << h.output);
    BOOST_TEST(h.output.find("default: reports/") == std::string::npos, cmd << ": " << h.output);
  }
  BOOST_TEST(run_cli("--help").output.find("platalign-out/") != std::string::npos);
}

// A folder holding VALIDATION_RECORD is not written into without --force: exit 2, one
// message naming the folder, nothing changed in it or beside it, before any work.
BOOST_AUTO_TEST_CASE(a_validation_record_is_not_overwritten_without_force) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  const fs::path rec = d.path / "rec";
  BOOST_REQUIRE(run_cli("run " + file + " --quiet --out " + rec.string()).status == 0);
  std::ofstream(rec / "VALIDATION_RECORD") << "stamp\n";
  std::ofstream(rec / "benchmark.json") << "{}\n";
  const fs::path other = d.path / "other";
  BOOST_REQUIRE(run_cli("run " + file + " --quiet --no-html --out " + other.string()).status == 0);
  const std::string before = tree(d.path);
  const std::string r = rec.string();
  for (const std::string& args :
       {"run " + file + " --quiet --out " + r, "run " + file + " --quiet --record --out " + r,
        "run-one " + file + " --out " + r, "budget " + file + " --runs 2 --out " + r, "report " + r,
        "report " + r + " --record", "compare " + other.string() + " --out " + r,
        "bench " + file + " --runs 2 --out " + r + "/benchmark.json",
        "export-trace " + file + " --out " + r + "/trace.json"}) {
    const CliResult c = run_cli(args);
    BOOST_TEST(c.status == 2, args << ": exit " << c.status << ": " << c.output);
    BOOST_TEST(
        c.output.find("platalign: error: output folder " + r +
                      " is a committed validation record (it holds " + r +
                      "/VALIDATION_RECORD): not overwritten; pass --force") != std::string::npos,
        args << ": " << c.output);
    BOOST_TEST(c.output.find("runs/s") == std::string::npos, args << ": the work ran");
    BOOST_TEST(tree(d.path) == before, args << " changed something");
  }
}

BOOST_AUTO_TEST_CASE(force_writes_a_validation_record_and_record_stamps_it) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  const fs::path rec = d.path / "rec";
  write_old_outputs(rec);
  std::ofstream(rec / "VALIDATION_RECORD") << "stamp\n";
  // --force: written, and the stamp kept (the folder stays protected).
  const CliResult f = run_cli("run " + file + " --quiet --no-html --force --out " + rec.string());
  BOOST_TEST(f.status == 0, f.output);
  BOOST_TEST(read_json(rec / "report.json")["case"]["name"] == "cli_short");
  BOOST_TEST(slurp(rec / "VALIDATION_RECORD") == "stamp\n");
  BOOST_TEST(slurp(rec / "notes.txt") == "mine\n");
  expect_no_scratch(d.path);
  // --record --force: the stamp rewritten, naming what it is, the version and the command.
  const std::string args = "run " + file + " --quiet --record --force --out " + rec.string();
  const CliResult s = run_cli(args);
  BOOST_TEST(s.status == 0, s.output);
  const std::string stamp = slurp(rec / "VALIDATION_RECORD");
  BOOST_TEST(stamp.rfind("VALIDATION_RECORD\n", 0) == 0, stamp);
  BOOST_TEST(stamp.find("committed validation record") != std::string::npos, stamp);
  BOOST_TEST(stamp.find("unless the command is given --force") != std::string::npos, stamp);
  BOOST_TEST(stamp.find("written by: platalign " + std::string(platalign::kVersion) +
                        ", command: platalign " + args + "\n") != std::string::npos,
             stamp);
  const json report = read_json(rec / "report.json");
  BOOST_TEST(report["tool"]["version"] == platalign::kVersion);
  expect_no_scratch(d.path);
  BOOST_TEST(run_cli("run " + file + " --quiet --out " + rec.string()).status == 2);
  // `report DIR --record --force` and `compare --record` stamp their folders too.
  const CliResult rp = run_cli("report " + rec.string() + " --no-plots --record --force");
  BOOST_TEST(rp.status == 0, rp.output);
  BOOST_TEST(slurp(rec / "VALIDATION_RECORD").find("command: platalign report ") !=
             std::string::npos);
  const fs::path cmp = d.path / "cmp";
  const CliResult c =
      run_cli("compare " + rec.string() + " --no-plots --record --out " + cmp.string());
  BOOST_TEST(c.status == 0, c.output);
  BOOST_TEST(slurp(cmp / "VALIDATION_RECORD").find("command: platalign compare ") !=
             std::string::npos);
  BOOST_TEST(run_cli("compare " + rec.string() + " --no-plots --out " + cmp.string()).status == 2);
  BOOST_TEST(
      run_cli("compare " + rec.string() + " --no-plots --force --out " + cmp.string()).status == 0);
  // bench and export-trace write their file into a record with --force.
  const CliResult b =
      run_cli("bench " + file + " --runs 2 --pairs 1 --report-runs 0 --force --out " +
              rec.string() + "/benchmark.json");
  BOOST_TEST(b.status == 0, b.output);
  BOOST_TEST(read_json(rec / "benchmark.json")["tool_version"] == platalign::kVersion);
  expect_no_scratch(d.path);
}

// Progress on stderr when it is not a terminal: whole lines with the run counts, the
// rate and the ETA, about one per 10 % (not one per run); --quiet: nothing on stderr.
BOOST_AUTO_TEST_CASE(progress_lines_carry_counts_rate_and_eta_quiet_silences_them) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  const fs::path err = d.path / "stderr.txt", out = d.path / "stdout.txt";
  const auto run = [&](const std::string& flags) {
    return platalign::test::run_shell(platalign::test::cli_path() + " run " + file +
                                      " --no-html --out " + (d.path / "rep").string() + " " +
                                      flags + " 2>" + err.string() + " >" + out.string())
        .status;
  };
  BOOST_TEST(run("--runs 200") == 0, slurp(err));
  const std::string text = slurp(err);
  BOOST_TEST_MESSAGE("stderr:\n" << text);
  const std::regex progress(
      R"(  (\d+)/200 runs \((\d+) %\) in [0-9.e+-]+ (s|min \d+ s), ([0-9.e+]+) runs/s, ETA ([0-9.e+-]+ s|\d+ min \d+ s))");
  std::istringstream lines(text);
  std::string line;
  int progress_lines = 0, last_done = 0;
  while (std::getline(lines, line)) {
    std::smatch m;
    if (!std::regex_match(line, m, progress)) {
      BOOST_TEST(line.rfind("platalign ", 0) == 0, "unexpected stderr line: " << line);
      continue;
    }
    const int done = std::stoi(m[1]);
    BOOST_TEST(done > last_done, line);
    BOOST_TEST(std::abs(std::stoi(m[2]) - 100.0 * done / 200) <= 0.5, line);
    BOOST_TEST(std::stod(m[4]) > 0.0, line);
    last_done = done;
    ++progress_lines;
  }
  BOOST_TEST(last_done == 200);
  BOOST_TEST(text.find("200/200 runs (100 %)") != std::string::npos);
  BOOST_TEST(text.find("ETA 0 s") != std::string::npos);
  BOOST_TEST(text.find('\r') == std::string::npos, "terminal updates in a file");
  BOOST_TEST(progress_lines >= 2);
  BOOST_TEST(progress_lines <= 12, "a flood: " << progress_lines << " progress lines");
  BOOST_TEST(slurp(out).find("runs/s") != std::string::npos);  // the summary, on stdout
  BOOST_TEST(slurp(out).find("ETA") == std::string::npos);
  BOOST_TEST(run("--runs 200 --quiet") == 0);
  BOOST_TEST(slurp(err).empty(), "stderr with --quiet: " << slurp(err));
  BOOST_TEST(slurp(out).empty(), "stdout with --quiet: " << slurp(out));
}

namespace {

/// `platalign run` of many runs in a child; once its new output folder exists (the Monte
/// Carlo is under way), send `signal`. Returns the child's wait status.
int interrupted_run(const std::string& case_file, const fs::path& out, int signal) {
  const std::string cli = platalign::test::cli_path();
  const std::string log = out.string() + ".log";
  std::vector<std::string> args = {cli,     "run",   case_file,    "--quiet",   "--runs",
                                   "20000", "--out", out.string(), "--threads", "2"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  BOOST_REQUIRE(posix_spawn(&pid, cli.c_str(), &actions, nullptr, argv.data(), environ) == 0);
  posix_spawn_file_actions_destroy(&actions);
  // The staging folder `.platalign-*`: inside an existing OUT, beside a new one.
  const auto started = [&] {
    for (const fs::path& dir : {out, out.parent_path()}) {
      std::error_code ec;
      for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.path().filename().string().rfind(".platalign-", 0) == 0) return true;
    }
    return false;
  };
  int status = 0;
  const auto t0 = std::chrono::steady_clock::now();
  bool signalled = false;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!signalled && started()) {
      ::kill(pid, signal);
      signalled = true;
    }
    if (s > 60.0) {  // bounded: a child that neither starts nor stops fails the test
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      BOOST_ERROR("platalign run did not " << (signalled ? "stop" : "start") << " in 60 s");
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(signalled ? 20 : 2));
  }
  BOOST_TEST(signalled, "no new output folder appeared: " << slurp(log));
  BOOST_TEST_MESSAGE("child said: " << slurp(log));
  fs::remove(log);
  return status;
}

}  // namespace

BOOST_AUTO_TEST_CASE(sigint_and_sigterm_stop_cleanly_with_nothing_published) {
  TempDir d;
  const std::string file = d.write("case.json", short_case().dump());
  for (const int sig : {SIGINT, SIGTERM}) {
    const fs::path out = d.path / ("out" + std::to_string(sig));
    write_old_outputs(out);
    const int status = interrupted_run(file, out, sig);
    BOOST_TEST(WIFEXITED(status), "killed by signal " << WTERMSIG(status) << " instead of exiting");
    if (WIFEXITED(status)) BOOST_TEST(WEXITSTATUS(status) == 128 + sig);
    for (const char* f : {"report.json", "index.html", "report.md", "plots/old_plot.svg"})
      BOOST_TEST(slurp(out / f) == "OLD\n", f << " of the earlier run changed");
    BOOST_TEST(slurp(out / "notes.txt") == "mine\n");
    // The earlier run's scratch is the only scratch: none of the interrupted run's.
    fs::remove_all(out / "plots" / ".gnuplot-tmp-4242-0");
    BOOST_TEST(slurp(out / "report.json.tmp.4242") == "OLD\n");  // the user's: kept
    expect_no_scratch(d.path);
    // A folder that did not exist before stays absent.
    const fs::path fresh = d.path / ("fresh" + std::to_string(sig));
    const int s2 = interrupted_run(file, fresh, sig);
    BOOST_TEST((WIFEXITED(s2) && WEXITSTATUS(s2) == 128 + sig));
    BOOST_TEST(!fs::exists(fresh));
    expect_no_scratch(d.path);
  }
}

// ---------------------------------------------------------------------------------------
// Requirements are the user's; consistency is part of the verdict.

// /claims is the expert form: together with a requirement bound it is bad input naming
// both keys, and nothing is written.
BOOST_AUTO_TEST_CASE(claims_and_requirements_together_are_bad_input) {
  json j = short_case();
  j["requirements"] = {{"fine", {{"level_arcsec", 5.0}}}};
  expect_rejected(j, "/claims");
  TempDir d;
  const std::string file = d.write("both.json", j.dump());
  const CliResult r = run_cli("run " + file + " --out " + (d.path / "o").string() + " --quiet");
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(r.output.find(file + ": /claims: ") != std::string::npos, r.output);
  BOOST_TEST(r.output.find("/requirements/fine/level_arcsec") != std::string::npos, r.output);
}

namespace {

/// The short case at 80 deg N with its filter mistuned (P0 attitude 0.1"/1" after a coarse
/// alignment good to tens of arcsec): NEES in the thousands. Requirements instead of
/// /claims: a loose fine azimuth bound the errors meet.
json mistuned_case(bool accept) {
  json j = short_case();
  j.erase("claims");
  j["site"]["latitude_deg"] = 80.0;
  j["fine"] = {{"P0",
                {{"level_sigma_arcsec", 0.1},
                 {"azimuth_sigma_arcsec", 1.0},
                 {"drift_sigma_deg_per_h", 0.01 / 3.0},
                 {"acc_bias_sigma_ug", 50.0 / 3.0}}},
               {"Q", {{"gyro_noise_sigma_deg_per_h", 0.001}}},
               {"R", {{"sigma_ug", 0.1}}}};
  j["requirements"] = {{"fine", {{"azimuth_arcsec", 1e4}}}, {"accept_inconsistent_filter", accept}};
  return j;
}

}  // namespace

// `run` and `check` print the fine NEES with its band and the failed runs; a fine verdict
// on the inconsistent filter is indeterminate with the NEES as its reason, which -- like
// every indeterminate verdict -- does not make `check` or `run --strict` exit 1. Accepted,
// the pass stands and says so.
BOOST_AUTO_TEST_CASE(run_and_check_print_the_nees_and_the_failed_runs) {
  TempDir d;
  const std::string file = d.write("mistuned.json", mistuned_case(false).dump());
  const fs::path out = d.path / "rep";
  const CliResult run = run_cli("run " + file + " --out " + out.string() + " --no-html --strict");
  BOOST_TEST(run.status == 0, run.output);
  BOOST_TEST(run.output.find("runs: 8 requested, 0 failed") != std::string::npos, run.output);
  BOOST_TEST(run.output.find("fine NEES at 40 s: mean ") != std::string::npos, run.output);
  BOOST_TEST(run.output.find("consistent: NO") != std::string::npos, run.output);
  BOOST_TEST(run.output.find("-> indeterminate (filter inconsistent)") != std::string::npos,
             run.output);
  const json rep = json::parse(std::ifstream(out / "report.json"));
  const std::string band = "95 % band [";
  const CliResult check = run_cli("check " + (out / "report.json").string());
  BOOST_TEST(check.status == 0, check.output);
  BOOST_TEST(check.output.find("0 failed") != std::string::npos, check.output);
  BOOST_TEST(check.output.find(band) != std::string::npos, check.output);
  BOOST_TEST(check.output.find("indeterminate fine_azimuth") != std::string::npos, check.output);
  BOOST_TEST(
      check.output.find(rep["verdicts"][0]["reason"].get<std::string>()) != std::string::npos,
      check.output);
  BOOST_TEST(
      rep["verdicts"][0]["reason"].get<std::string>().rfind("filter inconsistent: NEES ", 0) == 0u);
  BOOST_TEST(check.output.find("0 claim(s) failed, 1 indeterminate") != std::string::npos,
             check.output);

  const std::string accepted = d.write("accepted.json", mistuned_case(true).dump());
  const fs::path out2 = d.path / "rep2";
  const CliResult run2 =
      run_cli("run " + accepted + " --out " + out2.string() + " --no-html --strict");
  BOOST_TEST(run2.status == 0, run2.output);
  BOOST_TEST(run2.output.find("-> pass (inconsistent filter accepted)") != std::string::npos,
             run2.output);
  const CliResult check2 = run_cli("check " + (out2 / "report.json").string());
  BOOST_TEST(check2.status == 0, check2.output);
  BOOST_TEST(check2.output.find("pass     fine_azimuth") != std::string::npos, check2.output);
  BOOST_TEST(check2.output.find("accepted by /requirements/accept_inconsistent_filter") !=
                 std::string::npos,
             check2.output);
  BOOST_TEST(check2.output.find("0 claim(s) failed, 0 indeterminate") != std::string::npos,
             check2.output);
}

// A case with no requirements is valid: nothing is judged and both commands say so.
BOOST_AUTO_TEST_CASE(no_requirements_given) {
  TempDir d;
  json j = short_case();
  j.erase("claims");
  const std::string file = d.write("none.json", j.dump());
  const fs::path out = d.path / "rep";
  const CliResult run = run_cli("run " + file + " --out " + out.string() + " --no-html --strict");
  BOOST_TEST(run.status == 0, run.output);
  BOOST_TEST(run.output.find("no requirements given") != std::string::npos, run.output);
  const CliResult check = run_cli("check " + (out / "report.json").string());
  BOOST_TEST(check.status == 0, check.output);
  BOOST_TEST(check.output.find("no requirements given") != std::string::npos, check.output);
  BOOST_TEST(check.output.find("fine NEES at 40 s") != std::string::npos, check.output);
}

// A report written before the consistency rule: a fine pass on a filter whose NEES is
// outside its band does not stand (indeterminate, exit 0 as for any indeterminate verdict).
BOOST_AUTO_TEST_CASE(check_does_not_pass_an_old_report_on_an_inconsistent_filter) {
  TempDir d;
  const json old = json::parse(
      R"({"schema":"platalign-report/1","case":{"name":"x"},"seed":1,
      "runs":{"requested":100,"succeeded":100,"failed":0,"failed_fraction":0,
              "failed_run_allowance":0},
      "phases":{"fine":{"t_s":480,"nees":{"mean":13.4,"dof":9,"band95":[8.53,9.49],
                                          "consistent":false}}},
      "verdicts":[{"verdict":"pass","id":"a","phase":"fine","quantity":"level",
      "three_sigma_arcsec":1,"three_sigma_ci95_arcsec":[1,2],"bound_arcsec":5,"by_time_s":480,
      "margin_arcsec":4,"time_to_bound_s":null,"failed_run_allowance":0,"failed_runs":0},
      {"verdict":"pass","id":"b","phase":"coarse","quantity":"level",
      "three_sigma_arcsec":1,"three_sigma_ci95_arcsec":[1,2],"bound_arcsec":5,"by_time_s":10,
      "margin_arcsec":4,"time_to_bound_s":null,"failed_run_allowance":0,"failed_runs":0}]})");
  const CliResult r = run_cli("check " + d.write("old.json", old.dump()));
  BOOST_TEST(r.status == 0, r.output);
  BOOST_TEST(r.output.find("indeterminate a ") != std::string::npos, r.output);
  BOOST_TEST(
      r.output.find("filter inconsistent: NEES 13.4 outside [8.53, 9.49]") != std::string::npos,
      r.output);
  BOOST_TEST(r.output.find("pass     b ") != std::string::npos, r.output);
  BOOST_TEST(r.output.find("0 claim(s) failed, 1 indeterminate") != std::string::npos, r.output);
}

// `expand` prints the case merged onto its grade and the defaults (valid JSON, the
// grade's ARW in place, the case's own override kept) and the resolved tuning; a case
// with a bad key is exit 2 naming it.
BOOST_AUTO_TEST_CASE(expand_prints_the_merged_case) {
  const TempDir dir("expand");
  const std::string file = (dir.path / "c.json").string();
  std::ofstream(file) << R"({"name": "e", "grade": "navigation", "site": {"latitude_deg": 45,
    "longitude_deg": 7}, "gyro": {"drift_bias_deg_per_h": {"three_sigma": 0.03}},
    "timing": {"coarse_duration_s": 60}})";
  const CliResult out =
      platalign::test::run_shell(platalign::test::cli_path() + " expand " + file + " 2>/dev/null");
  BOOST_TEST(out.status == 0, out.output);
  const nlohmann::json d = nlohmann::json::parse(out.output);
  BOOST_TEST(d.at("grade") == "navigation");
  BOOST_TEST(d.at("gyro").at("noise").at("arw_deg_per_sqrt_h") == 0.002);
  BOOST_TEST(d.at("gyro").at("drift_bias_deg_per_h").at("three_sigma").at(1) == 0.03);
  BOOST_TEST(!d.at("gyro").at("drift_bias_deg_per_h").contains("sigma"));
  const CliResult all = run_cli("expand " + file);
  BOOST_TEST(all.output.find("/fine/P0/azimuth_sigma_arcsec") != std::string::npos, all.output);
  BOOST_TEST(all.output.find("from_sensors") != std::string::npos, all.output);
  std::ofstream(file) << R"({"name": "e", "site": {"latitude_deg": 45, "longitude_deg": 7},
    "gyro": {"noise": {"sigma_deg_per_h": 0.1}}})";
  const CliResult bad = run_cli("expand " + file);
  BOOST_TEST(bad.status == 2, bad.output);
  BOOST_TEST(bad.output.find("/gyro/noise/bandwidth_hz") != std::string::npos, bad.output);
}

namespace {

/// A budget case with two sources (accelerometer bias, drift bias), short and cheap.
json budget_case() {
  json d = short_case();
  d["name"] = "cli_budget";
  d["initial_attitude"] = {{"level_half_range_deg", 0.0}, {"azimuth_half_range_deg", 0.0}};
  d["accelerometer"] = {{"noise", {{"enabled", false}}}};
  d["gyro"] = {{"noise", {{"enabled", false}}}};
  d["fine"] = {{"P0",
                {{"level_sigma_arcsec", 10.0},
                 {"azimuth_sigma_arcsec", 100.0},
                 {"drift_sigma_deg_per_h", 0.0033},
                 {"acc_bias_sigma_ug", 16.7}}},
               {"R", {{"sigma_ug", 0.1}}},
               {"Q", {{"gyro_noise_sigma_deg_per_h", 0.001}}}};
  d["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 30.0}};
  d["claims"] = json::array();
  return d;
}

}  // namespace

// `budget` writes budget.json, budget.csv, index.html, budget.md and its plots; every
// number of the page that names a key of budget.json is that number; without --out the
// folder is platalign-out/<case>-budget; the numbers do not depend on the thread count.
BOOST_AUTO_TEST_CASE(budget_writes_its_outputs_the_same_at_any_thread_count) {
  TempDir d;
  const std::string file = d.write("case.json", budget_case().dump());
  const fs::path one = d.path / "one";
  const CliResult r1 =
      run_cli("budget " + file + " --runs 6 --threads 1 --seed 9 --out " + one.string());
  BOOST_TEST_REQUIRE(r1.status == 0, r1.output);
  BOOST_TEST(r1.output.find("error budget, 2 sources, 3 Monte Carlos of 6 runs (seed 9)") !=
                 std::string::npos,
             r1.output);
  for (const char* f : {"budget.json", "budget.csv", "index.html", "budget.md",
                        "plots/budget_shares_0.svg", "plots/budget_shares_1.svg"})
    BOOST_TEST(fs::is_regular_file(one / f), f);
  const json b1 = read_json(one / "budget.json");
  BOOST_TEST(b1["schema"] == "platalign-budget/1");
  BOOST_TEST(b1["seed"] == 9);
  BOOST_TEST(b1["runs"] == 6);
  BOOST_TEST(b1["sources"].size() == 2u);
  // The page is well-formed and its numbers with a data-key are budget.json's (times
  // data-scale); the plots are SVG.
  const std::string html = slurp(one / "index.html");
  platalign::test::Node root;
  BOOST_REQUIRE_NO_THROW(root = platalign::test::XmlParser(html).parse());
  for (const char* svg : {"plots/budget_shares_0.svg", "plots/budget_shares_1.svg"})
    BOOST_TEST(platalign::test::XmlParser(slurp(one / svg)).parse().tag == "svg");
  int checked = 0;
  root.visit([&](const platalign::test::Node& n) {
    const std::string key = n.attr("data-key");
    if (key.empty()) return;
    const json& v = b1.at(json::json_pointer(key));
    if (!v.is_number_float()) return;
    const double scale = n.attr("data-scale").empty() ? 1.0 : std::stod(n.attr("data-scale"));
    const double printed = std::stod(n.all_text());
    const double want = scale * v.get<double>();
    // Printed to 3 (shares, wall time) or 4 significant digits: within half a unit of
    // the third.
    BOOST_TEST(std::abs(printed - want) <= 5e-3 * std::abs(want) + 1e-12,
               key << ": printed " << printed << ", document " << want);
    ++checked;
  });
  BOOST_TEST(checked > 20);
  BOOST_TEST(slurp(one / "budget.md").find("Root-sum-square check") != std::string::npos);
  // Two threads, default folder: the same numbers.
  fs::create_directories(d.path / "work");
  const CliResult r2 =
      run_cli_in(d.path / "work", "budget " + file + " --runs 6 --threads 2 --seed 9 --quiet");
  BOOST_TEST_REQUIRE(r2.status == 0, r2.output);
  BOOST_TEST(r2.output.empty(), r2.output);
  json b2 = read_json(d.path / "work" / "platalign-out" / "cli_budget-budget" / "budget.json");
  json a = b1;
  for (json* j : {&a, &b2}) {
    j->erase("generated_utc");
    j->erase("performance");
  }
  BOOST_TEST(a == b2);
}

// Bad input to `budget`: exit 2, one message naming the file and key (or the flag, or
// the folder), nothing written.
BOOST_AUTO_TEST_CASE(budget_refuses_bad_input) {
  TempDir d;
  const fs::path out = d.path / "out";
  json bad = budget_case();
  bad["gyro"]["drift_bias_deg_per_h"] = {{"enabled", true}, {"sigma", -1.0}};
  const std::string bad_file = d.write("bad.json", bad.dump());
  json none = budget_case();
  none["accelerometer"]["bias_ug"] = {{"enabled", false}};
  none["gyro"]["drift_bias_deg_per_h"] = {{"enabled", false}};
  const std::string none_file = d.write("none.json", none.dump());
  const std::string good = d.write("good.json", budget_case().dump());
  const struct {
    std::string args, message;
  } cases[] = {
      {"budget " + bad_file + " --out " + out.string(), "/gyro/drift_bias_deg_per_h/sigma"},
      {"budget " + none_file + " --out " + out.string(),
       none_file + ": /accelerometer, /gyro, /initial_attitude: no error source is enabled"},
      {"budget " + good + " --runs 0 --out " + out.string(), "--runs"},
      {"budget " + good + " --threads 999 --out " + out.string(), "--threads"},
      {"budget " + good + " --seed -1 --out " + out.string(), "--seed"},
      {"budget " + good + " --keep gyro_nose --out " + out.string(),
       "--keep: 'gyro_nose' is not an error source"},
  };
  for (const auto& c : cases) {
    const CliResult r = run_cli(c.args);
    BOOST_TEST(r.status == 2, c.args << ": exit " << r.status << ": " << r.output);
    BOOST_TEST(r.output.find(c.message) != std::string::npos, c.args << ": " << r.output);
    BOOST_TEST(!fs::exists(out), c.args << ": output written");
  }
  const CliResult named = run_cli(cases[0].args);
  BOOST_TEST(
      named.output.find(bad_file + ": /gyro/drift_bias_deg_per_h/sigma") != std::string::npos,
      named.output);
  // A validation record: refused without --force, before any work.
  const fs::path rec = d.path / "rec";
  fs::create_directories(rec);
  std::ofstream(rec / "VALIDATION_RECORD") << "stamp\n";
  const std::string before = tree(d.path);
  const CliResult r = run_cli("budget " + good + " --runs 2 --out " + rec.string());
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(r.output.find("is a committed validation record") != std::string::npos, r.output);
  BOOST_TEST(r.output.find("[1/") == std::string::npos, "the work ran: " << r.output);
  BOOST_TEST(tree(d.path) == before);
  const CliResult f =
      run_cli("budget " + good + " --runs 2 --quiet --no-html --force --out " + rec.string());
  BOOST_TEST(f.status == 0, f.output);
  BOOST_TEST(fs::is_regular_file(rec / "budget.json"));
  BOOST_TEST(!fs::exists(rec / "index.html"));
  BOOST_TEST(slurp(rec / "VALIDATION_RECORD") == "stamp\n");
}
