#define BOOST_TEST_MODULE sweep_cli
// `platalign sweep` end to end: a study-file mistake is exit 2 naming the file and the
// pointer with nothing written; a sweep publishes study.json, study.csv, index.html,
// study.md and plots/; a point equals the same case run by `platalign run`; the output is
// the same at any --jobs/--threads; --strict; validation records.
#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "support/run_cli.hpp"
#include "support/temp_dir.hpp"
#include "support/xml_check.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using platalign::test::CliResult;
using platalign::test::run_cli;
using platalign::test::slurp;
using platalign::test::TempDir;

namespace {

json base_case() {
  return {{"schema", "platalign-case/1"},
          {"name", "cli_sweep_base"},
          {"site", {{"latitude_deg", 28.2}, {"longitude_deg", 112.9}}},
          {"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 40.0}}},
          {"requirements",
           {{"coarse", {{"azimuth_arcsec", 300.0}}}, {"fine", {{"azimuth_arcsec", 2000.0}}}}},
          {"monte_carlo", {{"seed", 3}, {"runs", 8}}}};
}

/// The case of point 3 of the test study (latitude 45, rate 8 deg/s), built by hand.
json point3_case() {
  json c = base_case();
  c["site"]["latitude_deg"] = 45.0;
  c["schedule"] = {{"coarse", {{"preset", "static"}}},
                   {"fine", {{"preset", "single_axis"}, {"axis", "y"}, {"rate_deg_per_s", 8.0}}}};
  return c;
}

json study() {
  return {{"schema", "platalign-study/1"},
          {"name", "cli_study"},
          {"base_case", "base.json"},
          {"axes",
           {{{"key", "/site/latitude_deg"}, {"values", {20.0, 45.0}}, {"unit", "deg"}},
            {{"key", "/schedule/fine/rate_deg_per_s"},
             {"range", {{"from", 2}, {"to", 8}, {"count", 2}, {"spacing", "log"}}}}}}};
}

struct Setup {
  TempDir dir;
  std::string study_file;
  explicit Setup(const json& s = study()) {
    dir.write("base.json", base_case().dump());
    study_file = dir.write("study.json", s.dump());
  }
  fs::path out(const std::string& name = "out") const { return dir.path / name; }
};

json without_volatile(json doc) {
  doc.erase("performance");
  doc.erase("generated_utc");
  return doc;
}

void expect_refused(const json& s, const std::string& pointer) {
  Setup st(s);
  const CliResult r = run_cli("sweep " + st.study_file + " --out " + st.out().string());
  BOOST_TEST(r.status == 2, "exit " << r.status << " for " << pointer << ": " << r.output);
  BOOST_TEST(r.output.find(st.study_file + ": " + pointer) != std::string::npos,
             "message does not name the file and " << pointer << ": " << r.output);
  BOOST_TEST(!fs::exists(st.out()), "output written for a refused study");
}

}  // namespace

BOOST_AUTO_TEST_CASE(study_file_mistakes_exit_2_with_nothing_written) {
  json s = study();
  s["axes"][0]["key"] = "/site/latitud_deg";
  expect_refused(s, "/axes/0/key");
  s = study();
  s["combine"] = "zip";
  s["axes"][1]["range"]["count"] = 3;
  expect_refused(s, "/axes/1/range/count");
  s = study();
  s["axes"][1]["range"]["from"] = 0;
  expect_refused(s, "/axes/1/range/from");
  s = study();
  s["axes"][1]["range"]["count"] = 0;
  expect_refused(s, "/axes/1/range/count");
  s = study();
  s["extra"] = true;
  expect_refused(s, "/extra");
}

BOOST_AUTO_TEST_CASE(sweep_publishes_its_outputs_and_a_point_equals_run) {
  Setup st;
  const CliResult r = run_cli("sweep " + st.study_file + " --out " + st.out().string());
  BOOST_TEST_REQUIRE(r.status == 0, r.output);
  for (const char* f : {"study.json", "study.csv", "index.html", "study.md"})
    BOOST_TEST(fs::exists(st.out() / f), f);
  for (const char* p :
       {"axis0_fine_three_sigma", "axis1_coarse_three_sigma", "axis0_time_to_bound_fine_azimuth",
        "map_verdict_fine_azimuth", "map_time_to_bound_coarse_azimuth", "fine_beta_envelopes"})
    BOOST_TEST(fs::exists(st.out() / "plots" / (std::string(p) + ".svg")), p);
  const std::string html = slurp(st.out() / "index.html");
  BOOST_CHECK_NO_THROW(platalign::test::XmlParser(html).parse());
  // its numbers carry the pointer they came from
  BOOST_TEST(html.find("data-key=\"/points/3/phases/fine/beta_arcsec/three_sigma\"") !=
             std::string::npos);
  const json doc = json::parse(slurp(st.out() / "study.json"));
  BOOST_TEST(doc.at("schema") == "platalign-study-report/1");
  BOOST_TEST_REQUIRE(doc.at("points").size() == 4u);
  BOOST_TEST(doc.at("axes").at(1).at("spacing") == "log");

  // point 3 = latitude 45, rate 8: the same case run by `platalign run` gives the same numbers
  const std::string case_file = st.dir.write("point3.json", point3_case().dump());
  const CliResult run =
      run_cli("run " + case_file + " --no-html --quiet --out " + st.out("run").string());
  BOOST_TEST_REQUIRE(run.status == 0, run.output);
  const json rep = json::parse(slurp(st.out("run") / "report.json"));
  const json& p = doc.at("points").at(3);
  BOOST_TEST(p.at("values") == json({45.0, 8.0}));
  for (const char* phase : {"coarse", "fine"})
    for (const char* a : {"alpha_arcsec", "beta_arcsec", "gamma_arcsec"}) {
      const json& sp = p.at("phases").at(phase).at(a);
      const json& rp = rep.at("phases").at(phase).at(a);
      BOOST_TEST(sp.at("three_sigma") == rp.at("three_sigma"), phase << " " << a);
      BOOST_TEST(sp.at("three_sigma_ci95") == rp.at("three_sigma_ci95"), phase << " " << a);
    }
  for (std::size_t k = 0; k < rep.at("verdicts").size(); ++k) {
    BOOST_TEST(p.at("verdicts").at(k).at("time_to_bound_s") ==
               rep.at("verdicts").at(k).at("time_to_bound_s"));
    BOOST_TEST(p.at("verdicts").at(k).at("verdict") == rep.at("verdicts").at(k).at("verdict"));
  }
}

BOOST_AUTO_TEST_CASE(same_study_json_at_any_jobs_and_threads) {
  Setup st;
  const CliResult a =
      run_cli("sweep " + st.study_file + " --no-html --quiet --jobs 1 --threads 1 --out " +
              st.out("a").string());
  const CliResult b =
      run_cli("sweep " + st.study_file + " --no-html --quiet --jobs 4 --threads 2 --out " +
              st.out("b").string());
  BOOST_TEST_REQUIRE(a.status == 0, a.output);
  BOOST_TEST_REQUIRE(b.status == 0, b.output);
  const json da = json::parse(slurp(st.out("a") / "study.json"));
  const json db = json::parse(slurp(st.out("b") / "study.json"));
  BOOST_TEST(without_volatile(da).dump() == without_volatile(db).dump());
  BOOST_TEST(slurp(st.out("a") / "study.csv") == slurp(st.out("b") / "study.csv"));
  BOOST_TEST(db.at("performance").at("jobs") == 2);  // at most the threads
  BOOST_TEST(!fs::exists(st.out("a") / "index.html"));
}

BOOST_AUTO_TEST_CASE(strict_exits_1_when_a_claim_fails_and_failed_points_do_not) {
  json s = study();
  s["overrides"] = {{"requirements", {{"fine", {{"azimuth_arcsec", 0.001}}}}}};
  s["axes"][0]["values"] = {20.0, 95.0};  // 95 deg: a failed point, recorded
  Setup st(s);
  const CliResult plain =
      run_cli("sweep " + st.study_file + " --no-html --quiet --out " + st.out("p").string());
  BOOST_TEST(plain.status == 0, plain.output);
  const json doc = json::parse(slurp(st.out("p") / "study.json"));
  BOOST_TEST(doc.at("summary").at("failed") == 2);
  BOOST_TEST(doc.at("points").at(2).at("status") == "failed");
  const CliResult strict = run_cli("sweep " + st.study_file + " --no-html --quiet --strict --out " +
                                   st.out("s").string());
  BOOST_TEST(strict.status == 1, strict.output);
  BOOST_TEST(fs::exists(st.out("s") / "study.json"));  // written before the exit status
}

BOOST_AUTO_TEST_CASE(validation_record_needs_force_and_default_folder) {
  Setup st;
  fs::create_directories(st.out());
  st.dir.write("out/VALIDATION_RECORD", "record\n");
  const CliResult r =
      run_cli("sweep " + st.study_file + " --no-html --quiet --out " + st.out().string());
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(!fs::exists(st.out() / "study.json"));
  const CliResult f =
      run_cli("sweep " + st.study_file + " --no-html --quiet --force --out " + st.out().string());
  BOOST_TEST(f.status == 0, f.output);
  BOOST_TEST(fs::exists(st.out() / "study.json"));
  // without --out: platalign-out/<study name> in the working directory
  const CliResult d = platalign::test::run_shell("cd " + st.dir.path.string() + " && " +
                                                 platalign::test::cli_path() + " sweep " +
                                                 st.study_file + " --no-html --quiet");
  BOOST_TEST(d.status == 0, d.output);
  BOOST_TEST(fs::exists(st.dir.path / "platalign-out" / "cli_study" / "study.csv"));
}

BOOST_AUTO_TEST_CASE(covariance_method_publishes_a_study_a_point_equals_run_covariance) {
  Setup st;
  const CliResult r =
      run_cli("sweep " + st.study_file + " --method covariance --quiet --out " + st.out().string());
  BOOST_TEST_REQUIRE(r.status == 0, r.output);
  for (const char* f : {"study.json", "study.csv", "index.html", "study.md"})
    BOOST_TEST(fs::exists(st.out() / f), f);
  for (const char* p : {"axis0_fine_three_sigma", "map_verdict_fine_azimuth",
                        "map_time_to_bound_coarse_azimuth", "fine_beta_envelopes"})
    BOOST_TEST(fs::exists(st.out() / "plots" / (std::string(p) + ".svg")), p);
  const json doc = json::parse(slurp(st.out() / "study.json"));
  BOOST_TEST(doc.at("study").at("method") == "covariance");
  BOOST_TEST(doc.at("summary").at("failed") == 0);
  const std::string html = slurp(st.out() / "index.html");
  BOOST_CHECK_NO_THROW(platalign::test::XmlParser(html).parse());
  BOOST_TEST(html.find("linear covariance analysis of its case") != std::string::npos);
  BOOST_TEST(html.find("Every point is a full Monte Carlo") == std::string::npos);
  BOOST_TEST(slurp(st.out() / "study.md").find("linear covariance") != std::string::npos);

  // point 3 = latitude 45, rate 8: `run --method covariance` of the same case gives the
  // same verdicts
  const std::string case_file = st.dir.write("point3.json", point3_case().dump());
  const CliResult run =
      run_cli("run " + case_file + " --method covariance --quiet --out " + st.out("run").string());
  BOOST_TEST_REQUIRE(run.status == 0, run.output);
  const json rep = json::parse(slurp(st.out("run") / "report.json"));
  const json& p = doc.at("points").at(3);
  BOOST_TEST(p.at("method") == "covariance");
  BOOST_TEST_REQUIRE(p.at("verdicts").size() == rep.at("verdicts").size());
  for (std::size_t k = 0; k < rep.at("verdicts").size(); ++k)
    for (const char* key : {"id", "three_sigma_arcsec", "three_sigma_ci95_arcsec", "margin_arcsec",
                            "time_to_bound_s", "verdict", "statistical_verdict"})
      BOOST_TEST(p.at("verdicts").at(k).at(key) == rep.at("verdicts").at(k).at(key),
                 "verdict " << k << " " << key);
}

BOOST_AUTO_TEST_CASE(method_spellings_and_a_bad_method) {
  Setup st;
  for (const char* m : {"montecarlo", "monte_carlo"}) {
    const CliResult r = run_cli("sweep " + st.study_file + " --method " + m +
                                " --no-html --quiet --out " + st.out(m).string());
    BOOST_TEST_REQUIRE(r.status == 0, r.output);
    const json doc = json::parse(slurp(st.out(m) / "study.json"));
    BOOST_TEST(doc.at("study").at("method") == "monte_carlo");
    BOOST_TEST(doc.at("points").at(0).at("method") == "monte_carlo");
  }
  const CliResult bad = run_cli("sweep " + st.study_file + " --method lincov --no-html --out " +
                                st.out("bad").string());
  BOOST_TEST(bad.status == 2, bad.output);
  BOOST_TEST(bad.output.find("--method") != std::string::npos, bad.output);
  BOOST_TEST(!fs::exists(st.out("bad")));
}
