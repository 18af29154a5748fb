#define BOOST_TEST_MODULE bench
// Unit tests of src/bench.hpp: the figures are measured, and reproducibility is judged
// bit for bit, NaN-aware.
#include <boost/test/unit_test.hpp>

#include "bench.hpp"
#include "support/cases.hpp"

using namespace platalign;

BOOST_AUTO_TEST_CASE(monte_carlo_rows_and_reproducibility) {
  // 40 runs: three blocks of kStatsBlockRuns, so two threads share them.
  const McBench b = bench_monte_carlo(test::short_case(30.0), 40, {1, 2});
  BOOST_REQUIRE(b.rows.size() == 2u);
  BOOST_TEST(b.rows[0].threads == 1);
  BOOST_TEST(b.rows[1].threads == 2);
  BOOST_TEST(b.rows[0].speedup == 1.0);
  for (const auto& r : b.rows) BOOST_TEST(r.wall_s > 0.0);
  BOOST_TEST(b.identical_across_threads);
  const nlohmann::json j = b.to_json();
  BOOST_TEST(j["rows"].size() == 2u);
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
