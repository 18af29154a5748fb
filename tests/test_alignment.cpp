#define BOOST_TEST_MODULE alignment
// Unit tests of src/alignment.hpp: one run assembled from its stages.
#include <boost/test/unit_test.hpp>

#include "alignment.hpp"
#include "support/cases.hpp"

using namespace platalign;

// A workspace reused run after run gives the same bits as a fresh one.
BOOST_AUTO_TEST_CASE(reused_workspace_is_bit_identical) {
  const Case c = test::short_case(40.0);
  RunResult reused;
  run_alignment(c, 3, 7, reused);
  run_alignment(c, 3, 2, reused);
  const RunResult fresh = run_alignment(c, 3, 2);
  BOOST_REQUIRE(fresh.ok);
  BOOST_REQUIRE(reused.score.fine.size() == fresh.score.fine.size());
  for (std::size_t e = 0; e < fresh.score.fine.size(); ++e) {
    BOOST_TEST((reused.score.fine[e].error - fresh.score.fine[e].error).norm() == 0.0);
    BOOST_TEST(reused.score.fine[e].nees == fresh.score.fine[e].nees);
  }
  BOOST_TEST((reused.score.coarse_abg - fresh.score.coarse_abg).norm() == 0.0);
}

// Each stage's failure is recorded with its reason, and the run says not ok.
BOOST_AUTO_TEST_CASE(stage_failures_are_recorded) {
  Case c = test::short_case(40.0);
  c.truth.integrator = TruthIntegrator::kDirect;
  c.truth.max_steps = 1;
  const RunResult t = run_alignment(c, 1, 0);
  BOOST_TEST(!t.ok);
  BOOST_TEST(t.failure.find("truth integration") == 0u);
  Case g = test::short_case(40.0);
  g.coarse.min_separation_rad = 1.0;
  const RunResult a = run_alignment(g, 1, 0);
  BOOST_TEST(!a.ok);
  BOOST_TEST(a.failure.find("coarse") == 0u);
  Case f = test::short_case(40.0);
  f.fine.feedback_sign = -1;
  const RunResult d = run_alignment(f, 1, 0);
  BOOST_TEST(!d.ok);
  BOOST_TEST(d.failure.find("fine filter diverged") == 0u);
}
