#define BOOST_TEST_MODULE mc_stats
// Unit tests of src/mc_stats.hpp: the streaming moments against the two-pass statistics,
// the percentile sketch against exact order statistics (its stated relative accuracy),
// and mergeability: shards of a Monte Carlo, merged in any order, equal the unsplit one
// bit for bit.
#include <algorithm>
#include <bit>
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "mc_stats.hpp"
#include "montecarlo.hpp"
#include "support/cases.hpp"

using namespace platalign;

namespace {

std::vector<double> normals(int n, unsigned seed, double mean = 0.0, double sigma = 1.0) {
  std::mt19937_64 g(seed);
  std::normal_distribution<double> d(mean, sigma);
  std::vector<double> v(static_cast<std::size_t>(n));
  for (double& x : v) x = d(g);
  return v;
}

Moments moments_of(const std::vector<double>& v) {
  Moments m;
  for (double x : v) m.add(x);
  return m;
}

AbsQuantiles quantiles_of(const std::vector<double>& v, std::size_t capacity) {
  AbsQuantiles q, one;
  for (double x : v) {
    one.clear();
    one.append(std::abs(x));
    q.merge(one, capacity);
  }
  return q;
}

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

// Welford's update and the two-pass statistics agree to rounding; exact percentiles are
// the same order statistics, kept in single precision.
BOOST_AUTO_TEST_CASE(moments_match_the_two_pass_statistics) {
  const std::vector<double> v = normals(1000, 1, 3.0, 0.5);
  const AbsQuantiles q = quantiles_of(v, 1000);
  BOOST_REQUIRE(q.is_exact());
  const Summary a = summary_of(moments_of(v), &q);
  const Summary b = summarize(v);
  BOOST_TEST(a.n == b.n);
  BOOST_TEST(a.mean == b.mean, boost::test_tools::tolerance(1e-14));
  BOOST_TEST(a.std == b.std, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(a.rms == b.rms, boost::test_tools::tolerance(1e-13));
  BOOST_TEST(a.three_sigma_ci_hi == b.three_sigma_ci_hi, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(a.max_abs == b.max_abs);
  // The exact buffers hold |x| in single precision: the same order statistics, rounded.
  BOOST_TEST(a.p50_abs == b.p50_abs, boost::test_tools::tolerance(1e-7));
  BOOST_TEST(a.p95_abs == b.p95_abs, boost::test_tools::tolerance(1e-7));
  BOOST_TEST(a.p99_abs == b.p99_abs, boost::test_tools::tolerance(1e-7));
}

// Chan's merge of two parts equals the pooled moments, and an offset of 1e9 sigma does not
// cost the variance its digits (the reason for the centred update: sum x^2 - n mean^2 would
// lose all of them). Reference: the same values shifted by the offset, exactly (Sterbenz),
// whose statistics have no cancellation. Welford's error is about eps x mean/sigma = 1e-7.
BOOST_AUTO_TEST_CASE(chan_merge_is_the_pooled_moments) {
  const double offset = 1e6;
  std::vector<double> v = normals(2001, 2, offset, 1e-3);
  std::vector<double> shifted(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) shifted[i] = v[i] - offset;
  Moments left = moments_of({v.begin(), v.begin() + 700});
  left.merge(moments_of({v.begin() + 700, v.end()}));
  const Summary s = summarize(shifted);
  BOOST_TEST(left.n == 2001);
  BOOST_TEST(std::abs(left.mean - offset - s.mean) <= 1e-6 * s.std);  // a few ulp of 1e6
  BOOST_TEST(std::sqrt(left.m2 / 2000.0) == s.std, boost::test_tools::tolerance(1e-6));
  // Two ordinary halves: the pooled moments to rounding.
  const std::vector<double> w = normals(2001, 3);
  Moments a = moments_of({w.begin(), w.begin() + 1000});
  a.merge(moments_of({w.begin() + 1000, w.end()}));
  BOOST_TEST(a.mean == summarize(w).mean, boost::test_tools::tolerance(1e-13));
  BOOST_TEST(std::sqrt(a.m2 / 2000.0) == summarize(w).std, boost::test_tools::tolerance(1e-14));
  // An empty side is the identity.
  Moments e;
  e.merge(left);
  BOOST_TEST(same(e.mean, left.mean));
  BOOST_TEST(same(e.m2, left.m2));
}

// NaNs are skipped, infinities counted, as summarize() does.
BOOST_AUTO_TEST_CASE(nan_and_infinity_as_summarize) {
  const std::vector<double> pos = {1.0, std::nan(""), HUGE_VAL, 2.0};
  const Summary a = summary_of(moments_of(pos), nullptr);
  const Summary b = summarize(pos);
  BOOST_TEST(a.n == 3);
  BOOST_TEST(b.n == 3);
  BOOST_TEST(std::isinf(a.mean));
  BOOST_TEST(a.mean > 0);
  BOOST_TEST(std::isnan(a.std));
  BOOST_TEST(std::isnan(b.std));
  BOOST_TEST(a.max_abs == HUGE_VAL);
  BOOST_TEST(std::isnan(summary_of(moments_of({HUGE_VAL, -HUGE_VAL}), nullptr).mean));
  BOOST_TEST(std::isnan(summary_of(Moments{}, nullptr).mean));  // no value: NaN, as summarize
}

// Beyond its capacity the sketch estimates every percentile of |x| within its stated
// relative accuracy of the exact (type 7) value.
BOOST_AUTO_TEST_CASE(sketch_has_its_stated_relative_accuracy) {
  for (const unsigned seed : {3u, 4u}) {
    std::vector<double> v = normals(200000, seed);
    // A heavy right tail too: |x|^3 spans more decades.
    if (seed == 4u)
      for (double& x : v) x = x * x * x;
    const AbsQuantiles q = quantiles_of(v, 1000);
    BOOST_REQUIRE(!q.is_exact());
    BOOST_TEST(q.count() == 200000);
    std::vector<double> a(v.size());
    std::transform(v.begin(), v.end(), a.begin(), [](double x) { return std::abs(x); });
    std::sort(a.begin(), a.end());
    for (const double p : {0.01, 0.25, 0.5, 0.95, 0.99, 0.999}) {
      const double exact = percentile_sorted(a, p);
      const double est = q.percentile(p);
      BOOST_TEST(std::abs(est / exact - 1.0) <= kSketchRelativeAccuracy + 1e-12,
                 "p" << p << ": sketch " << est << " exact " << exact);
    }
  }
}

// The sketch is a function of the multiset of values: any split, any merge order, the
// same bits; also when the range exceeds the bucket limit and the lowest buckets collapse.
BOOST_AUTO_TEST_CASE(sketch_is_order_independent) {
  std::vector<double> v = normals(5000, 5);
  for (std::size_t i = 0; i < v.size(); i += 7) v[i] *= 1e-25;  // 25 decades: collapsing
  v[10] = 0.0;
  std::vector<double> w = v;
  std::mt19937_64 g(9);
  std::shuffle(w.begin(), w.end(), g);
  const AbsQuantiles a = quantiles_of(v, 100);
  // w in three parts merged as (2 + 0) + 1, each part built with its own capacity path.
  const std::size_t n = w.size();
  AbsQuantiles p0 = quantiles_of({w.begin(), w.begin() + 50}, 100);  // still exact
  AbsQuantiles p1 = quantiles_of({w.begin() + 50, w.begin() + n / 2}, 100);
  AbsQuantiles p2 = quantiles_of({w.begin() + n / 2, w.end()}, 100);
  BOOST_REQUIRE(p0.is_exact());
  p2.merge(p0, 100);
  p2.merge(p1, 100);
  for (const double p : {0.0, 0.1, 0.5, 0.95, 0.99, 1.0})
    BOOST_TEST(same(a.percentile(p), p2.percentile(p)), "p" << p);
  BOOST_TEST(a.count() == p2.count());
  // The collapsed lowest bucket holds the tiny values; the upper percentiles are unharmed.
  std::vector<double> s(v.size());
  std::transform(v.begin(), v.end(), s.begin(), [](double x) { return std::abs(x); });
  std::sort(s.begin(), s.end());
  BOOST_TEST(std::abs(a.percentile(0.95) / percentile_sorted(s, 0.95) - 1.0) <=
             kSketchRelativeAccuracy + 1e-12);
}

// Exact up to the capacity, the sketch from one value beyond it.
BOOST_AUTO_TEST_CASE(exact_within_capacity) {
  const std::vector<double> v = normals(100, 6);
  BOOST_TEST(quantiles_of(v, 100).is_exact());
  BOOST_TEST(!quantiles_of(normals(101, 6), 100).is_exact());
  AbsQuantiles empty;
  BOOST_TEST(std::isnan(empty.percentile(0.5)));
}

// The order statistics of the radix selection against a full sort: random values with
// ties, zeros, subnormals and infinities, every rank of small sets, all ranks at once and
// each alone; and a cell's percentiles against percentile_sorted() of the sorted values.
BOOST_AUTO_TEST_CASE(order_statistics_are_those_of_a_sort) {
  std::mt19937_64 g(5);
  std::uniform_int_distribution<int> kind(0, 9);
  std::normal_distribution<double> d(0.0, 1.0);
  for (const std::size_t n : {1u, 2u, 3u, 17u, 100u, 1000u, 4099u}) {
    std::vector<float> v(n);
    for (float& x : v) {
      const int k = kind(g);
      x = k == 0   ? 0.0f
          : k == 1 ? std::numeric_limits<float>::infinity()
          : k == 2 ? std::numeric_limits<float>::denorm_min() * static_cast<float>(1 + kind(g))
          : k == 3 ? 1.5f  // ties
                   : static_cast<float>(std::abs(d(g)) * std::pow(10.0, kind(g) - 5));
    }
    std::vector<float> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    std::vector<std::size_t> ranks(n);
    for (std::size_t r = 0; r < n; ++r) ranks[r] = r;
    std::vector<float> out(n);
    select_order_statistics(v.data(), n, ranks.data(), n, out.data());
    BOOST_TEST(out == sorted, "all ranks, n = " << n);
    for (std::size_t r = 0; r < n; r += 1 + n / 37) {
      float one = -1.0f;
      select_order_statistics(v.data(), n, &r, 1, &one);
      BOOST_TEST(one == sorted[r], "rank " << r << " of " << n);
    }
    AbsQuantiles q;
    for (const float x : v) q.append(x);
    const std::vector<double> sd(sorted.begin(), sorted.end());
    const double p[5] = {0.0, 0.5, 0.95, 0.99, 1.0};
    double got[5];
    q.percentiles(p, 5, got);
    for (int i = 0; i < 5; ++i) {
      BOOST_TEST(got[i] == percentile_sorted(sd, p[i]), "p " << p[i] << ", n " << n);
      BOOST_TEST(!std::isnan(got[i]));  // an order statistic beside an infinity: no 0 * inf
    }
  }
  // Key ranges at the histogram's bucket-count boundaries (1024 buckets): n consecutive
  // floats from a base span n keys, so the shift changes between 1024 and 1025.
  for (const std::uint32_t span : {1023u, 1024u, 1025u, 2047u, 2048u, 2049u}) {
    for (const float base : {1.0f, 3.7e-3f, 1.0e-40f}) {
      std::vector<float> w(span);
      std::uint32_t bits = std::bit_cast<std::uint32_t>(base);
      for (std::uint32_t i = 0; i < span; ++i)
        w[(i * 7919u) % span] = std::bit_cast<float>(bits + i);
      std::vector<float> sorted = w;
      std::sort(sorted.begin(), sorted.end());
      std::vector<std::size_t> ranks(span);
      for (std::size_t r = 0; r < span; ++r) ranks[r] = r;
      std::vector<float> out(span);
      select_order_statistics(w.data(), span, ranks.data(), span, out.data());
      BOOST_TEST(out == sorted, "span " << span << " from " << base);
    }
  }
  float v[3] = {1.0f, 2.0f, -0.0f};
  const std::size_t beyond = 3;
  float out[2] = {0.0f, 0.0f};
  BOOST_CHECK_THROW(select_order_statistics(v, 3, &beyond, 1, out), std::logic_error);
  const std::size_t descending[2] = {2, 1}, repeated[2] = {1, 1};
  BOOST_CHECK_THROW(select_order_statistics(v, 3, descending, 2, out), std::logic_error);
  BOOST_CHECK_THROW(select_order_statistics(v, 3, repeated, 2, out), std::logic_error);
  const std::size_t least = 0;
  select_order_statistics(v, 3, &least, 1, out);
  BOOST_TEST(out[0] == 0.0f);  // -0 is the least, as 0
}

namespace {

/// A layout of 6 fine epochs x W components, 4 coarse epochs, 2 solvers and random rows
/// (some values NaN, some runs failed).
struct Synthetic {
  StatsLayout layout;
  std::vector<RunRow> rows;
};

/// `fail_every`: run r fails when r % fail_every == 3 % fail_every; `wide`: every third fine value
/// is scaled by 1e-25 (a range beyond the sketch's buckets: the lowest ones collapse).
Synthetic synthetic(int runs, int fail_every = 17, bool wide = false) {
  Synthetic s;
  std::vector<bool> q(FineSeries::kWidth, false);
  for (int k = 0; k < FineSeries::kWidth; k += 2) q[static_cast<std::size_t>(k)] = true;
  s.layout = StatsLayout::make(6, q, 4, 2);
  std::mt19937_64 g(11);
  std::normal_distribution<double> d(0.0, 1.0);
  for (int r = 0; r < runs; ++r) {
    RunRow row;
    row.ok = r % fail_every != 3 % fail_every;
    row.failure = row.ok ? "" : "test failure " + std::to_string(r);
    row.cvode.steps = r;
    row.fine.resize(static_cast<std::size_t>(6 * FineSeries::kWidth));
    for (double& x : row.fine) x = d(g) * 1e-5;
    if (wide)
      for (std::size_t i = 0; i < row.fine.size(); i += 3) row.fine[i] *= 1e-25;
    row.fine[5] = r % 5 == 0 ? std::nan("") : row.fine[5];
    row.coarse.resize(12);
    for (double& x : row.coarse) x = d(g) + 3.0;
    for (double& x : row.coarse_final) x = d(g);
    row.by_solver.resize(6);
    for (double& x : row.by_solver) x = d(g) * 1e3;
    s.rows.push_back(std::move(row));
  }
  return s;
}

std::vector<int> all_blocks(int n) {
  std::vector<int> v(static_cast<std::size_t>(n));
  for (int b = 0; b < n; ++b) v[static_cast<std::size_t>(b)] = b;
  return v;
}

/// The partial of the blocks in `blocks`, added in that order.
McPartial partial_of(const Synthetic& s, const std::vector<int>& blocks, std::size_t capacity) {
  const int runs = static_cast<int>(s.rows.size());
  McPartial p(s.layout, capacity, true, runs);
  BlockStats bs;
  for (int b : blocks) {
    bs.reset(s.layout, b, true);
    for (int r = b * kStatsBlockRuns; r < std::min(runs, (b + 1) * kStatsBlockRuns); ++r)
      bs.add_run(s.layout, r, s.rows[static_cast<std::size_t>(r)], true);
    p.add(bs);
  }
  return p;
}

/// The partial of blocks [from, to), added in the given order.
McPartial partial(const Synthetic& s, int from, int to, bool reverse, std::size_t capacity) {
  std::vector<int> order;
  for (int b = from; b < to; ++b) order.push_back(b);
  if (reverse) std::reverse(order.begin(), order.end());
  return partial_of(s, order, capacity);
}

}  // namespace

// A partial whose cells live in its arena, moved and move-assigned onto another partial
// (whose own arena and cells then go): its statistics are those of the original, bit for
// bit (under the sanitizers: no cell freed into or read from a gone arena).
BOOST_AUTO_TEST_CASE(arena_partials_move_and_assign) {
  const int runs = 5 * kStatsBlockRuns;
  const Synthetic s = synthetic(runs);
  const std::vector<Summary> want = partial_of(s, all_blocks(5), 100000).summaries();
  McPartial a = partial_of(s, all_blocks(5), 100000);
  McPartial moved(std::move(a));
  McPartial target = partial_of(synthetic(runs, 5), all_blocks(5), 100000);
  target = std::move(moved);
  BOOST_TEST(same_bits(target.summaries(), want));
}

// Mergeability: a Monte Carlo split into shards (any block ranges), each accumulated on
// its own and merged in any order, equals the unsplit one bit for bit — moments,
// percentiles (exact and sketched), failures, per-run values, CVODE statistics.
BOOST_AUTO_TEST_CASE(shards_merge_to_the_unsplit_result) {
  const int runs = 13 * kStatsBlockRuns - 5;  // 13 blocks, the last one short
  const Synthetic s = synthetic(runs);
  for (const std::size_t capacity : {std::size_t{100000}, std::size_t{40}}) {
    const McPartial whole = partial(s, 0, 13, false, capacity);
    const std::vector<Summary> ref = whole.summaries();
    BOOST_TEST(whole.percentiles_exact() == (capacity > 1000));
    BOOST_TEST(same_bits(ref, partial(s, 0, 13, true, capacity).summaries()));
    McPartial a = partial(s, 0, 5, false, capacity);
    McPartial b = partial(s, 5, 6, false, capacity);
    McPartial c = partial(s, 6, 13, true, capacity);
    BOOST_CHECK_THROW(c.summaries(), std::logic_error);  // a shard alone is not the result
    c.merge(std::move(a));
    c.merge(std::move(b));
    BOOST_TEST(same_bits(ref, c.summaries()), "capacity " << capacity);
    BOOST_TEST(c.failed() == whole.failed());
    BOOST_TEST(c.listed_failures() == whole.listed_failures());
    BOOST_TEST(c.cvode().steps == whole.cvode().steps);
    BOOST_TEST(std::equal(c.per_run().begin(), c.per_run().end(), whole.per_run().begin(), same));
  }
  // The failed runs are counted, listed, and in no statistic.
  const McPartial whole = partial(s, 0, 13, false, 100000);
  int failed = 0;
  for (const RunRow& r : s.rows) failed += r.ok ? 0 : 1;
  BOOST_TEST(whole.failed() == failed);
  BOOST_TEST(static_cast<int>(whole.listed_failures().size()) == failed);
  BOOST_TEST(whole.summaries()[static_cast<std::size_t>(s.layout.coarse_final_cell(0))].n ==
             runs - failed);
}

// The engine's statistics are those of its runs, accumulated by monte_carlo_statistics()
// from run_alignment() of every run: the threads change nothing.
BOOST_AUTO_TEST_CASE(engine_equals_the_statistics_of_its_runs) {
  const Case c = test::short_case(30.0);
  const StatsLayout l = stats_layout(c);
  const int runs = 3 * kStatsBlockRuns + 1;
  std::vector<RunRow> rows(static_cast<std::size_t>(runs));
  for (int r = 0; r < runs; ++r)
    fill_run_row(l, run_alignment(c, 21, static_cast<std::uint64_t>(r)),
                 rows[static_cast<std::size_t>(r)]);
  McOptions o;
  o.runs = runs;
  o.seed = 21;
  const McData ref = monte_carlo_statistics(c, rows, o);
  for (const int threads : {1, 2, 3}) {
    o.threads = threads;
    const McData d = run_monte_carlo(c, o);
    BOOST_TEST(same_bits(ref.cells, d.cells), threads << " threads");
    BOOST_TEST(d.percentiles_exact);
  }
}

// With too little percentile memory the engine sketches: the moments are unchanged bit
// for bit, the percentiles within the sketch's accuracy, and the report says so.
BOOST_AUTO_TEST_CASE(engine_sketches_beyond_its_percentile_memory) {
  const Case c = test::short_case(30.0);
  McOptions o;
  o.runs = 2 * kStatsBlockRuns + 7;
  o.seed = 4;
  const McData exact = run_monte_carlo(c, o);
  o.percentile_memory_bytes = 1;  // capacity 0: every cell sketched
  const McData sk = run_monte_carlo(c, o);
  BOOST_TEST(exact.percentiles_exact);
  BOOST_TEST(!sk.percentiles_exact);
  BOOST_REQUIRE(exact.cells.size() == sk.cells.size());
  int compared = 0;
  for (std::size_t i = 0; i < sk.cells.size(); ++i) {
    const Summary &a = exact.cells[i], &b = sk.cells[i];
    BOOST_TEST(same(a.mean, b.mean));
    BOOST_TEST(same(a.std, b.std));
    BOOST_TEST(same(a.max_abs, b.max_abs));
    if (std::isnan(a.p95_abs) || a.p95_abs == 0.0) continue;
    ++compared;
    BOOST_TEST(std::abs(b.p95_abs / a.p95_abs - 1.0) <= kSketchRelativeAccuracy + 1e-12);
    BOOST_TEST(std::abs(b.p50_abs / a.p50_abs - 1.0) <= kSketchRelativeAccuracy + 1e-12);
  }
  BOOST_TEST(compared > 100);
}

// Random partitions of the blocks into 1 to 6 shards, each filled in a random order and
// merged in a random order, on values spanning 25 decades (the sketches collapse their
// lowest buckets) and with exact percentiles: the unsplit result, bit for bit.
BOOST_AUTO_TEST_CASE(random_partitions_merge_to_the_unsplit_result) {
  const int blocks = 11;
  const Synthetic s = synthetic(blocks * kStatsBlockRuns - 9, 13, true);
  std::mt19937_64 g(2024);
  for (const std::size_t capacity : {std::size_t{100000}, std::size_t{30}}) {
    const std::vector<int> all = all_blocks(blocks);
    const McPartial whole = partial_of(s, all, capacity);
    const std::vector<Summary> ref = whole.summaries();
    BOOST_TEST(whole.percentiles_exact() == (capacity > 1000));
    for (int trial = 0; trial < 12; ++trial) {
      std::vector<int> order = all;
      std::shuffle(order.begin(), order.end(), g);
      const int shards = 1 + static_cast<int>(g() % 6);
      std::vector<std::vector<int>> part(static_cast<std::size_t>(shards));
      for (int b : order) part[g() % part.size()].push_back(b);
      std::vector<McPartial> p;
      for (const auto& blocks_of_shard : part)
        p.push_back(partial_of(s, blocks_of_shard, capacity));
      std::shuffle(p.begin(), p.end(), g);
      for (std::size_t i = 1; i < p.size(); ++i) p[0].merge(std::move(p[i]));
      BOOST_TEST(same_bits(ref, p[0].summaries()), "capacity " << capacity << ", trial " << trial);
      BOOST_TEST(p[0].listed_failures() == whole.listed_failures());
      BOOST_TEST(
          std::equal(p[0].per_run().begin(), p[0].per_run().end(), whole.per_run().begin(), same));
    }
  }
  // The wide cells did collapse: the sketch's lowest bucket holds the 1e-25 values, so
  // their median is not within the stated accuracy there, while p99 is.
  const McPartial sk = partial_of(s, all_blocks(blocks), 30);
  const std::vector<Summary> sum = sk.summaries();
  std::vector<double> col;
  for (const RunRow& r : s.rows)
    if (r.ok) col.push_back(r.fine[0]);
  const Summary exact = summarize(col);
  const Summary& got = sum[static_cast<std::size_t>(s.layout.fine_cell(0, 0))];
  BOOST_TEST(std::abs(got.p99_abs / exact.p99_abs - 1.0) <= kSketchRelativeAccuracy + 1e-12);
}

// A partial written and read back (what shards and MPI ranks exchange) is the same partial:
// the same bytes when written again, and merged with the other blocks' partial (read back
// too), the unsplit statistics bit for bit; exact cells, sketches whose lowest buckets
// collapsed, NaN, failed runs and per-run values included.
BOOST_AUTO_TEST_CASE(partials_written_and_read_back_merge_to_the_unsplit_result) {
  const int blocks = 7;
  const Synthetic s = synthetic(blocks * kStatsBlockRuns - 5, 6, true);
  const int runs = static_cast<int>(s.rows.size());
  for (const std::size_t capacity : {std::size_t{100000}, std::size_t{30}}) {
    const std::vector<Summary> want = partial_of(s, all_blocks(blocks), capacity).summaries();
    const McPartial first = partial_of(s, {5, 1, 0}, capacity);
    const McPartial second = partial_of(s, {6, 2, 3, 4}, capacity);
    ByteWriter w1, w2;
    first.write(w1);
    second.write(w2);
    ByteReader r1(w1.bytes()), r2(w2.bytes());
    McPartial a = McPartial::read(r1, s.layout, capacity, true, runs);
    McPartial b = McPartial::read(r2, s.layout, capacity, true, runs);
    BOOST_TEST(r1.done());
    BOOST_TEST(r2.done());
    BOOST_TEST((a.blocks() == std::vector<int>{0, 1, 5}));
    ByteWriter again;
    a.write(again);
    BOOST_TEST((again.bytes() == w1.bytes()), "capacity " << capacity);
    a.merge(std::move(b));
    BOOST_TEST(same_bits(want, a.summaries()), "capacity " << capacity);
    const McPartial whole = partial_of(s, all_blocks(blocks), capacity);
    BOOST_TEST(a.listed_failures() == whole.listed_failures());
    BOOST_TEST(a.failed() == whole.failed());
    BOOST_TEST(a.cvode().steps == whole.cvode().steps);
    BOOST_TEST(std::equal(a.per_run().begin(), a.per_run().end(), whole.per_run().begin(), same));
    BOOST_TEST(a.percentiles_exact() == (capacity > 1000));
  }
}

// Bytes that are not a partial of this layout are refused, never read beyond their end:
// every truncation, another run count, another layout.
BOOST_AUTO_TEST_CASE(damaged_partials_are_refused) {
  const Synthetic s = synthetic(3 * kStatsBlockRuns);
  const int runs = static_cast<int>(s.rows.size());
  ByteWriter w;
  partial_of(s, {1, 2}, 100000).write(w);
  const std::string& bytes = w.bytes();
  for (std::size_t cut = 0; cut < bytes.size(); cut += 1 + cut / 7) {
    ByteReader r(std::string_view(bytes).substr(0, cut));
    BOOST_CHECK_THROW(McPartial::read(r, s.layout, 100000, true, runs), BinaryFormatError);
  }
  {  // blocks 1 and 2 of a 2-block Monte Carlo: block 2 is outside it
    ByteReader r(bytes);
    BOOST_CHECK_THROW(McPartial::read(r, s.layout, 100000, true, 2 * kStatsBlockRuns),
                      BinaryFormatError);
  }
  {  // the same runs under another layout (one fine epoch fewer)
    std::vector<bool> q(FineSeries::kWidth, false);
    for (int k = 0; k < FineSeries::kWidth; k += 2) q[static_cast<std::size_t>(k)] = true;
    ByteReader r(bytes);
    BOOST_CHECK_THROW(McPartial::read(r, StatsLayout::make(5, q, 4, 2), 100000, true, runs),
                      BinaryFormatError);
  }
  ByteReader whole(bytes);
  BOOST_CHECK_NO_THROW(McPartial::read(whole, s.layout, 100000, true, runs));
}

// Infinities through the block path (two passes, then the tree): counted, the mean the
// infinity or NaN for both signs, sigma NaN, and percentiles between two infinities are
// infinite, not inf - inf = NaN; as summarize() of the same column.
BOOST_AUTO_TEST_CASE(infinities_through_the_block_path) {
  Synthetic s = synthetic(3 * kStatsBlockRuns, 1000);  // run 3 fails
  const int cp = s.layout.fine_cell(2, 0), cb = s.layout.fine_cell(2, 2);
  for (int r : {1, 20, 40}) s.rows[static_cast<std::size_t>(r)].fine[cp] = HUGE_VAL;
  s.rows[7].fine[cb] = HUGE_VAL;
  s.rows[33].fine[cb] = -HUGE_VAL;
  const McPartial p = partial_of(s, all_blocks(3), 100000);
  const std::vector<Summary> sum = p.summaries();
  for (const int cell : {cp, cb}) {
    std::vector<double> col;
    for (const RunRow& r : s.rows)
      if (r.ok) col.push_back(r.fine[static_cast<std::size_t>(cell)]);
    const Summary want = summarize(col);
    const Summary& got = sum[static_cast<std::size_t>(cell)];
    BOOST_TEST(got.n == want.n);
    BOOST_TEST(got.n == 3 * kStatsBlockRuns - 1);
    BOOST_TEST(std::isnan(got.std));
    BOOST_TEST(got.max_abs == HUGE_VAL);
    BOOST_TEST((same(got.mean, want.mean) || (std::isnan(got.mean) && std::isnan(want.mean))),
               "cell " << cell);
    for (const auto& [a, b] :
         {std::pair{got.p50_abs, want.p50_abs}, std::pair{got.p95_abs, want.p95_abs},
          std::pair{got.p99_abs, want.p99_abs}}) {
      BOOST_TEST(!std::isnan(a), "cell " << cell);
      BOOST_TEST(a == b, boost::test_tools::tolerance(1e-7));
    }
  }
  BOOST_TEST(sum[static_cast<std::size_t>(cp)].mean == HUGE_VAL);
  BOOST_TEST(std::isnan(sum[static_cast<std::size_t>(cb)].mean));
  BOOST_TEST(sum[static_cast<std::size_t>(cp)].p99_abs == HUGE_VAL);  // 3 of 47 infinite
}

// A block's moments and percentile buffers, whichever path its tiles take (tiles of only
// finite values: the branch-free passes; tiles with a NaN or an infinity: the general
// ones), are each cell's two-pass statistics over its runs in run order, bit for bit:
// n, max |x|, mean = sum / n, m2 = sum (x - mean)^2 of the finite values, and the |x| of
// its non-NaN values.
BOOST_AUTO_TEST_CASE(block_cells_are_their_two_pass_statistics_in_every_tile) {
  std::vector<bool> q(FineSeries::kWidth, false);
  for (int k = 0; k < FineSeries::kWidth; k += 3) q[static_cast<std::size_t>(k)] = true;
  const StatsLayout layout = StatsLayout::make(60, q, 5, 3);  // > 4 tiles of 256 cells
  BOOST_REQUIRE(layout.cells() > 4 * 256);
  const int cells = layout.cells();
  std::mt19937_64 g(5);
  std::normal_distribution<double> d(0.0, 1.0);
  std::vector<RunRow> rows(kStatsBlockRuns);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    RunRow& row = rows[r];
    row.ok = r != 6;  // one failed run: not in any cell
    row.fine.resize(static_cast<std::size_t>(60 * FineSeries::kWidth));
    for (double& x : row.fine) x = d(g) * 1e-4 + 3e-4;
    row.coarse.resize(15);
    for (double& x : row.coarse) x = d(g);
    for (double& x : row.coarse_final) x = d(g);
    row.by_solver.resize(9);
    for (double& x : row.by_solver) x = d(g);
  }
  // Finite extremes in the first tile (zeros, -0, subnormals, values whose squares
  // overflow), non-finite values in the second tile only (cells 256..511) and at the end.
  for (std::size_t r = 0; r < rows.size(); ++r) {
    rows[r].fine[10] = 0.0;
    rows[r].fine[11] = r % 2 ? -0.0 : 0.0;
    rows[r].fine[12] = (r % 3 ? 1.0 : -1.0) * 4.9e-324 * static_cast<double>(r + 1);
    rows[r].fine[13] = (r % 2 ? 1.0 : -1.0) * 1e200 * static_cast<double>(r + 1);
  }
  rows[2].fine[300] = std::nan("");
  rows[9].fine[301] = HUGE_VAL;
  rows[11].fine[480] = -HUGE_VAL;
  rows[4].by_solver[8] = std::nan("");
  BlockStats block;
  block.reset(layout, 0, false);
  for (int r = 0; r < kStatsBlockRuns; ++r)
    block.add_run(layout, r, rows[static_cast<std::size_t>(r)], false);
  block.summarise(layout);
  const auto value = [&](const RunRow& row, int cell) {
    const int fine = layout.fine_epochs * layout.fine_width();
    if (cell < fine) return row.fine[static_cast<std::size_t>(cell)];
    if (cell < layout.coarse_final_cell(0))
      return row.coarse[static_cast<std::size_t>(cell - layout.coarse_cell(0, 0))];
    if (cell < layout.solver_cell(0, 0))
      return row.coarse_final[cell - layout.coarse_final_cell(0)];
    return row.by_solver[static_cast<std::size_t>(cell - layout.solver_cell(0, 0))];
  };
  int checked_finite = 0, checked_other = 0;
  for (int cell = 0; cell < cells; ++cell) {
    std::int64_t n = 0, inf = 0, pos_inf = 0;
    double max_abs = 0.0, sum = 0.0;
    for (const RunRow& row : rows) {
      const double x = value(row, cell);
      if (!row.ok || std::isnan(x)) continue;
      ++n;
      max_abs = std::max(max_abs, std::abs(x));
      if (std::isinf(x)) {
        ++inf;
        pos_inf += x > 0;
      } else {
        sum += x;
      }
    }
    const double mean = n - inf > 0 ? sum / static_cast<double>(n - inf) : 0.0;
    double m2 = 0.0;
    std::vector<double> abs_values;
    for (const RunRow& row : rows) {
      const double x = value(row, cell);
      if (!row.ok) continue;
      if (std::isfinite(x)) m2 += (x - mean) * (x - mean);
      if (!std::isnan(x)) abs_values.push_back(std::abs(x));
    }
    const Moments& m = block.moments[static_cast<std::size_t>(cell)];
    BOOST_TEST(m.n == n, "cell " << cell);
    BOOST_TEST(m.pos_inf == pos_inf, "cell " << cell);
    BOOST_TEST(m.neg_inf == inf - pos_inf, "cell " << cell);
    BOOST_TEST(same(m.max_abs, max_abs), "cell " << cell);
    BOOST_TEST(same(m.mean, mean), "cell " << cell);
    BOOST_TEST(same(m.m2, m2), "cell " << cell);
    (n == kStatsBlockRuns - 1 && inf == 0 ? checked_finite : checked_other)++;
    const int qc = layout.quantile_cell(cell);
    if (qc < 0) continue;
    AbsQuantiles want;
    for (double a : abs_values) want.append(a);
    const AbsQuantiles& got = block.quantiles[static_cast<std::size_t>(qc)];
    BOOST_TEST(got.count() == want.count(), "cell " << cell);
    // Every order statistic (type 7 at p = i / (n - 1) is the i-th value exactly).
    const std::int64_t count = want.count();
    for (std::int64_t i = 0; i < count; ++i) {
      const double p = count > 1 ? static_cast<double>(i) / static_cast<double>(count - 1) : 0.0;
      BOOST_TEST(same(got.percentile(p), want.percentile(p)), "cell " << cell << " rank " << i);
    }
  }
  BOOST_TEST(checked_other == 4);
  BOOST_TEST(checked_finite == cells - 4);
  BOOST_TEST(block.moments[13].m2 == HUGE_VAL);  // (1e200 ...)^2 overflows on either path
  // A block of failed runs only: every cell empty, every percentile buffer empty.
  BlockStats failed;
  failed.reset(layout, 0, false);
  RunRow bad;
  bad.failure = "test";
  for (int r = 0; r < kStatsBlockRuns; ++r) failed.add_run(layout, r, bad, false);
  failed.summarise(layout);
  for (int cell = 0; cell < cells; ++cell) {
    const Moments& m = failed.moments[static_cast<std::size_t>(cell)];
    BOOST_TEST((m.n == 0 && m.mean == 0.0 && m.m2 == 0.0 && m.max_abs == 0.0), "cell " << cell);
  }
  for (const AbsQuantiles& q : failed.quantiles) BOOST_TEST(q.count() == 0);
}

// More failures than are listed: all counted, the lowest kMaxListedFailures listed, the
// same from shards that each trimmed their own list.
BOOST_AUTO_TEST_CASE(failures_beyond_the_list_are_counted) {
  const int blocks = 140;  // 2240 runs, every second one failing (r % 2 == 1)
  const Synthetic s = synthetic(blocks * kStatsBlockRuns, 2, false);
  int failed = 0;
  std::vector<int> want;
  for (int r = 0; r < static_cast<int>(s.rows.size()); ++r)
    if (!s.rows[static_cast<std::size_t>(r)].ok) {
      ++failed;
      if (static_cast<int>(want.size()) < kMaxListedFailures) want.push_back(r);
    }
  BOOST_REQUIRE(failed > kMaxListedFailures);
  std::vector<int> order = all_blocks(blocks);
  std::reverse(order.begin(), order.end());  // the highest runs first: the list trims
  const McPartial one = partial_of(s, order, 100000);
  McPartial a = partial_of(s, {order.begin(), order.begin() + 70}, 100000);
  a.merge(partial_of(s, {order.begin() + 70, order.end()}, 100000));
  for (const McPartial* p : {&one, static_cast<const McPartial*>(&a)}) {
    BOOST_TEST(p->failed() == failed);
    std::vector<int> listed;
    for (const auto& [run, reason] : p->listed_failures()) {
      listed.push_back(run);
      BOOST_TEST(reason == "test failure " + std::to_string(run));
    }
    BOOST_TEST(listed == want, boost::test_tools::per_element());
  }
}

// Merging refuses what would silently be wrong, and changes nothing when it does.
BOOST_AUTO_TEST_CASE(merging_refuses_overlaps_and_mismatches) {
  const Synthetic s = synthetic(4 * kStatsBlockRuns);
  McPartial a = partial_of(s, {0, 1}, 100000);
  BlockStats bs;
  bs.reset(s.layout, 1, true);
  for (int r = kStatsBlockRuns; r < 2 * kStatsBlockRuns; ++r)
    bs.add_run(s.layout, r, s.rows[static_cast<std::size_t>(r)], true);
  BOOST_CHECK_THROW(a.add(bs), std::invalid_argument);  // block 1 twice
  bs.reset(s.layout, 4, true);
  BOOST_CHECK_THROW(a.add(bs), std::invalid_argument);  // beyond the runs
  bs.reset(s.layout, 2, true);
  bs.add_run(s.layout, 2 * kStatsBlockRuns, s.rows[2 * kStatsBlockRuns], true);
  BOOST_CHECK_THROW(a.add(bs), std::invalid_argument);  // 1 of its 16 runs
  BOOST_CHECK_THROW(a.merge(partial_of(s, {1, 2}, 100000)), std::invalid_argument);  // overlap
  BOOST_CHECK_THROW(a.merge(partial_of(s, {2, 3}, 50)), std::invalid_argument);      // capacity
  {
    McPartial other(StatsLayout::make(5, std::vector<bool>(FineSeries::kWidth, true), 4, 2), 100000,
                    true, static_cast<int>(s.rows.size()));
    BOOST_CHECK_THROW(a.merge(std::move(other)), std::invalid_argument);  // layout
  }
  {
    McPartial other(s.layout, 100000, true, static_cast<int>(s.rows.size()) + 1);
    BOOST_CHECK_THROW(a.merge(std::move(other)), std::invalid_argument);  // run count
  }
  // Nothing changed: the right shard completes it to the unsplit result.
  BOOST_TEST(a.runs_done() == 2 * kStatsBlockRuns);
  BOOST_TEST(a.has_block(1));
  BOOST_TEST(!a.has_block(2));
  a.merge(partial_of(s, {3, 2}, 100000));
  BOOST_TEST(same_bits(partial_of(s, all_blocks(4), 100000).summaries(), a.summaries()));
}

// Once every percentile cell of the partial is a sketch, a block may come as sketch keys
// (the Monte Carlo's workers take the logarithms outside the merge lock): the same
// partial bit for bit, with collapsed sketches too; a keyed block into a cell still exact
// is refused with nothing changed.
BOOST_AUTO_TEST_CASE(keyed_blocks_merge_to_the_same_sketch) {
  const int runs = 13 * kStatsBlockRuns - 5;
  const std::size_t capacity = 40;
  for (const bool wide : {false, true}) {
    const Synthetic s = synthetic(runs, 17, wide);
    const McPartial plain = partial(s, 0, 13, false, capacity);
    McPartial keyed(s.layout, capacity, true, runs);
    BlockStats bs;
    int keyed_blocks = 0;
    for (int b = 0; b < 13; ++b) {
      bs.reset(s.layout, b, true);
      for (int r = b * kStatsBlockRuns; r < std::min(runs, (b + 1) * kStatsBlockRuns); ++r)
        bs.add_run(s.layout, r, s.rows[static_cast<std::size_t>(r)], true);
      const bool keys = keyed.all_sketched();
      bs.summarise(s.layout, keys);
      keyed_blocks += keys ? 1 : 0;
      keyed.add(bs);
    }
    BOOST_TEST(keyed_blocks >= 8, "wide " << wide);
    BOOST_TEST(same_bits(plain.summaries(), keyed.summaries()), "wide " << wide);
  }
  const Synthetic s = synthetic(runs);
  McPartial fresh(s.layout, capacity, true, runs);
  BlockStats bs;
  bs.reset(s.layout, 0, true);
  for (int r = 0; r < kStatsBlockRuns; ++r)
    bs.add_run(s.layout, r, s.rows[static_cast<std::size_t>(r)], true);
  bs.summarise(s.layout, true);
  BOOST_CHECK_THROW(fresh.add(bs), std::invalid_argument);
  BOOST_TEST(fresh.runs_done() == 0);
  BOOST_TEST(!fresh.has_block(0));
}
