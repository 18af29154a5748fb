#define BOOST_TEST_MODULE alignment
// Unit tests of src/alignment.hpp: one run assembled from its stages.
#include <boost/test/unit_test.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <future>

#include "alignment.hpp"
#include "support/cases.hpp"
#include "units.hpp"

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

namespace {
/// run_alignment under a watchdog: a run that does not return within `limit_s` fails the
/// test and ends the process (the old code looped for minutes on these inputs).
RunResult run_within(const Case& c, double limit_s, double* elapsed_s) {
  auto task = std::async(std::launch::async, [&c] { return run_alignment(c, 1, 0); });
  const auto t0 = std::chrono::steady_clock::now();
  if (task.wait_for(std::chrono::duration<double>(limit_s)) != std::future_status::ready) {
    std::fprintf(stderr, "run_alignment did not return within %g s\n", limit_s);
    std::_Exit(1);
  }
  *elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return task.get();
}
}  // namespace

// A commanded rate no loader would accept (1e200 deg/s, set behind the loader's back)
// made the factored truth step for minutes: the run's total step budget
// (truth_step_budget = truth.max_steps) now fails it, with the reason, in well under a
// few seconds. Both integrators.
BOOST_AUTO_TEST_CASE(a_huge_rate_exhausts_the_step_budget_fast) {
  for (const TruthIntegrator integ : {TruthIntegrator::kFactored, TruthIntegrator::kDirect}) {
    Case c =
        test::make_case(nlohmann::json::object());  // the paper's 480-s case, default max_steps
    c.truth.integrator = integ;
    for (int k = c.coarse_periods() + 1; k <= c.torque_periods(); ++k)
      c.commands[k - 1] = Vec3(0.0, 1e200 * units::deg_per_s, 0.0);
    double elapsed = 0.0;
    const RunResult r = run_within(c, 60.0, &elapsed);
    BOOST_TEST_MESSAGE("huge rate: failed in " << elapsed << " s: " << r.failure);
    BOOST_TEST(!r.ok);
    BOOST_TEST(r.failure.find("truth integration") == 0u, r.failure);
    BOOST_TEST(elapsed < 10.0);
    BOOST_TEST(r.sim.truth.cvode.steps <= truth_step_budget(c.truth));
  }
}

// The budget counts every solve of the run together: the direct integrator's 4800
// per-period solves take about 47000 steps, each call far below max_steps.
BOOST_AUTO_TEST_CASE(the_step_budget_counts_every_solve_of_the_run) {
  Case c = test::make_case(nlohmann::json::object());
  c.truth.integrator = TruthIntegrator::kDirect;
  const RunResult ok = run_alignment(c, 1, 0);
  BOOST_REQUIRE(ok.ok);
  const long steps = ok.sim.truth.cvode.steps;
  BOOST_TEST(steps > 10000);
  c.truth.max_steps = steps - 1;  // every call fits, the run does not
  const RunResult over = run_alignment(c, 1, 0);
  BOOST_TEST(!over.ok);
  BOOST_TEST(over.failure.find("step budget exhausted") != std::string::npos, over.failure);
  c.truth.max_steps = steps;  // exactly enough: bit-identical to the unbounded run
  const RunResult exact = run_alignment(c, 1, 0);
  BOOST_REQUIRE(exact.ok);
  BOOST_TEST((exact.score.fine.back().error - ok.score.fine.back().error).norm() == 0.0);
  // The factored integrator's one solve is bounded too (CV_ONE_STEP ignores mxstep).
  Case f = test::make_case(
      {{"gyro", {{"g_sensitive_deg_per_h_per_g", {{"enabled", true}, {"sigma", 0.002}}}}}});
  const RunResult fo = run_alignment(f, 1, 0);
  BOOST_REQUIRE(fo.ok);
  BOOST_TEST(fo.sim.truth.cvode.steps > 10);
  f.truth.max_steps = fo.sim.truth.cvode.steps / 2;
  const RunResult fb = run_alignment(f, 1, 0);
  BOOST_TEST(!fb.ok);
  BOOST_TEST(fb.failure.find("step budget exhausted") != std::string::npos, fb.failure);
}

// Runs side by side (the streamed Monte Carlo's path) are each run alone, bit for bit:
// verdicts, failure reasons, scores and NEES, CVODE counters, with workspaces reused as
// the Monte Carlo reuses them, on a case noisy enough that most runs diverge, so that
// pairs of two good runs, of two failed ones and mixed pairs all occur.
BOOST_AUTO_TEST_CASE(runs_side_by_side_are_each_run_alone_bit_for_bit) {
  const Case c = test::make_case(nlohmann::json::parse(R"({
      "timing": {"coarse_duration_s": 10.0, "total_duration_s": 60.0},
      "accelerometer": {"noise": {"enabled": true, "sigma_ug": 60.0, "bandwidth_hz": 10.0}},
      "schedule": {"fine": {"preset": "single_axis", "axis": "y", "rate_deg_per_s": 6.0}},
      "claims": []})"));
  RunResult lanes[kFineLanes];
  RunResult* r[kFineLanes];
  for (int l = 0; l < kFineLanes; ++l) r[l] = &lanes[l];
  int failed = 0, mixed_pairs = 0;
  for (std::uint64_t first = 0; first < 24; first += kFineLanes) {
    run_alignment_lanes(c, 5, first, r, Sampling::kRead);
    int failed_here = 0;
    for (int l = 0; l < kFineLanes; ++l) {
      const RunResult alone = run_alignment(c, 5, first + static_cast<std::uint64_t>(l));
      const RunResult& x = lanes[l];
      BOOST_TEST_CONTEXT("run " << first + static_cast<std::uint64_t>(l)) {
        BOOST_TEST(x.ok == alone.ok);
        BOOST_TEST(x.failure == alone.failure);
        BOOST_TEST(x.sim.truth.cvode.steps == alone.sim.truth.cvode.steps);
        BOOST_TEST(x.sim.truth.cvode.rhs_evals == alone.sim.truth.cvode.rhs_evals);
        BOOST_REQUIRE_EQUAL(x.score.fine.size(), alone.score.fine.size());
        for (std::size_t e = 0; e < x.score.fine.size(); ++e) {
          const FineEpochScore &a = x.score.fine[e], &b = alone.score.fine[e];
          BOOST_TEST(std::memcmp(a.abg.data(), b.abg.data(), sizeof(double) * 3) == 0);
          BOOST_TEST(std::memcmp(a.error.data(), b.error.data(), sizeof(double) * kStates) == 0);
          BOOST_TEST(std::memcmp(a.sigma.data(), b.sigma.data(), sizeof(double) * kStates) == 0);
          BOOST_TEST(std::memcmp(&a.nees, &b.nees, sizeof(double)) == 0);
        }
      }
      failed_here += !alone.ok;
    }
    failed += failed_here;
    mixed_pairs += failed_here > 0 && failed_here < kFineLanes;
  }
  BOOST_TEST_MESSAGE(failed << " of 24 runs failed, " << mixed_pairs << " mixed pairs");
  BOOST_TEST(failed > 0);
  BOOST_TEST(failed < 24);
  BOOST_TEST(mixed_pairs > 0);
}
