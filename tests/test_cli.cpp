#define BOOST_TEST_MODULE cli
// The `platalign` executable end to end: exit codes (0 ok, 1 verdict failed, 2 bad input,
// 3 internal error), one message naming the file and key path, no half-written output.
#include <sys/wait.h>

#include <boost/test/unit_test.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "support/run_cli.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using platalign::test::CliResult;
using platalign::test::run_cli;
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
  BOOST_TEST(v.output.find("platalign") != std::string::npos);
  const CliResult h = run_cli("run --help");
  BOOST_TEST(h.status == 0);
  BOOST_TEST(h.output.find("--runs") != std::string::npos);
  const CliResult none = run_cli("");
  BOOST_TEST(none.status == 2);  // a subcommand is required
  const CliResult bad = run_cli("run --no-such-option x");
  BOOST_TEST(bad.status == 2);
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
    "margin_arcsec":1,"time_to_bound_s":null}])");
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
  BOOST_TEST(header.rfind("phase,t_s,alpha_arcsec,beta_arcsec,gamma_arcsec", 0) == 0);
  int coarse = 0, fine = 0;
  while (std::getline(csv, line)) (line.rfind("coarse", 0) == 0 ? coarse : fine)++;
  BOOST_TEST(coarse == 20);  // every 0.5 s of the 10 s window
  BOOST_TEST(fine == 30);    // every 1 s of the 30 s fine phase
}

// Absurd physical values are bad input before any work (exit 2, key
// path, nothing written), the issue's 1e6 deg/s and unchecked segments rates included.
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
}

// Class 7: a run count whose Monte Carlo cannot fit in memory is refused before any work,
// with the estimate, naming /monte_carlo/runs or --runs (the old code ran 1e7 runs and
// died of bad_alloc afterwards).
BOOST_AUTO_TEST_CASE(monte_carlo_memory_is_checked_before_any_work) {
  TempDir d;
  json j = short_case();
  j["timing"]["total_duration_s"] = 480.0;  // 470 fine epochs: about 36 kB per run
  const std::string ok = d.write("ok.json", j.dump());
  j["monte_carlo"]["runs"] = 10000000;  // about 360 GB
  const std::string file = d.write("huge.json", j.dump());
  const fs::path out = d.path / "out";
  const CliResult r = run_cli("run " + file + " --out " + out.string() + " --quiet");
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(r.output.find(file + ": /monte_carlo/runs: 10000000 runs need an estimated ") !=
                 std::string::npos,
             r.output);
  BOOST_TEST(!fs::exists(out));
  const CliResult o = run_cli("run " + ok + " --runs 10000000 --out " + out.string() + " --quiet");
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
      "margin_arcsec":1,"time_to_bound_s":null}]})");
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
  const CliResult r = run_cli("bench " + d.write("diverging.json", diverging.dump()) + " --runs 4");
  BOOST_TEST(r.status == 0, r.output);
  BOOST_TEST(r.output.find("identical across thread counts: yes") != std::string::npos, r.output);
}
