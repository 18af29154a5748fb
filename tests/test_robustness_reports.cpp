#define BOOST_TEST_MODULE robustness_reports
// Robustness of what the tool reads back (issue 33, points 4-6): `check` re-judges a report
// from the statistics stored in it and refuses an edited one (exit 2, naming the JSON
// pointer and the claim); `merge` refuses a shard whose numbers were edited, even with its
// old plain FNV-1a recomputed, and does not care how the case path was spelled; report.md
// escapes what index.html escapes; a 1-run report writes null for the statistics one run
// does not define; a study whose base case is a folder says so.
#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "io/binary.hpp"
#include "support/run_cli.hpp"
#include "support/temp_dir.hpp"

using namespace platalign::test;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

/// A tiny case (4 runs, 10 s coarse + 20 s fine) with a coarse and a fine claim, both
/// passing by a wide margin.
json tiny_case() {
  return {{"name", "robust_reports"},
          {"site", {{"latitude_deg", 28.2}, {"longitude_deg", 112.9}}},
          {"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 30.0}}},
          {"claims",
           {{{"id", "coarse_level"},
             {"phase", "coarse"},
             {"quantity", "level"},
             {"bound_arcsec", 5000.0},
             {"by_time_s", 10.0}},
            {{"id", "fine_azimuth"},
             {"phase", "fine"},
             {"quantity", "azimuth"},
             {"bound_arcsec", 5000.0},
             {"by_time_s", 30.0}}}},
          {"monte_carlo", {{"seed", 3}, {"runs", 4}}}};
}

json read_json(const fs::path& f) { return json::parse(slurp(f)); }

/// One Monte Carlo report and one covariance report of tiny_case(), made once.
struct Reports {
  TempDir dir{"platalign_robust_reports_"};
  json monte_carlo, covariance;
  Reports() {
    const std::string c = dir.write("case.json", tiny_case().dump());
    const CliResult r =
        run_cli("run " + c + " --out " + (dir.path / "mc").string() + " --quiet --no-html");
    if (r.status != 0) throw std::runtime_error("run: " + r.output);
    monte_carlo = read_json(dir.path / "mc" / "report.json");
    const CliResult v = run_cli("run " + c + " --method covariance --out " +
                                (dir.path / "cov").string() + " --quiet");
    if (v.status != 0) throw std::runtime_error("run --method covariance: " + v.output);
    covariance = read_json(dir.path / "cov" / "report.json");
  }
};

const Reports& reports() {
  static const Reports r;
  return r;
}

/// `check` of `doc`: exit 2 and a message naming the pointer (and the claim, when given).
void expect_refused(const json& doc, const std::string& what, const std::string& pointer,
                    const std::string& claim = "") {
  TempDir d;
  const std::string f = d.write("report.json", doc.dump(1));
  const CliResult r = run_cli("check " + f);
  BOOST_TEST(r.status == 2, what << ": exit " << r.status << ": " << r.output);
  BOOST_TEST(r.output.find(f + ": " + pointer) != std::string::npos,
             what << ": " << pointer << " not named: " << r.output);
  if (!claim.empty())
    BOOST_TEST(r.output.find("claim " + claim) != std::string::npos,
               what << ": claim " << claim << " not named: " << r.output);
}

int check_status(const json& doc) {
  TempDir d;
  return run_cli("check " + d.write("report.json", doc.dump(1))).status;
}

}  // namespace

BOOST_AUTO_TEST_CASE(an_unedited_report_checks) {
  const Reports& r = reports();
  for (const json& v : r.monte_carlo["verdicts"]) BOOST_TEST(v["verdict"] == "pass", v.dump());
  BOOST_TEST(check_status(r.monte_carlo) == 0);
  BOOST_TEST(check_status(r.covariance) == 0);
}

// runs.failed = 50 with every verdict pass: as a bare edit (the counts disagree) and with
// every count made to agree (the verdicts then disagree with their failed runs).
BOOST_AUTO_TEST_CASE(failed_runs_edited_with_every_verdict_pass) {
  json j = reports().monte_carlo;
  j["runs"]["failed"] = 50;
  expect_refused(j, "failed = 50", "/runs/failed");
  j["runs"]["requested"] = 100;
  j["runs"]["succeeded"] = 50;
  j["runs"]["failed_fraction"] = 0.5;
  for (int i = 0; i < 50; ++i) j["failed_runs"].push_back({{"run", i}, {"reason", "edited"}});
  for (json& v : j["verdicts"]) {
    v["failed_runs"] = 50;
    v["failed_fraction"] = 0.5;
  }
  expect_refused(j, "50 of 100 failed, every count agreeing", "/verdicts/0/verdict",
                 "coarse_level");
  json per_verdict = reports().monte_carlo;
  per_verdict["verdicts"][1]["failed_runs"] = 3;
  expect_refused(per_verdict, "a verdict's own failed runs", "/verdicts/1/failed_runs",
                 "fine_azimuth");
}

BOOST_AUTO_TEST_CASE(a_pass_beside_a_three_sigma_above_its_bound) {
  json j = reports().monte_carlo;
  json& v = j["verdicts"][1];
  v["bound_arcsec"] = 10.0;
  v["three_sigma_arcsec"] = 66.0;
  v["three_sigma_ci95_arcsec"] = {60.0, 75.0};
  v["margin_arcsec"] = -56.0;
  expect_refused(j, "3 sigma 66 against 10", "/verdicts/1/statistical_verdict", "fine_azimuth");
  v["statistical_verdict"] = "fail";
  expect_refused(j, "3 sigma 66 against 10", "/verdicts/1/verdict", "fine_azimuth");
  // The covariance analysis' report is judged by the same rule.
  json c = reports().covariance;
  c["verdicts"][0]["bound_arcsec"] = 10.0;
  c["verdicts"][0]["three_sigma_arcsec"] = 66.0;
  c["verdicts"][0]["three_sigma_ci95_arcsec"] = {60.0, 75.0};
  c["verdicts"][0]["margin_arcsec"] = -56.0;
  c["verdicts"][0]["statistical_verdict"] = "fail";
  expect_refused(c, "covariance: 3 sigma 66 against 10", "/verdicts/0/verdict", "coarse_level");
}

BOOST_AUTO_TEST_CASE(a_null_three_sigma_marked_pass) {
  json j = reports().monte_carlo;
  j["verdicts"][0]["three_sigma_arcsec"] = nullptr;
  j["verdicts"][0]["margin_arcsec"] = nullptr;
  expect_refused(j, "null 3 sigma, interval kept", "/verdicts/0/three_sigma_ci95_arcsec",
                 "coarse_level");
  j["verdicts"][0]["three_sigma_ci95_arcsec"] = {nullptr, nullptr};
  expect_refused(j, "null 3 sigma and interval", "/verdicts/0/", "coarse_level");
  json wrong_type = reports().monte_carlo;
  wrong_type["verdicts"][0]["three_sigma_arcsec"] = "12";
  expect_refused(wrong_type, "a string 3 sigma", "/verdicts/0/three_sigma_arcsec");
}

BOOST_AUTO_TEST_CASE(negative_and_mistyped_counts) {
  json j = reports().monte_carlo;
  j["runs"]["failed"] = -5;
  expect_refused(j, "failed = -5", "/runs/failed");
  json k = reports().monte_carlo;
  k["runs"]["failed"] = 1.5;
  expect_refused(k, "failed = 1.5", "/runs/failed");
  json s = reports().monte_carlo;
  s["runs"]["succeeded"] = 3;
  expect_refused(s, "succeeded != requested - failed", "/runs/succeeded");
  json c = reports().monte_carlo;
  c["verdicts"][1]["consistency"]["consistent"] = false;
  expect_refused(c, "an edited consistency", "/verdicts/1/consistency/consistent", "fine_azimuth");
}

// A genuine indeterminate fine verdict (NEES out of its band, the statistical verdict pass)
// edited to pass: with its consistency there the rule refuses it, and deleting the
// consistency key does not take the rule away (every verdict of this format carries it,
// null for a coarse claim).
BOOST_AUTO_TEST_CASE(a_verdict_without_its_consistency_key) {
  json j = reports().monte_carlo;
  json& v = j["verdicts"][1];
  v["consistency"]["nees_mean"] = 10.0 * v["consistency"]["nees_band95"][1].get<double>();
  v["consistency"]["consistent"] = false;
  v["verdict"] = "indeterminate";
  BOOST_TEST(check_status(j) == 0);
  v["verdict"] = "pass";
  expect_refused(j, "a pass on an inconsistent filter", "/verdicts/1/verdict", "fine_azimuth");
  v.erase("consistency");
  expect_refused(j, "a fine pass, its consistency deleted", "/verdicts/1/consistency",
                 "fine_azimuth");
  json coarse = reports().monte_carlo;
  coarse["verdicts"][0].erase("consistency");
  expect_refused(coarse, "a coarse verdict, its null consistency deleted",
                 "/verdicts/0/consistency", "coarse_level");
}

// Edits consistent within the report but not with the case as run (/case/echo).
BOOST_AUTO_TEST_CASE(allowance_bound_and_acceptance_are_the_echoed_cases) {
  json j = reports().monte_carlo;  // the echo's allowance is 0
  j["runs"] = {{"requested", 100},
               {"succeeded", 50},
               {"failed", 50},
               {"failed_fraction", 0.5},
               {"failed_run_allowance", 0.5}};
  j["failed_runs"] = json::array();
  for (int i = 0; i < 50; ++i) j["failed_runs"].push_back({{"run", i}, {"reason", "edited"}});
  for (json& v : j["verdicts"]) {
    v["failed_runs"] = 50;
    v["failed_fraction"] = 0.5;
    v["failed_run_allowance"] = 0.5;
  }
  expect_refused(j, "50 of 100 failed within an edited allowance", "/runs/failed_run_allowance");
  json b = reports().monte_carlo;  // the echo's bound is 5000
  json& v = b["verdicts"][1];
  v["bound_arcsec"] = 100.0;
  v["three_sigma_arcsec"] = 66.0;
  v["three_sigma_ci95_arcsec"] = {60.0, 75.0};
  v["margin_arcsec"] = 34.0;
  expect_refused(b, "a bound edited to 100", "/verdicts/1/bound_arcsec", "fine_azimuth");
  json a = reports().monte_carlo;  // the echo's accept_inconsistent_filter is false
  a["requirements"]["accept_inconsistent_filter"] = true;
  a["verdicts"][1]["consistency"]["accept_inconsistent_filter"] = true;
  expect_refused(a, "an edited acceptance", "/requirements/accept_inconsistent_filter");
  json c = reports().covariance;
  c["verdicts"][0]["bound_arcsec"] = 100.0;
  c["verdicts"][0]["margin_arcsec"] = 100.0 - c["verdicts"][0]["three_sigma_arcsec"].get<double>();
  expect_refused(c, "covariance: a bound edited to 100", "/verdicts/0/bound_arcsec",
                 "coarse_level");
}

// The NEES band is recomputed with Boost's chi2 quantile: another libm may differ by an ulp
// (accepted, relative tolerance 1e-12), an edit does not.
BOOST_AUTO_TEST_CASE(a_nees_band_an_ulp_off_is_the_same_band) {
  for (const json* base : {&reports().monte_carlo, &reports().covariance}) {
    json j = *base;
    json& band = j["verdicts"][1]["consistency"]["nees_band95"];
    const double lo = band[0].get<double>(), hi = band[1].get<double>();
    band = {std::nextafter(lo, 0.0), std::nextafter(hi, 2.0 * hi)};
    BOOST_TEST(check_status(j) == 0, "an ulp wider: " << band.dump());
    band = {lo * (1.0 - 1e-6), hi};
    expect_refused(j, "1e-6 relative", "/verdicts/1/consistency/nees_band95", "fine_azimuth");
  }
}

// /failed_runs lists the lowest min(failed, kMaxListedFailures = 1000) failed runs.
BOOST_AUTO_TEST_CASE(failed_runs_lists_exactly_the_listed_failures) {
  json j = reports().monte_carlo;
  j["runs"] = {{"requested", 8},
               {"succeeded", 7},
               {"failed", 1},
               {"failed_fraction", 0.125},
               {"failed_run_allowance", 0.0}};
  for (json& v : j["verdicts"]) {
    v["failed_runs"] = 1;
    v["failed_fraction"] = 0.125;
    v["verdict"] = "fail";
  }
  j["failed_runs"] = {{{"run", 5}, {"reason", "CVODE failure"}}};
  BOOST_TEST(check_status(j) == 1);  // a genuine report: its claims failed
  j["failed_runs"] = json::array();
  expect_refused(j, "a failed run not listed", "/failed_runs");
  j["runs"] = {{"requested", 2000},
               {"succeeded", 800},
               {"failed", 1200},
               {"failed_fraction", 0.6},
               {"failed_run_allowance", 0.0}};
  for (json& v : j["verdicts"]) {
    v["failed_runs"] = 1200;
    v["failed_fraction"] = 0.6;
  }
  for (int i = 0; i < 1000; ++i) j["failed_runs"].push_back({{"run", i}, {"reason", "x"}});
  BOOST_TEST(check_status(j) == 1, "1000 of 1200 failed runs listed");
  j["failed_runs"].erase(999);
  expect_refused(j, "999 of 1200 failed runs listed", "/failed_runs");
}

// ---------------------------------------------------------------------------------------------
// Shards

namespace {

struct ShardText {
  std::string magic;
  json header;
  std::string payload;
};

ShardText read_shard(const fs::path& f) {
  const std::string b = slurp(f);
  const std::size_t l1 = b.find('\n'), l2 = b.find('\n', l1 + 1);
  return {b.substr(0, l1), json::parse(b.substr(l1 + 1, l2 - l1 - 1)), b.substr(l2 + 1)};
}

void write_shard(const fs::path& f, const ShardText& s) {
  std::ofstream(f, std::ios::binary) << s.magic << "\n" << s.header.dump() << "\n" << s.payload;
}

/// The header's hash field, whatever this build calls it (…fnv1a64).
std::string hash_key(const json& h) {
  for (const auto& [k, v] : h.items())
    if (k.size() >= 7 && k.compare(k.size() - 7, 7, "fnv1a64") == 0) return k;
  throw std::runtime_error("no hash field in the shard header " + h.dump());
}

/// What an editor who knows the file format does after an edit: the plain FNV-1a-64 of
/// the header without its hash, a newline and the payload, written back.
void recompute_plain_hash(ShardText& s) {
  const std::string key = hash_key(s.header);
  json h = s.header;
  h.erase(key);
  s.header[key] = platalign::fnv1a64(h.dump() + "\n" + s.payload);
}

/// Two shards of tiny_case() in `d`: run from `d` with the case named `spelling0` and
/// `spelling1` (relative to d).
void make_shards(const TempDir& d, const std::string& spelling0, const std::string& spelling1) {
  for (int i = 0; i < 2; ++i) {
    const std::string cmd = "cd " + d.path.string() + " && " + cli_path() + " run " +
                            (i == 0 ? spelling0 : spelling1) + " --shard " + std::to_string(i) +
                            "/2 --out p" + std::to_string(i) + ".shard --quiet";
    const CliResult r = run_shell(cmd);
    BOOST_TEST_REQUIRE(r.status == 0, cmd << ": " << r.output);
  }
}

CliResult merge(const TempDir& d, const std::string& out) {
  return run_cli("merge " + (d.path / "p0.shard").string() + " " + (d.path / "p1.shard").string() +
                 " --out " + (d.path / out).string() + " --quiet --no-html");
}

}  // namespace

BOOST_AUTO_TEST_CASE(merge_refuses_an_edited_shard_number) {
  TempDir d;
  d.write("case.json", tiny_case().dump());
  make_shards(d, "case.json", "case.json");
  BOOST_TEST_REQUIRE(merge(d, "ok").status == 0);
  const fs::path p1 = d.path / "p1.shard";
  const ShardText original = read_shard(p1);
  // A header number edited, the hash left as it was: damage.
  ShardText e = original;
  e.header["wall_s"] = e.header["wall_s"].get<double>() * 0.5;
  write_shard(p1, e);
  CliResult r = merge(d, "a");
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(r.output.find(p1.string()) != std::string::npos, r.output);
  // The same edit with the plain FNV-1a recomputed: still refused.
  recompute_plain_hash(e);
  write_shard(p1, e);
  r = merge(d, "b");
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(r.output.find(p1.string()) != std::string::npos, r.output);
  BOOST_TEST(!fs::exists(d.path / "b"));
  // A statistic in the payload edited (a byte in its middle), the plain hash recomputed.
  ShardText p = original;
  p.payload[p.payload.size() / 2] ^= 0x10;
  recompute_plain_hash(p);
  write_shard(p1, p);
  r = merge(d, "c");
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(r.output.find(p1.string()) != std::string::npos, r.output);
  // A number's text edited to another spelling of the same double (what a hash over the
  // parsed header would not see): an edit, refused.
  std::string text = slurp(d.path / "p0.shard");
  const std::string at = "\"wall_s\":";
  const std::size_t w = text.find(at) + at.size();
  const std::size_t end = text.find_first_of(",}", w);
  char spelled[64];
  std::snprintf(spelled, sizeof spelled, "%.17e", std::stod(text.substr(w, end - w)));
  text.replace(w, end - w, spelled);
  write_shard(p1, original);
  std::ofstream(d.path / "p0.shard", std::ios::binary) << text;
  r = merge(d, "d");
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(r.output.find((d.path / "p0.shard").string()) != std::string::npos, r.output);
}

BOOST_AUTO_TEST_CASE(merge_does_not_depend_on_how_the_case_path_is_spelled) {
  TempDir d;
  d.write("case.json", tiny_case().dump());
  fs::create_directories(d.path / "cases");
  d.write("cases/x.json", tiny_case().dump());
  fs::create_symlink(d.path / "cases" / "x.json", d.path / "link.json");
  const std::vector<std::pair<std::string, std::string>> spellings = {
      {"./cases/x.json", "cases/x.json"},
      {"cases/x.json", (d.path / "cases" / "x.json").string()},
      {"cases/x.json", "link.json"},
      {"cases/../cases/x.json", "cases//x.json"}};
  json reference;
  for (const auto& [a, b] : spellings) {
    make_shards(d, a, b);
    const CliResult r = merge(d, "m");
    BOOST_TEST(r.status == 0, a << " / " << b << ": " << r.output);
    if (r.status != 0) continue;
    json rep = read_json(d.path / "m" / "report.json");
    fs::remove_all(d.path / "m");
    if (reference.is_null())
      reference = rep["verdicts"];
    else
      BOOST_TEST(rep["verdicts"] == reference, a << " / " << b);
  }
}

// ---------------------------------------------------------------------------------------------
// report.md, 1-run reports, studies

namespace {

/// Is the character at `i` backslash-escaped (an odd number of backslashes before it)?
bool escaped(const std::string& line, std::size_t i) {
  std::size_t k = 0;
  while (k < i && line[i - 1 - k] == '\\') ++k;
  return k % 2 == 1;
}

/// The '|' of a Markdown line that are not backslash-escaped.
int cell_separators(const std::string& line) {
  int n = 0;
  for (std::size_t i = 0; i < line.size(); ++i)
    if (line[i] == '|' && !escaped(line, i)) ++n;
  return n;
}

/// The first Markdown construct a text could inject on `line` (outside a code block): a
/// tag (an unescaped '<'), a link or image (an unescaped "]("), an entity ("&lt;"); "" if none.
std::string injected(const std::string& line) {
  for (std::size_t i = 0; i < line.size(); ++i) {
    if (line[i] == '<' && !escaped(line, i)) return line.substr(i, 12);
    if (line.compare(i, 2, "](") == 0 && !escaped(line, i) && line.compare(i, 3, "](#") != 0 &&
        line.compare(i, 8, "](plots/") != 0)
      return line.substr(i, 12);
    if (line.compare(i, 4, "&lt;") == 0) return line.substr(i, 12);
  }
  return "";
}

}  // namespace

BOOST_AUTO_TEST_CASE(report_md_escapes_what_index_html_escapes) {
  TempDir d;
  json c = tiny_case();
  c["description"] =
      "<script>alert(1)</script> a|b \\| `code` *x* line1\nline2\r\n[l](http://e) &lt;i&gt;";
  // A legal file name with a backslash before a pipe, a tag and a backtick.
  const std::string name = "we\\|ird<b>`x`.json";
  std::ofstream(d.path / name) << c.dump();
  const fs::path out = d.path / "o";
  const CliResult r =
      run_cli("run '" + (d.path / name).string() + "' --out " + out.string() + " --quiet");
  BOOST_TEST_REQUIRE(r.status == 0, r.output);
  const std::string md = slurp(out / "report.md");
  const std::string html = slurp(out / "index.html");
  BOOST_TEST(html.find("<script>alert") == std::string::npos);
  // Outside the fenced code blocks (where nothing is markup): no tag, link or entity made
  // of the text; every table row has the cells of its head (the case file's row two cells,
  // 3 separators); no carriage return.
  std::istringstream lines(md);
  bool seen = false, code = false;
  for (std::string line; std::getline(lines, line);) {
    BOOST_TEST(line.find('\r') == std::string::npos);
    if (line.rfind("```", 0) == 0) code = !code;
    if (code || line.rfind("<a id=\"", 0) == 0) continue;  // the writer's own anchors
    BOOST_TEST(injected(line).empty(), injected(line) << " in: " << line);
    if (line.rfind("| case file |", 0) == 0) {
      seen = true;
      BOOST_TEST(cell_separators(line) == 3, line);
    }
  }
  BOOST_TEST(seen, md);
  // The description stays on one line.
  BOOST_TEST(md.find("line1 line2") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(a_one_run_report_writes_null_for_undefined_statistics) {
  TempDir d;
  const std::string c = d.write("case.json", tiny_case().dump());
  const fs::path out = d.path / "o";
  const CliResult r = run_cli("run " + c + " --runs 1 --out " + out.string() + " --quiet");
  BOOST_TEST_REQUIRE(r.status == 0, r.output);
  const json j = read_json(out / "report.json");
  for (const json& v : j["verdicts"]) {
    BOOST_TEST(v["three_sigma_arcsec"].is_null(), v.dump());
    BOOST_TEST(v["margin_arcsec"].is_null(), v.dump());
    BOOST_TEST(v["three_sigma_ci95_arcsec"][0].is_null(), v.dump());
    BOOST_TEST(v["verdict"] == "indeterminate", v.dump());
  }
  for (const char* phase : {"coarse", "fine"}) {
    const json& beta = j["phases"][phase]["beta_arcsec"];
    BOOST_TEST(beta["std"].is_null(), beta.dump());
    BOOST_TEST(beta["three_sigma"].is_null(), beta.dump());
    BOOST_TEST(beta["mean"].is_number(), beta.dump());  // the mean of one run is defined
    for (const json& s : j["envelopes"][phase]["beta_arcsec"]["std"])
      BOOST_TEST(s.is_null(), phase);
  }
  // check reads it back (null where undefined is what it expects), the page says n/a.
  const CliResult k = run_cli("check " + (out / "report.json").string());
  BOOST_TEST(k.status == 0, k.output);
  BOOST_TEST(slurp(out / "index.html").find("n/a") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(a_study_whose_base_case_is_a_folder_says_so) {
  TempDir d;
  fs::create_directories(d.path / "cases.d");
  const json study = {{"schema", "platalign-study/1"},
                      {"name", "folder_base"},
                      {"base_case", "cases.d"},
                      {"runs", 2},
                      {"axes", {{{"key", "/site/latitude_deg"}, {"values", {10.0, 20.0}}}}}};
  const std::string f = d.write("study.json", study.dump());
  const fs::path out = d.path / "o";
  const CliResult r = run_cli("sweep " + f + " --out " + out.string() + " --quiet");
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(r.output.find(f + ": /base_case") != std::string::npos, r.output);
  BOOST_TEST(r.output.find("a folder") != std::string::npos, r.output);
  BOOST_TEST(!fs::exists(out));
}

// ---------------------------------------------------------------------------------------------
// The memory estimate against the measured peak RSS (not timed): the baseline at 8640 s,
// 2 runs on one thread, through /usr/bin/time. The estimate is read from the refusal under
// PLATALIGN_MAX_MEMORY_MB=1. Before the workspaces and the kept run were counted it was
// 0.0858 GiB against about 170 MB measured (-46 %).
BOOST_AUTO_TEST_CASE(memory_estimate_is_within_25_percent_of_the_peak_rss) {
#if defined(__SANITIZE_ADDRESS__)
  BOOST_TEST_MESSAGE("skipped under AddressSanitizer: its shadow memory is not the tool's");
  return;
#endif
  if (!fs::exists("/usr/bin/time")) {
    BOOST_TEST_MESSAGE("skipped: no /usr/bin/time to measure the peak RSS");
    return;
  }
  TempDir d;
  json c = read_json(fs::path(PLATALIGN_SOURCE_DIR) / "cases" / "paper_baseline.json");
  c["timing"]["total_duration_s"] = 8640.0;
  c["name"] = "long_8640";
  const std::string f = d.write("long.json", c.dump());
  const std::string args = "run " + f + " --runs 2 --threads 1 --quiet --no-html --out ";
  const CliResult refused =
      run_shell("PLATALIGN_MAX_MEMORY_MB=1 " + cli_path() + " " + args + (d.path / "x").string());
  BOOST_TEST_REQUIRE(refused.status == 2, refused.output);
  const std::string tag = "need an estimated ";
  const std::size_t at = refused.output.find(tag);
  BOOST_TEST_REQUIRE(at != std::string::npos, refused.output);
  const double estimate_bytes =
      std::stod(refused.output.substr(at + tag.size())) * 1024.0 * 1024.0 * 1024.0;
  const fs::path rss = d.path / "rss.txt";
  const CliResult run = run_shell("/usr/bin/time -f %M -o " + rss.string() + " " + cli_path() +
                                  " " + args + (d.path / "o").string());
  BOOST_TEST_REQUIRE(run.status == 0, run.output);
  const double measured_bytes = std::stod(slurp(rss)) * 1024.0;  // kB
  BOOST_TEST_MESSAGE("estimate " << estimate_bytes / 1e6 << " MB, peak RSS " << measured_bytes / 1e6
                                 << " MB");
  BOOST_TEST(
      std::abs(estimate_bytes / measured_bytes - 1.0) <= 0.25,
      "estimate " << estimate_bytes / 1e6 << " MB, peak RSS " << measured_bytes / 1e6 << " MB");
}
