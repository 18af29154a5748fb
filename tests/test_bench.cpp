#define BOOST_TEST_MODULE bench
// Unit tests of src/bench.hpp: the figures are measured, and reproducibility is judged
// bit for bit, NaN-aware.
#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "bench.hpp"
#include "support/cases.hpp"

using namespace platalign;

BOOST_AUTO_TEST_CASE(monte_carlo_rows_and_reproducibility) {
  // 40 runs: three blocks of kStatsBlockRuns, so two threads share them.
  const McBench b = bench_monte_carlo(test::short_case(30.0), 40, {1, 2}, 2);
  // pair, then thread count, then reference before streamed
  BOOST_REQUIRE(b.rows.size() == 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    BOOST_TEST(b.rows[i].pair == static_cast<int>(i / 4));
    BOOST_TEST(b.rows[i].threads == (i / 2 % 2 == 0 ? 1 : 2));
    BOOST_TEST(b.rows[i].engine == (i % 2 == 0 ? "reference" : "streamed"));
    BOOST_TEST(b.rows[i].wall_s > 0.0);
    // 20 s of 0.1 s torque periods and 20 1-s filter epochs per run: both phases timed
    BOOST_TEST(b.rows[i].ns_per_torque_period > 0.0);
    BOOST_TEST(b.rows[i].ns_per_filter_epoch > 0.0);
  }
  BOOST_TEST(b.rows[0].speedup == 1.0);
  BOOST_TEST(b.rows[2].speedup == b.rows[0].wall_s / b.rows[2].wall_s);
  BOOST_TEST(b.torque_periods == 300);
  BOOST_TEST(b.filter_epochs == 20);
  BOOST_REQUIRE(b.summary.size() == 2u);
  for (const auto& s : b.summary) {
    BOOST_TEST(s.ratios.size() == 2u);
    BOOST_TEST(s.ratio_median == 0.5 * (s.ratios[0] + s.ratios[1]));  // median of two
  }
  BOOST_TEST(b.summary[0].ratios[1] == b.rows[4].wall_s / b.rows[5].wall_s);
  BOOST_TEST(b.identical_across_threads);
  BOOST_TEST(b.identical_across_engines);
  const nlohmann::json j = b.to_json();
  BOOST_TEST(j["rows"].size() == 8u);
  BOOST_TEST(j["summary"].size() == 2u);
  BOOST_TEST(j["identical_across_engines"].get<bool>());
  BOOST_TEST(j["identical_across_threads"].get<bool>());
}

// Failed runs are NaN in every thread count; NaN != NaN must not read as "not identical".
BOOST_AUTO_TEST_CASE(failed_runs_are_not_a_false_alarm) {
  Case c = test::short_case(30.0);
  c.fine.feedback_sign = -1;  // every run diverges
  const McBench b = bench_monte_carlo(c, 4, {1, 2});
  BOOST_TEST(b.identical_across_threads);
}

BOOST_AUTO_TEST_CASE(truth_integrators_agree) {
  const std::vector<TruthBenchRow> rows = bench_truth(test::short_case(30.0));
  BOOST_REQUIRE(rows.size() == 2u);
  BOOST_TEST(rows[0].integrator == "factored");
  BOOST_TEST(rows[1].max_diff_rad < 1e-10);
  BOOST_TEST(rows[1].cvode.solves > rows[0].cvode.solves);
}

// Commands timed in turn: one wall time per pair each, in the order given, the first
// non-zero exit status kept, and the per-pair ratios and medians by their definitions.
BOOST_AUTO_TEST_CASE(commands_in_turn_and_their_ratios) {
  BOOST_TEST(median({}) == 0.0);
  BOOST_TEST(median({3.0, 1.0, 2.0}) == 2.0);
  BOOST_TEST(median({4.0, 1.0, 2.0, 3.0}) == 2.5);
  std::vector<ProcessSeries> cmds = {ProcessSeries::of("ok", "true", "/bin/true", {}, 1),
                                     ProcessSeries::of("bad", "false", "/bin/false", {}, 1)};
  bench_in_turn(cmds, 3);
  for (const ProcessSeries& c : cmds) {
    BOOST_TEST(c.wall_s.size() == 3u);
    BOOST_TEST(c.median_wall_s == median(c.wall_s));
    BOOST_TEST(c.mc_wall_s.empty());  // no report to read
  }
  BOOST_TEST(cmds[0].exit_status == 0);
  BOOST_TEST(cmds[1].exit_status == 1);
  const std::vector<double> r = pair_ratios(cmds[0], cmds[1]);
  BOOST_TEST_REQUIRE(r.size() == 3u);
  for (int p = 0; p < 3; ++p) BOOST_TEST(r[p] == cmds[0].wall_s[p] / cmds[1].wall_s[p]);
  // The Monte Carlo's own times, when the series carry them.
  ProcessSeries a = cmds[0], b = cmds[1];
  a.mc_wall_s = {2.0, 3.0};
  b.mc_wall_s = {1.0, 2.0};
  BOOST_TEST(pair_ratios(a, b, true) == std::vector<double>({2.0, 1.5}));
  // A command that should have written a report and did not: said, not a silent zero.
  std::vector<ProcessSeries> missing = {ProcessSeries::of("ok", "true", "/bin/true", {}, 1)};
  missing[0].report_dir = "/nonexistent/platalign-bench";
  BOOST_CHECK_THROW(bench_in_turn(missing, 1), std::runtime_error);
  // A report without /performance/wall_s (or not an object) is said the same way.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "platalign_test_bench_report";
  std::filesystem::create_directories(dir);
  for (const char* doc :
       {"{\"performance\": {}}", "[1, 2]", "{\"performance\": {\"wall_s\": \"x\"}}"}) {
    std::ofstream(dir / "report.json") << doc;
    std::vector<ProcessSeries> bad = {ProcessSeries::of("ok", "true", "/bin/true", {}, 1)};
    bad[0].report_dir = dir.string();
    BOOST_CHECK_THROW(bench_in_turn(bad, 1), std::runtime_error);
  }
  std::ofstream(dir / "report.json") << "{\"performance\": {\"wall_s\": 0.25}}";
  std::vector<ProcessSeries> good = {ProcessSeries::of("ok", "true", "/bin/true", {}, 1)};
  good[0].report_dir = dir.string();
  bench_in_turn(good, 2);
  BOOST_TEST(good[0].mc_wall_s == std::vector<double>({0.25, 0.25}));
  std::filesystem::remove_all(dir);
}
