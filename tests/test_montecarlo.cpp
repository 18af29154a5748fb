#define BOOST_TEST_MODULE montecarlo
#include <boost/test/unit_test.hpp>
#include <cstring>

#include "montecarlo.hpp"
#include "report.hpp"
#include "support/cases.hpp"

using namespace platalign;
using nlohmann::json;

namespace {
/// Baseline physics, shortened: 10 s coarse + 60 s fine.
Case short_baseline() {
  return test::make_case({{"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 70.0}}},
                          {"claims", json::array()}});
}
template <typename T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}
}  // namespace

// Reproducibility: bit-identical for any thread count and any run order, and on a rerun.
BOOST_AUTO_TEST_CASE(bit_identical_across_threads_and_reruns) {
  const Case c = short_baseline();
  McOptions o;
  o.runs = 24;
  o.seed = 77;
  o.threads = 1;
  const McData a = run_monte_carlo(c, o);
  o.threads = 2;
  const McData b = run_monte_carlo(c, o);
  o.threads = 5;  // more threads than cores: another interleaving of the runs
  const McData d = run_monte_carlo(c, o);
  for (const McData* x : {&b, &d}) {
    BOOST_TEST(same_bits(a.fine_series, x->fine_series));
    BOOST_TEST(same_bits(a.coarse_series, x->coarse_series));
    BOOST_TEST(same_bits(a.fine_final, x->fine_final));
    BOOST_TEST(same_bits(a.coarse_abg, x->coarse_abg));
  }
  // The statistics built from them, too (report minus timing fields).
  auto stats = [&](const McData& m) {
    json r = build_report(c, m, o, {});
    return r["phases"].dump() + r["envelopes"].dump() + r["verdicts"].dump();
  };
  BOOST_TEST(stats(a) == stats(b));
  // A different seed gives different numbers (the test can fail).
  o.seed = 78;
  const McData e = run_monte_carlo(c, o);
  BOOST_TEST(!same_bits(a.fine_final, e.fine_final));
}

// Run r of a Monte Carlo is the same as run_alignment(seed, r) alone: streams depend on
// (seed, run) only.
BOOST_AUTO_TEST_CASE(run_depends_only_on_seed_and_index) {
  const Case c = short_baseline();
  McOptions o;
  o.runs = 6;
  o.seed = 5;
  o.threads = 2;
  const McData m = run_monte_carlo(c, o);
  const RunResult r4 = run_alignment(c, 5, 4);
  BOOST_REQUIRE(r4.ok);
  BOOST_TEST((Vec3(m.final_fine(4, FineSeries::kAbg), m.final_fine(4, FineSeries::kAbg + 1),
                   m.final_fine(4, FineSeries::kAbg + 2)) -
              r4.score.fine.back().abg)
                 .norm() == 0.0);
}

// Failure handling: a run whose integration fails is recorded with its reason, counted, and
// the batch goes on.
BOOST_AUTO_TEST_CASE(failed_runs_are_recorded_not_fatal) {
  Case c = short_baseline();
  c.truth.integrator = TruthIntegrator::kDirect;  // CV_NORMAL calls, limited by max_steps
  c.truth.max_steps = 1;  // CVODE cannot reach the first output: CV_TOO_MUCH_WORK
  McOptions o;
  o.runs = 3;
  o.threads = 2;
  const McData m = run_monte_carlo(c, o);
  BOOST_TEST(m.failed() == 3);
  BOOST_TEST(m.failure[0].find("CV_TOO_MUCH_WORK") != std::string::npos);
  const json r = build_report(c, m, o, {});
  BOOST_TEST(r["runs"]["failed"].get<int>() == 3);
  BOOST_TEST(r["failed_runs"].size() == 3u);
  BOOST_TEST(r["phases"]["fine"]["alpha_arcsec"]["mean"].is_null());  // no NaN in JSON
}

// A diverging filter (flipped feedback) is recorded as failed with its reason.
BOOST_AUTO_TEST_CASE(diverged_filter_is_recorded) {
  Case c = short_baseline();
  c.fine.feedback_sign = -1;
  McOptions o;
  o.runs = 2;
  const McData m = run_monte_carlo(c, o);
  BOOST_TEST(m.failed() == 2);
  BOOST_TEST(m.failure[0].find("diverged") != std::string::npos);
}
