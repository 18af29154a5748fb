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
  for (const char* k : {"schema", "tool", "case", "assumptions", "seed", "runs", "failed_runs",
                        "performance", "phases", "coarse_solver_comparison", "envelopes",
                        "verdicts", "paper_table2", "predictions", "sample_run", "per_run"})
    BOOST_TEST(r.contains(k), "missing " << k);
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
