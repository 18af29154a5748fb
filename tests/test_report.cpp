#define BOOST_TEST_MODULE report
#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <fstream>

#include "report.hpp"
#include "support/cases.hpp"
#include "units.hpp"

using namespace platalign;
using nlohmann::json;
namespace fs = std::filesystem;

BOOST_AUTO_TEST_CASE(report_has_every_documented_section) {
  const Case c =
      test::make_case({{"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 40.0}}},
                       {"claims",
                        {{{"id", "fine_azimuth"},
                          {"phase", "fine"},
                          {"quantity", "azimuth"},
                          {"bound_arcsec", 20.0},
                          {"by_time_s", 40.0}}}}});
  McOptions o;
  o.runs = 12;
  const McData d = run_monte_carlo(c, o);
  const json r = build_report(c, d, o, {"x.json", 1.0});
  for (const char* k :
       {"schema", "tool", "case", "reference", "requirements", "assumptions", "seed", "runs",
        "failed_runs", "performance", "phases", "coarse_solver_comparison", "envelopes", "verdicts",
        "predictions", "sample_run", "per_run", "covariance_analysis"})
    BOOST_TEST(r.contains(k), "missing " << k);
  // The covariance analysis beside the Monte Carlo: one comparison per claim, whose
  // Monte Carlo 3 sigma is the verdict's.
  const json& ca = r["covariance_analysis"];
  BOOST_TEST(ca["available"] == true);
  BOOST_TEST(ca["comparison"].size() == r["verdicts"].size());
  for (std::size_t k = 0; k < ca["comparison"].size(); ++k) {
    BOOST_TEST(ca["comparison"][k]["id"] == r["verdicts"][k]["id"]);
    BOOST_TEST(ca["comparison"][k]["monte_carlo_three_sigma_arcsec"] ==
               r["verdicts"][k]["three_sigma_arcsec"]);
    BOOST_TEST(ca["comparison"][k]["ratio_monte_carlo_over_lincov"].get<double>() > 0.0);
  }
  BOOST_TEST(ca["fine"]["t_s"].size() == r["envelopes"]["fine"]["t_s"].size());
  BOOST_TEST(ca["coarse"]["t_s"] == r["envelopes"]["coarse"]["t_s"]);
  // Not the paper's experiment: no paper numbers in the report.
  BOOST_TEST(r["reference"] == "none");
  BOOST_TEST(!r.contains("paper_table2"));
  BOOST_TEST(r["requirements"]["claims_from"] == "claims");
  BOOST_TEST(r["schema"] == kReportSchema);
  BOOST_TEST(r["envelopes"]["fine"]["t_s"].size() == 30u);
  BOOST_TEST(r["envelopes"]["fine"]["beta_arcsec"]["three_sigma"].size() == 30u);
  BOOST_TEST(r["per_run"]["fine_beta_arcsec"].size() == 12u);
  // The phase statistic equals 3 x sample std of the per-run values (arcsec).
  double m = 0, ss = 0;
  const auto& v = r["per_run"]["fine_beta_arcsec"];
  for (const auto& x : v) m += x.get<double>() / 12.0;
  for (const auto& x : v) ss += (x.get<double>() - m) * (x.get<double>() - m);
  BOOST_TEST(
      r["phases"]["fine"]["beta_arcsec"]["three_sigma"].get<double>() == 3.0 * std::sqrt(ss / 11.0),
      boost::test_tools::tolerance(1e-12));
  // The last envelope epoch is the end-of-phase statistic.
  BOOST_TEST(r["envelopes"]["fine"]["beta_arcsec"]["three_sigma"].back().get<double>() ==
                 r["phases"]["fine"]["beta_arcsec"]["three_sigma"].get<double>(),
             boost::test_tools::tolerance(1e-6));  // float series vs double finals
  BOOST_TEST(r["verdicts"].size() == 1u);
  // Without the analysis (a sweep point, a budget's Monte Carlo): the section says so, and
  // everything else is the same document.
  ReportContext no_lincov{"x.json", 1.0};
  no_lincov.covariance_analysis = false;
  json q = build_report(c, d, o, no_lincov);
  BOOST_TEST(q["covariance_analysis"]["available"] == false);
  BOOST_TEST(q["covariance_analysis"]["reason"].get<std::string>().find("not requested") == 0u);
  json full = r;
  for (json* x : {&q, &full}) {
    x->erase("covariance_analysis");
    x->erase("performance");
    x->erase("generated_utc");
  }
  BOOST_TEST(q == full);
}

BOOST_AUTO_TEST_CASE(atomic_write_replaces_whole_file_and_leaves_no_temp) {
  const fs::path dir = fs::temp_directory_path() / "platalign_test_atomic";
  fs::remove_all(dir);
  const std::string f = (dir / "sub" / "report.json").string();
  write_file_atomic(f, "first");
  write_file_atomic(f, "second");
  std::ifstream in(f);
  std::string s;
  std::getline(in, s);
  BOOST_TEST(s == "second");
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir / "sub")) {
    (void)e;
    ++n;
  }
  BOOST_TEST(n == 1);  // no temporary left behind
  // An unwritable target throws and leaves nothing.
  BOOST_CHECK_THROW(write_file_atomic("/proc/platalign/forbidden.json", "x"), std::exception);
  fs::remove_all(dir);
}

namespace {

/// A short Monte Carlo's report.
json short_report(const json& overrides, int runs = 12) {
  json o = {{"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 40.0}}}};
  o.merge_patch(overrides);
  const Case c = test::make_case(o);
  McOptions opt;
  opt.runs = runs;
  const McData d = run_monte_carlo(c, opt);
  return build_report(c, d, opt, {"x.json", 1.0});
}

}  // namespace

// A case that says it is the paper's experiment carries the paper's Table 2 (the data file
// on disk, compiled in); its claims come from the requirements when it states them.
BOOST_AUTO_TEST_CASE(paper_table2_only_for_a_paper_reference) {
  std::ifstream in(fs::path(PLATALIGN_SOURCE_DIR) / "src" / "data" / "paper_table2.json");
  BOOST_REQUIRE(in);
  const json table = json::parse(in);
  const json paper = short_report(
      {{"reference", "paper"}, {"requirements", {{"fine", {{"azimuth_arcsec", 20.0}}}}}});
  BOOST_TEST(paper["reference"] == "paper");
  BOOST_REQUIRE(paper.contains("paper_table2"));
  BOOST_TEST(paper["paper_table2"] == table);
  BOOST_TEST(paper["requirements"]["claims_from"] == "requirements");
  BOOST_TEST(paper["verdicts"].size() == 1u);
  BOOST_TEST(paper["verdicts"][0]["source"] == "requirements");
  // No requirements, no reference: no claims, no verdicts, no paper.
  const json none = short_report(json::object());
  BOOST_TEST(none["reference"] == "none");
  BOOST_TEST(!none.contains("paper_table2"));
  BOOST_TEST(none["requirements"]["claims_from"] == "none");
  BOOST_TEST(none["verdicts"].empty());
}

// Every fine verdict says which NEES it rests on: at the end of the run exactly the
// report's /phases/fine/nees (mean, band); a coarse verdict rests on none.
BOOST_AUTO_TEST_CASE(verdicts_carry_the_filter_consistency) {
  const json r = short_report({{"requirements",
                                {{"coarse", {{"azimuth_arcsec", 1e4}}},
                                 {"fine", {{"azimuth_arcsec", 1e4}, {"level_arcsec", 1e4}}}}}});
  BOOST_REQUIRE(r["verdicts"].size() == 3u);
  BOOST_TEST(r["verdicts"][0]["phase"] == "coarse");
  BOOST_TEST(r["verdicts"][0]["consistency"].is_null());
  const json& nees = r["phases"]["fine"]["nees"];
  for (std::size_t i = 1; i < 3; ++i) {
    const json& c = r["verdicts"][i]["consistency"];
    BOOST_TEST(r["verdicts"][i]["evaluated_at_s"].get<double>() == 40.0);
    BOOST_TEST(c["at_s"].get<double>() == 40.0);
    BOOST_TEST(c["nees_mean"] == nees["mean"]);
    BOOST_TEST(c["nees_band95"] == nees["band95"]);
    BOOST_TEST(c["consistent"] == nees["consistent"]);
    BOOST_TEST(c["nees_dof"].get<int>() == 9);
    BOOST_TEST(c["nees_runs"].get<int>() == 12);
    BOOST_TEST(c["accept_inconsistent_filter"] == false);
    // The verdict follows the rule: indeterminate exactly when the filter is inconsistent.
    const bool consistent = c["consistent"].get<bool>();
    BOOST_TEST((r["verdicts"][i]["verdict"] == "indeterminate") == !consistent);
    BOOST_TEST(r["verdicts"][i]["statistical_verdict"] == "pass");
  }
}
