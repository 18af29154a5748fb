#define BOOST_TEST_MODULE montecarlo
#include <boost/test/unit_test.hpp>
#include <cstdlib>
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
  o.runs = 5 * kStatsBlockRuns - 3;  // five blocks, the last one short
  o.seed = 77;
  o.threads = 1;
  const McData a = run_monte_carlo(c, o);
  o.threads = 2;
  const McData b = run_monte_carlo(c, o);
  o.threads = 5;  // more threads than cores: another interleaving of the blocks
  const McData d = run_monte_carlo(c, o);
  for (const McData* x : {&b, &d}) {
    BOOST_TEST(same_bits(a.cells, x->cells));
    BOOST_TEST(same_bits(a.per_run, x->per_run));
  }
  // The reports built from them, too: everything but /performance (the machine, the
  // threads and the timing) and the time of writing.
  auto report = [&](const McData& m) {
    json r = build_report(c, m, o, {});
    r.erase("performance");
    r.erase("generated_utc");
    return r;
  };
  const json ra = report(a);
  BOOST_TEST(ra.size() > 10u);
  for (const McData* x : {&b, &d}) {
    const json rx = report(*x);
    BOOST_TEST(rx.size() == ra.size());
    for (const auto& [key, value] : ra.items())
      BOOST_TEST((rx.contains(key) && rx.at(key) == value), "/" << key << " differs");
  }
  // A different seed gives different numbers (the test can fail).
  o.seed = 78;
  const McData e = run_monte_carlo(c, o);
  BOOST_TEST(!same_bits(a.cells, e.cells));
  BOOST_TEST(!same_bits(a.per_run, e.per_run));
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
  BOOST_TEST((Vec3(m.per_run_value(4, 3), m.per_run_value(4, 4), m.per_run_value(4, 5)) -
              r4.score.fine.back().abg)
                 .norm() == 0.0);
  BOOST_TEST((Vec3(m.per_run_value(4, 0), m.per_run_value(4, 1), m.per_run_value(4, 2)) -
              r4.score.coarse_abg)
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
  BOOST_REQUIRE(m.failures.size() == 3u);
  BOOST_TEST(m.failures.at(0).find("CV_TOO_MUCH_WORK") != std::string::npos);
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
  BOOST_TEST(m.failures.at(0).find("diverged") != std::string::npos);
}

namespace {
/// Restores an environment variable when it goes out of scope.
struct ScopedEnv {
  std::string name;
  explicit ScopedEnv(const std::string& n, const char* value) : name(n) {
    if (value)
      ::setenv(name.c_str(), value, 1);
    else
      ::unsetenv(name.c_str());
  }
  ~ScopedEnv() { ::unsetenv(name.c_str()); }
};
}  // namespace

// The memory estimate bounds what the statistics hold, and does not grow with the runs
// unless the per-run output is kept.
BOOST_AUTO_TEST_CASE(memory_estimate_bounds_the_statistics) {
  const Case c = short_baseline();
  for (int runs : {1, 3, 40}) {
    McOptions o;
    o.runs = runs;
    o.threads = 2;
    const McData d = run_monte_carlo(c, o);
    BOOST_TEST(d.stats_peak_bytes > 0u);
    BOOST_TEST(monte_carlo_memory_bytes(c, runs, true) >= d.stats_peak_bytes, runs << " runs");
  }
  // The statistics' parts (the estimate's total also counts the workspaces, the kept run
  // and the process, which do not grow with the runs either).
  const Case base = test::make_case(nlohmann::json::object());
  const auto statistics = [&base](std::uint64_t runs) {
    const McMemoryEstimate m = monte_carlo_memory(base, runs, false);
    return m.tree + m.percentiles + m.failures;
  };
  const std::uint64_t at_1e4 = statistics(10000);
  const std::uint64_t at_1e7 = statistics(10000000);
  BOOST_TEST_MESSAGE("baseline statistics: " << at_1e4 / 1e6 << " MB at 1e4 runs, " << at_1e7 / 1e6
                                             << " MB at 1e7 runs");
  BOOST_TEST(at_1e7 < 100e6);          // the bound on the peak RSS at 1e6 runs
  BOOST_TEST(at_1e7 < at_1e4 + 50e6);  // the sketch replaces the buffers; a few tree levels
  // Per-run output grows: at least its doubles per run.
  BOOST_TEST(monte_carlo_memory_bytes(base, 10000000, true) >
             monte_carlo_memory_bytes(base, 10000000, false) +
                 10000000ull * McPartial::kPerRunValues * sizeof(double));
}

// The estimate is the sum of its parts, each the formula docs/case-reference.md states:
// one lane in use for one run, kFineLanes beyond; the kept run one run's buffers; the
// sketch at the typical span of its cells' keys (rising with the runs, capped); the tree
// never more nodes than blocks.
BOOST_AUTO_TEST_CASE(memory_estimate_is_the_sum_of_its_parts) {
  const Case c = test::make_case(nlohmann::json::object());
  const StatsLayout layout = stats_layout(c);
  const std::uint64_t run = run_buffer_bytes(c, layout);
  const std::uint64_t worker = worker_heap_bytes(c, layout);
  BOOST_TEST(run > 0u);
  BOOST_TEST(worker > kFineLanes * run);
  for (const std::uint64_t runs : {1ull, 2ull, 16ull, 17ull, 100000ull}) {
    const McMemoryEstimate m = monte_carlo_memory(c, runs, false, 1);
    BOOST_TEST(m.total() == monte_carlo_memory_bytes(c, runs, false, 1));
    BOOST_TEST(m.total() == m.tree + m.percentiles + m.workspaces + m.kept_run + m.failures +
                                m.per_run + m.process);
    BOOST_TEST(m.kept_run == run);
    BOOST_TEST(m.workspaces == (runs == 1 ? worker - run : worker), runs);
    const std::uint64_t blocks = (runs + kStatsBlockRuns - 1) / kStatsBlockRuns;
    BOOST_TEST(m.tree <= blocks * static_cast<std::uint64_t>(layout.cells()) * sizeof(Moments));
    BOOST_TEST(m.per_run == 0u);
  }
  // Two workers: two workspaces once there are two blocks.
  BOOST_TEST(monte_carlo_memory(c, 32, false, 2).workspaces == 2 * worker);
  BOOST_TEST(monte_carlo_memory(c, 16, false, 2).workspaces == worker);
  // The sketch's typical span: about 430 keys for 16 values (measured: 386 per cell at
  // 86400 s), growing with the count, never above the cap.
  BOOST_TEST(typical_sketch_buckets(16) > 380u);
  BOOST_TEST(typical_sketch_buckets(16) < 480u);
  BOOST_TEST(typical_sketch_buckets(1000) > typical_sketch_buckets(16));
  BOOST_TEST(typical_sketch_buckets(~0ull >> 8) == static_cast<std::uint64_t>(kSketchMaxBuckets));
  const std::uint64_t q = static_cast<std::uint64_t>(layout.quantile_cells());
  const McMemoryEstimate big = monte_carlo_memory(c, 100000, false, 1);
  BOOST_TEST(big.percentiles ==
             kDefaultPercentileMemoryBytes / (q * sizeof(float)) * q * sizeof(float) +
                 q * typical_sketch_buckets(100000) * 4 + q * sizeof(AbsQuantiles));
}

// A run count whose per-run output cannot fit is refused before any work, with the
// estimate and the source of the run count in the message.
BOOST_AUTO_TEST_CASE(a_monte_carlo_that_cannot_fit_is_refused) {
  ScopedEnv unset("PLATALIGN_MAX_MEMORY_MB", nullptr);
  const Case c = test::make_case(nlohmann::json::object());
  BOOST_TEST(monte_carlo_memory_limit() > 0u);
  {
    ScopedEnv small("PLATALIGN_MAX_MEMORY_MB", "1024");
    try {
      check_monte_carlo_memory(c, 10000000, true, "c.json: /monte_carlo/runs");
      BOOST_ERROR("1e7 runs with per-run output accepted with a limit of 1 GiB");
    } catch (const CaseError& e) {
      const std::string m = e.what();
      BOOST_TEST(m.rfind("c.json: /monte_carlo/runs: 10000000 runs need an estimated ", 0) == 0, m);
      BOOST_TEST(m.find("GiB") != std::string::npos, m);
      BOOST_TEST(m.find("--per-run no") != std::string::npos, m);
    }
    check_monte_carlo_memory(c, 10000000, false, "c.json: /monte_carlo/runs");  // streams
  }
  check_monte_carlo_memory(c, 1000, true, "c.json: /monte_carlo/runs");  // the baseline fits
  {
    // 24 MiB: above 10 baseline runs' estimated peak (19 MB: the process, a worker's
    // workspace and the statistics), below 1000 runs' (53 MB, the recorded peak RSS).
    ScopedEnv small("PLATALIGN_MAX_MEMORY_MB", "24");
    BOOST_TEST(monte_carlo_memory_limit() == 24u << 20);
    BOOST_CHECK_THROW(check_monte_carlo_memory(c, 1000, false, "--runs"), CaseError);
    check_monte_carlo_memory(c, 10, false, "--runs");
  }
  for (const char* bad : {"", "abc", "0", "-5", "12x"}) {
    ScopedEnv b("PLATALIGN_MAX_MEMORY_MB", bad);
    BOOST_CHECK_THROW(monte_carlo_memory_limit(), CaseError);
  }
}

namespace {

/// Flipped feedback diverges each run at a time set by its draws. The first fine-phase
/// length (and seed) at which run 0 has diverged but a later run has not: a Monte Carlo
/// whose run 0 fails and whose other runs partly succeed, deterministically.
Case run_0_fails_others_do_not(int runs) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed)
    for (double total = 11.0; total <= 120.0; total += 1.0) {
      Case c = test::short_case(total);
      c.fine.feedback_sign = -1;
      c.monte_carlo.seed = seed;
      McOptions o;
      o.runs = runs;
      o.seed = seed;
      o.threads = 1;
      const McData d = run_monte_carlo(c, o);
      const bool run0_failed = d.failures.count(0) > 0;
      if (run0_failed && d.failed() < runs) return c;
      if (run0_failed) break;  // every run has diverged: a longer phase will not help
    }
  throw std::runtime_error("no case found whose run 0 fails and some other run succeeds");
}

}  // namespace

// The sample run (Figs 3-8) is the first successful run in run order, the same at every
// thread count; it used to be run 0 even when run 0 had failed.
BOOST_AUTO_TEST_CASE(sample_run_is_the_first_successful_run) {
  const int runs = 8;
  const Case c = run_0_fails_others_do_not(runs);
  McOptions o;
  o.runs = runs;
  o.seed = c.monte_carlo.seed;
  o.threads = 1;
  const McData one = run_monte_carlo(c, o);
  int first_ok = -1;
  for (int r = 0; r < runs && first_ok < 0; ++r)
    if (!one.failures.count(r)) first_ok = r;
  BOOST_REQUIRE(first_ok > 0);
  BOOST_TEST(one.kept_run == first_ok);
  BOOST_TEST(one.kept.ok);
  BOOST_TEST(one.kept.run_index == static_cast<std::uint64_t>(first_ok));
  for (int threads : {2, 3, 8}) {
    o.threads = threads;
    const McData d = run_monte_carlo(c, o);
    BOOST_TEST(d.kept_run == first_ok, threads << " threads");
    BOOST_REQUIRE(d.kept.score.fine.size() == one.kept.score.fine.size());
    BOOST_TEST((d.kept.score.fine.back().abg - one.kept.score.fine.back().abg).norm() == 0.0);
  }
  const json r = build_report(c, one, o, {});
  BOOST_TEST(r["sample_run"]["run"].get<int>() == first_ok);
  BOOST_TEST(r["sample_run"]["ok"].get<bool>());
  BOOST_TEST(r["sample_run"]["fine"]["t_s"].size() == one.kept.score.fine.size());
  BOOST_TEST(r["sample_run"]["coarse"].contains("alpha_arcsec"));
}

BOOST_AUTO_TEST_CASE(no_successful_run_means_no_sample_run) {
  Case c = short_baseline();
  c.fine.feedback_sign = -1;
  McOptions o;
  o.runs = 3;
  o.threads = 2;
  const McData m = run_monte_carlo(c, o);
  BOOST_REQUIRE(m.failed() == 3);
  BOOST_TEST(m.kept_run == -1);
  const json s = build_report(c, m, o, {})["sample_run"];
  BOOST_TEST(s["run"].is_null());
  BOOST_TEST(!s["ok"].get<bool>());
  BOOST_TEST(s["failure"].get<std::string>().find("none of the 3 runs succeeded") !=
             std::string::npos);
  BOOST_TEST(!s.contains("coarse"));
}

BOOST_AUTO_TEST_CASE(without_failures_the_sample_run_is_run_0) {
  McOptions o;
  o.runs = 4;
  o.threads = 2;
  const McData m = run_monte_carlo(short_baseline(), o);
  BOOST_REQUIRE(m.failed() == 0);
  BOOST_TEST(m.kept_run == 0);
  BOOST_TEST(m.kept.run_index == 0u);
}

// The streamed engine (the default) and the reference engine give the same statistics,
// bit for bit, with every error source on (CVODE's residual solve included).
BOOST_AUTO_TEST_CASE(streamed_and_reference_engines_agree_bit_for_bit) {
  for (const char* c_name : {"paper", "full"}) {
    const Case c = std::string(c_name) == "paper"
                       ? short_baseline()
                       : test::make_case(
                             {{"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 40.0}}},
                              {"claims", json::array()},
                              {"gyro",
                               {{"g_sensitive_deg_per_h_per_g",
                                 {{"enabled", true}, {"mean", 0.0}, {"sigma", 0.01}}}}}});
    McOptions o;
    o.runs = 2 * kStatsBlockRuns + 5;
    o.seed = 5;
    o.threads = 2;
    o.engine = McEngine::kReference;
    const McData ref = run_monte_carlo(c, o);
    o.engine = McEngine::kStreamed;
    const McData fast = run_monte_carlo(c, o);
    BOOST_TEST_CONTEXT(c_name) {
      BOOST_TEST(ref.failed_runs == 0);
      BOOST_TEST(same_bits(ref.cells, fast.cells));
      BOOST_TEST(same_bits(ref.per_run, fast.per_run));
      BOOST_TEST(ref.cvode.steps == fast.cvode.steps);
    }
  }
}
