#define BOOST_TEST_MODULE shard
#include <boost/test/unit_test.hpp>
#include <cstring>
#include <fstream>

#include "report.hpp"
#include "shard.hpp"
#include "support/cases.hpp"
#include "support/temp_dir.hpp"

using namespace platalign;
using nlohmann::json;

namespace {

/// Baseline physics, shortened: 10 s coarse + 40 s fine.
json short_doc() {
  return {{"schema", "platalign-case/1"},
          {"name", "shard-test"},
          {"site", {{"latitude_deg", 28.2}, {"longitude_deg", 112.9}, {"height_m", 50.0}}},
          {"fine", test::paper_tuning()},
          {"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 50.0}}},
          {"claims", json::array()}};
}

ShardIdentity identity(int runs, int shards, std::uint64_t seed = 5) {
  ShardIdentity id;
  id.case_file = "cases/shard-test.json";
  id.case_doc = short_doc();
  id.seed = seed;
  id.runs = runs;
  id.items = (runs + kStatsBlockRuns - 1) / kStatsBlockRuns;
  id.shard_count = shards;
  return id;
}

/// Shard `index` of the identity's Monte Carlo, written to dir/shard-<index> and read back.
ShardFile shard(const ShardIdentity& id, int index, const test::TempDir& dir, int threads = 1) {
  const Case c = shard_case(id);
  const McOptions o = shard_options(id, threads);
  const auto [first, last] = shard_blocks(id.runs, {index, id.shard_count});
  int next = first;
  const McPart part = run_monte_carlo_part(c, o, [&](int) { return next < last ? next++ : -1; });
  const std::string path = (dir.path / ("shard-" + std::to_string(index))).string();
  std::ofstream(path, std::ios::binary) << shard_file_bytes(id, index, {{0, &part}});
  return read_shard_file(path);
}

std::vector<ShardFile> all_shards(const ShardIdentity& id, const test::TempDir& dir) {
  std::vector<ShardFile> v;
  for (int i = 0; i < id.shard_count; ++i) v.push_back(shard(id, i, dir, 1 + i % 2));
  return v;
}

json report_of(const Case& c, const McData& d, const McOptions& o) {
  json r = build_report(c, d, o, {});
  r.erase("performance");
  r.erase("generated_utc");
  return r;
}

/// The message of the InputError `f` throws ("" if none).
template <class F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace

// Every block in exactly one shard, the shards contiguous and in order, for shard counts
// below, at and above the block count.
BOOST_AUTO_TEST_CASE(shards_partition_the_blocks) {
  for (const int runs : {1, 16, 17, 100, 1000})
    for (int n = 1; n <= 70; ++n) {
      int next = 0;
      for (int i = 0; i < n; ++i) {
        const auto [first, last] = shard_blocks(runs, {i, n});
        BOOST_TEST(first == next);
        BOOST_TEST(last >= first);
        next = last;
      }
      BOOST_TEST(next == (runs + kStatsBlockRuns - 1) / kStatsBlockRuns);
    }
  BOOST_CHECK_THROW(shard_blocks(100, {3, 3}), std::invalid_argument);
  BOOST_CHECK_THROW(shard_blocks(100, {-1, 3}), std::invalid_argument);
  BOOST_CHECK_THROW(shard_blocks(100, {0, 0}), std::invalid_argument);
}

// The shards of a Monte Carlo, written to files, read back and merged in any order: the
// unsharded run's statistics, per-run values, kept run and report, bit for bit, for 1, 2,
// 3 and more shards than blocks (empty shards).
BOOST_AUTO_TEST_CASE(merged_shards_are_the_unsharded_run) {
  const int runs = 4 * kStatsBlockRuns + 5;  // 5 blocks, the last one short
  const ShardIdentity id1 = identity(runs, 1);
  const Case c = shard_case(id1);
  const McOptions o = shard_options(id1, 2);
  const McData whole = run_monte_carlo(c, o);
  const json want = report_of(c, whole, o);
  for (const int n : {1, 2, 3, 7}) {
    const test::TempDir dir;
    std::vector<ShardFile> shards = all_shards(identity(runs, n), dir);
    std::reverse(shards.begin(), shards.end());
    const McData d = merge_shards(check_shard_set(shards), c, o);
    BOOST_TEST(d.shards == n);
    BOOST_TEST(same_bits(whole.cells, d.cells), n << " shards");
    BOOST_TEST((whole.per_run.size() == d.per_run.size() &&
                std::memcmp(whole.per_run.data(), d.per_run.data(),
                            d.per_run.size() * sizeof(double)) == 0));
    BOOST_TEST(d.kept_run == whole.kept_run);
    BOOST_TEST(d.failed_runs == whole.failed_runs);
    BOOST_TEST(d.cvode.steps == whole.cvode.steps);
    const json got = report_of(c, d, o);
    for (const auto& [key, value] : want.items())
      BOOST_TEST((got.contains(key) && got.at(key) == value), "/" << key << ", " << n << " shards");
    BOOST_TEST(got.size() == want.size());
  }
  // Another seed gives other numbers: the comparison can fail.
  const test::TempDir dir;
  const McData other = merge_shards(check_shard_set(all_shards(identity(runs, 2, 6), dir)), c, o);
  BOOST_TEST(!same_bits(whole.cells, other.cells));
}

// Shards that are not the N shards of one Monte Carlo, each once, are refused naming the
// file and the field: a shard missing, a shard twice, another seed, run count, case or
// shard count.
BOOST_AUTO_TEST_CASE(shards_of_another_monte_carlo_are_refused) {
  const int runs = 3 * kStatsBlockRuns;
  const test::TempDir dir, other;
  const ShardIdentity id = identity(runs, 3);
  const Case c = shard_case(id);
  const McOptions o = shard_options(id, 1);
  std::vector<ShardFile> s = all_shards(id, dir);
  std::string m = input_error([&] { merge_shards(check_shard_set({s[0], s[2]}), c, o); });
  BOOST_TEST(contains(m, "1 of them missing (shard 1)"), m);
  m = input_error([&] { merge_shards(check_shard_set({s[0], s[1], s[1], s[2]}), c, o); });
  BOOST_TEST(contains(m, "shard 1/3 is given twice"), m);
  BOOST_TEST(contains(m, "/shard_index"), m);

  ShardIdentity seed = id;
  seed.seed = 9;
  m = input_error([&] {
    merge_shards(check_shard_set({s[0], shard(seed, 1, other), s[2]}), c, o);
  });
  BOOST_TEST(contains(m, "/identity/seed"), m);
  BOOST_TEST(contains(m, (other.path / "shard-1").string()), m);

  ShardIdentity more = identity(runs - 1, 3);  // the same blocks, one run fewer
  m = input_error([&] {
    merge_shards(check_shard_set({s[0], shard(more, 1, other), s[2]}), c, o);
  });
  BOOST_TEST(contains(m, "/identity/runs"), m);

  ShardIdentity doc = id;
  doc.case_doc["timing"]["total_duration_s"] = 51.0;
  m = input_error([&] { merge_shards(check_shard_set({s[0], shard(doc, 1, other), s[2]}), c, o); });
  BOOST_TEST(contains(m, "/identity/case"), m);

  ShardIdentity count = id;
  count.shard_count = 4;
  m = input_error([&] {
    merge_shards(check_shard_set({s[0], shard(count, 1, other), s[2]}), c, o);
  });
  BOOST_TEST(contains(m, "/identity/shard_count"), m);

  BOOST_CHECK_NO_THROW(
      merge_shards(check_shard_set(s), c, o));  // the refusals above were the changes'
}

// A file that is not a whole, undamaged shard of this build is bad input naming the file:
// not a shard, truncated, appended to, a flipped payload byte, another version.
BOOST_AUTO_TEST_CASE(damaged_shard_files_are_refused) {
  const test::TempDir dir;
  const ShardFile good = shard(identity(2 * kStatsBlockRuns, 1), 0, dir);
  std::string bytes;
  {
    std::ifstream in(good.path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const auto with = [&](const std::string& name, const std::string& content) {
    const std::string p = (dir.path / name).string();
    std::ofstream(p, std::ios::binary) << content;
    return input_error([&] { read_shard_file(p); });
  };
  std::string m = with("text", "{\"a\": 1}\n");
  BOOST_TEST(contains(m, "not a shard file"), m);
  BOOST_TEST(contains(m, (dir.path / "text").string()), m);
  m = with("cut", bytes.substr(0, bytes.size() - 100));
  BOOST_TEST(contains(m, "/payload_bytes"), m);
  m = with("cut-header", bytes.substr(0, 40));
  BOOST_TEST(contains(m, "header ends early"), m);
  m = with("appended", bytes + "x");
  BOOST_TEST(contains(m, "/payload_bytes"), m);
  std::string flipped = bytes;
  flipped[flipped.size() - 77] ^= 0x10;
  m = with("flipped", flipped);
  BOOST_TEST(contains(m, "/keyed_fnv1a64"), m);
  // An edited header (another seed, the statistics left as they were) is as damaged.
  std::string seed = bytes;
  const std::size_t s_at = seed.find("\"seed\":5");
  BOOST_REQUIRE(s_at != std::string::npos);
  seed.replace(s_at, 8, "\"seed\":6");
  m = with("seed", seed);
  BOOST_TEST(contains(m, "/keyed_fnv1a64"), m);
  std::string version = bytes;
  const std::size_t at = version.find("\"version\":\"");
  BOOST_REQUIRE(at != std::string::npos);
  version.replace(at, 11, "\"version\":\"0");
  m = with("version", version);
  BOOST_TEST(contains(m, "/identity/version"), m);
  m = input_error([&] { read_shard_file((dir.path / "absent").string()); });
  BOOST_TEST(contains(m, "cannot open"), m);
  BOOST_CHECK_NO_THROW(read_shard_file(good.path));
}
