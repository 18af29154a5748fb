#define BOOST_TEST_MODULE trace
// Unit tests of src/trace.hpp: the trace holds the run's inputs, truth and results as
// the Octave reference reads them (docs/algorithm.md §7); the reference's own checks are
// the crosscheck tests.
#include <boost/test/unit_test.hpp>

#include "support/cases.hpp"
#include "trace.hpp"

using namespace platalign;

BOOST_AUTO_TEST_CASE(trace_holds_inputs_truth_and_results) {
  const Case c = test::short_case(30.0);
  const RunResult r = run_alignment(c, 1, 0);
  BOOST_REQUIRE(r.ok);
  const nlohmann::json t = build_trace(c, r);
  BOOST_TEST(t["format"] == kTraceFormat);
  BOOST_TEST(t["samples"]["t_s"].size() == static_cast<std::size_t>(c.torque_periods()));
  BOOST_TEST(t["samples"]["f_p_mps2"][5][1].get<double>() == r.sim.meas.f_meas_p[5](1));
  BOOST_TEST(t["cpp"]["fine_x"].size() == r.fine.epochs.size());
  BOOST_TEST(t["cpp"]["fine_x"][0].size() == static_cast<std::size_t>(kStates));
  BOOST_TEST(t["cpp"]["fine_sigma"][2][kDrift].get<double>() == r.score.fine[2].sigma(kDrift));
  BOOST_TEST(t["truth"]["fine_C_p_n"].size() == r.fine.epochs.size());
  BOOST_TEST(t["fine_settings"]["P0"].size() == static_cast<std::size_t>(kStates));
  BOOST_TEST(t["coarse_settings"]["solver"] == c.coarse.solver);
}

BOOST_AUTO_TEST_CASE(a_failed_run_has_no_trace) {
  Case c = test::short_case(30.0);
  c.fine.feedback_sign = -1;
  const RunResult r = run_alignment(c, 1, 0);
  BOOST_REQUIRE(!r.ok);
  BOOST_CHECK_THROW(build_trace(c, r), std::runtime_error);
}
