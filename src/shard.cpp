#include "shard.hpp"

#include <algorithm>
#include <bit>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <thread>

#include "io/json_reader.hpp"
#include "version.hpp"

namespace platalign {

using nlohmann::json;

namespace {

constexpr const char* kMagic = "platalign-shard/1";

const char* byte_order() { return std::endian::native == std::endian::little ? "little" : "big"; }

/// The header's content hash field (docs/distributed.md, "What a shard's hash detects").
constexpr const char* kHashKey = "keyed_fnv1a64";

/// FNV-1a-64 (the standard offset basis 14695981039346656037 and prime) of `s`, started
/// from the basis xor `key`, its result mixed with the key again: a plain FNV-1a-64 of the
/// same bytes, as a hand editor recomputes it, is not this hash.
std::uint64_t keyed_fnv1a64(std::uint64_t key, std::string_view s) {
  std::uint64_t h = 14695981039346656037ull ^ key;
  for (const unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  h ^= (key << 29) | (key >> 35);
  h *= 1099511628211ull;
  return h ^ (h >> 32);
}

/// The hash of a shard: its key from the computation's identity (the case or study, seed,
/// runs, this build), over the magic line, the header without the hash and the payload.
std::uint64_t shard_hash(const json& header_without_hash, const std::string& payload) {
  const std::string id = header_without_hash.contains("identity")
                             ? header_without_hash.at("identity").dump()
                             : std::string();
  const std::uint64_t key = keyed_fnv1a64(0x706c6174616c6967ull, "platalign-shard-key/1|" + id);
  return keyed_fnv1a64(key,
                       std::string(kMagic) + "\n" + header_without_hash.dump() + "\n" + payload);
}

[[noreturn]] void bad(const std::string& path, const std::string& field, const std::string& what) {
  throw InputError(path + (field.empty() ? "" : ": " + field) + ": " + what);
}

}  // namespace

void write_part(ByteWriter& out, const McPart& part) {
  out.put(part.data.kept_run);
  out.put(part.data.threads);
  out.put(part.data.wall_s);
  out.put(part.data.statistics_s);
  out.put<std::uint64_t>(part.data.stats_peak_bytes);
  out.put(part.data.phase_times);
  part.partial.write(out);
}

McPart read_part(ByteReader& in, const Case& c, const McOptions& opt) {
  McData d = start_monte_carlo(c, opt);
  d.kept_run = in.get<int>();
  d.threads = in.get<int>();
  d.wall_s = in.get<double>();
  d.statistics_s = in.get<double>();
  d.stats_peak_bytes = static_cast<std::size_t>(in.get<std::uint64_t>());
  d.phase_times = in.get<PhaseTimes>();
  d.kept_computed = false;
  if (d.kept_run < -1 || d.kept_run >= opt.runs)
    throw BinaryFormatError("a kept run outside the runs");
  McPartial p = McPartial::read(in, d.layout, d.percentile_capacity, opt.keep_per_run, opt.runs);
  return {std::move(d), std::move(p)};
}

void merge_parts(McPart& into, McPart&& from) {
  into.partial.merge(std::move(from.partial));
  McData& d = into.data;
  const McData& o = from.data;
  if (o.kept_run >= 0 && (d.kept_run < 0 || o.kept_run < d.kept_run)) {
    d.kept_run = o.kept_run;
    d.kept = std::move(from.data.kept);
    d.kept_computed = o.kept_computed;
  }
  d.threads = std::max(d.threads, o.threads);
  d.wall_s += o.wall_s;
  d.statistics_s += o.statistics_s;
  d.stats_peak_bytes = std::max(d.stats_peak_bytes, o.stats_peak_bytes);
  d.phase_times += o.phase_times;
}

json ShardIdentity::to_json() const {
  json j = {{"kind", kind},
            {"version", kVersion},
            {"git_revision", kGitRevision},
            {"byte_order", byte_order()},
            {"seed", seed},
            {"runs", runs},
            {"engine", engine_name(engine)},
            {"per_run", keep_per_run},
            {"percentile_memory_bytes", percentile_memory_bytes},
            {"items", items},
            {"shard_count", shard_count}};
  if (kind == "run") {
    j["case_file"] = case_file;
    j["case"] = case_doc;
  } else {
    j["study_file"] = study_file;
    j["study_fingerprint"] = study_fingerprint;
  }
  return j;
}

std::string shard_file_bytes(const ShardIdentity& id, int index,
                             const std::vector<std::pair<int, const McPart*>>& parts) {
  ByteWriter w;
  std::size_t nonempty = 0;  // a part of no block (an empty shard's) is not written
  for (const auto& [point, part] : parts) nonempty += part->partial.blocks().empty() ? 0 : 1;
  w.put<std::uint64_t>(nonempty);
  std::int64_t runs = 0, failed = 0;
  double wall = 0.0;
  for (const auto& [point, part] : parts) {
    if (part->partial.blocks().empty()) continue;
    w.put(point);
    write_part(w, *part);
    runs += part->partial.runs_done();
    failed += part->partial.failed();
    wall += part->data.wall_s;
  }
  const std::string payload = w.release();
  const auto [first, last] = shard_range(id.items, {index, id.shard_count});
  json h = {{"schema", kMagic},     {"identity", id.to_json()},
            {"shard_index", index}, {"items", {first, last}},
            {"runs_done", runs},    {"failed_runs", failed},
            {"wall_s", wall},       {"payload_bytes", payload.size()}};
  // The hash covers the header (without itself) and the statistics: an edited seed or
  // case is as damaged as a flipped statistic, and a plain FNV-1a recomputed after an edit
  // does not match it (keyed_fnv1a64).
  h[kHashKey] = shard_hash(h, payload);
  return std::string(kMagic) + "\n" + h.dump() + "\n" + payload;
}

ShardFile read_shard_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) bad(path, "", "cannot open the shard file");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t l1 = bytes.find('\n');
  if (l1 == std::string::npos || bytes.compare(0, l1, kMagic) != 0)
    bad(path, "",
        std::string("not a shard file (its first line is not ") + kMagic +
            "; `run` and `sweep` with --shard I/N --out PART write them)");
  const std::size_t l2 = bytes.find('\n', l1 + 1);
  if (l2 == std::string::npos) bad(path, "", "the shard header ends early (a truncated file)");
  ShardFile f;
  f.path = path;
  const JsonReader r = parse_json_text(bytes.substr(l1 + 1, l2 - l1 - 1), path);
  f.header = r.doc();
  try {
    const json& h = f.header;
    const json& i = h.at("identity");
    if (i.at("version") != kVersion || i.at("git_revision") != kGitRevision)
      bad(path, "/identity/version",
          "written by platalign " + i.at("version").get<std::string>() + " (" +
              i.at("git_revision").get<std::string>() + "), this is " + kVersion + " (" +
              kGitRevision + "): shards merge only with the build that wrote them");
    if (i.at("byte_order") != byte_order())
      bad(path, "/identity/byte_order", "written on a machine of another byte order");
    f.id.kind = i.at("kind").get<std::string>();
    if (f.id.kind != "run" && f.id.kind != "sweep")
      bad(path, "/identity/kind", "expected run or sweep, got " + i.at("kind").dump());
    if (f.id.kind == "run") {
      f.id.case_file = i.at("case_file").get<std::string>();
      f.id.case_doc = i.at("case");
    } else {
      f.id.study_file = i.at("study_file").get<std::string>();
      f.id.study_fingerprint = i.at("study_fingerprint").get<std::uint64_t>();
    }
    f.id.seed = i.at("seed").get<std::uint64_t>();
    const auto whole = [&](const json& v, const char* field, std::int64_t lo, std::int64_t hi) {
      if (!v.is_number_integer() || v.get<std::int64_t>() < lo || v.get<std::int64_t>() > hi)
        bad(path, field,
            "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                "], got " + v.dump());
      return v.get<std::int64_t>();
    };
    f.id.runs = static_cast<int>(whole(i.at("runs"), "/identity/runs", 1, kMaxMonteCarloRuns));
    f.id.shard_count =
        static_cast<int>(whole(i.at("shard_count"), "/identity/shard_count", 1, kMaxShards));
    f.shard_index =
        static_cast<int>(whole(h.at("shard_index"), "/shard_index", 0, f.id.shard_count - 1));
    if (i.at("engine") != "reference" && i.at("engine") != "streamed")
      bad(path, "/identity/engine", "expected streamed or reference, got " + i.at("engine").dump());
    f.id.engine = i.at("engine") == "reference" ? McEngine::kReference : McEngine::kStreamed;
    f.id.keep_per_run = i.at("per_run").get<bool>();
    f.id.percentile_memory_bytes = i.at("percentile_memory_bytes").get<std::uint64_t>();
    f.id.items = i.at("items").get<std::int64_t>();
    if (f.id.items < 0) bad(path, "/identity/items", "expected a count of work items");
    const auto size = h.at("payload_bytes").get<std::uint64_t>();
    if (bytes.size() - (l2 + 1) != size)
      bad(path, "/payload_bytes",
          "the file holds " + std::to_string(bytes.size() - (l2 + 1)) + " bytes of statistics, " +
              "its header says " + std::to_string(size) + " (a truncated or appended file)");
    f.payload = bytes.substr(l2 + 1);
    json unsummed = h;
    unsummed.erase(kHashKey);
    const std::string hash_field = std::string("/") + kHashKey;
    if (!h.contains(kHashKey) || !h.at(kHashKey).is_number_unsigned())
      bad(path, hash_field, "missing: not a shard file of this build");
    // The header as this build writes it, byte for byte: an edit that parses to the same
    // value (1.5 as 1.50, spaces) is an edit too.
    if (bytes.compare(l1 + 1, l2 - l1 - 1, h.dump()) != 0)
      bad(path, "", "the header is not the one platalign wrote (an edited file)");
    if (shard_hash(unsummed, f.payload) != h.at(kHashKey).get<std::uint64_t>())
      bad(path, hash_field,
          "the header and statistics do not match their content hash (a damaged or edited "
          "file; the hash detects an edit by anyone who does not recompute it: it is not a "
          "signature)");
    f.wall_s = h.at("wall_s").get<double>();
  } catch (const json::exception& e) {
    bad(path, "", std::string("malformed shard header: ") + e.what());
  }
  return f;
}

std::vector<const ShardFile*> check_shard_set(const std::vector<ShardFile>& shards) {
  if (shards.empty()) throw InputError("merge: no shard files given");
  const ShardFile& first = shards.front();
  const json id0 = first.id.to_json();
  const int n = first.id.shard_count;
  std::map<int, const ShardFile*> by_index;
  // The case or study file's name is not the computation's identity (its document, its
  // study fingerprint are): `./cases/x.json`, `cases/x.json`, an absolute path or a
  // symbolic link name the same computation. The merged report names the first shard's.
  const auto spelled = [](const std::string& key) {
    return key == "case_file" || key == "study_file";
  };
  for (const ShardFile& f : shards) {
    const json id = f.id.to_json();
    if (f.id.kind != first.id.kind)
      bad(f.path, "/identity/kind",
          "a " + f.id.kind + "'s shard, " + first.path + " is a " + first.id.kind +
              "'s: the shards of another computation");
    for (const auto& [key, value] : id0.items())
      if (!spelled(key) && (!id.contains(key) || id.at(key) != value))
        bad(f.path, "/identity/" + key,
            "differs from " + first.path + "'s: the shards of another computation (" +
                (key == "case" ? std::string("another case document")
                               : (id.contains(key) ? id.at(key).dump() : "none") + " against " +
                                     value.dump()) +
                ")");
    const auto [at, fresh] = by_index.emplace(f.shard_index, &f);
    if (!fresh)
      bad(f.path, "/shard_index",
          "shard " + std::to_string(f.shard_index) + "/" + std::to_string(n) + " is given twice (" +
              at->second->path + " and " + f.path + ")");
  }
  if (static_cast<int>(by_index.size()) != n) {
    std::string missing;
    int count = 0;
    for (int i = 0; i < n; ++i)
      if (!by_index.count(i) && count++ < 10)
        missing += (missing.empty() ? "" : ", ") + std::to_string(i);
    if (count > 10) missing += ", ...";
    bad(first.path, "/identity/shard_count",
        "the computation has " + std::to_string(n) + " shards; " + std::to_string(count) +
            " of them missing (shard " + missing + ")");
  }
  std::vector<const ShardFile*> ordered;
  for (const auto& [index, f] : by_index) ordered.push_back(f);
  return ordered;
}

Case shard_case(const ShardIdentity& id) {
  Case c = parse_case(id.case_doc, id.case_file);
  c.monte_carlo.seed = id.seed;
  c.monte_carlo.runs = id.runs;
  return c;
}

McOptions shard_options(const ShardIdentity& id, int threads) {
  McOptions o;
  o.runs = id.runs;
  o.seed = id.seed;
  o.threads = threads;
  o.keep_per_run = id.keep_per_run;
  o.percentile_memory_bytes = static_cast<std::size_t>(id.percentile_memory_bytes);
  o.engine = id.engine;
  return o;
}

namespace {

/// Each shard's parts read and merged per point: `item(i)` is work item i's (point, block),
/// `case_of(point)` the point's case, `blocks` a point's block count and `opt` the options.
/// A shard's parts must be exactly those of its item range. A point whose blocks are all
/// in is handed to `done` at once and dropped: the merge holds the points that span the
/// shard being read, not all of them.
template <class ItemOf, class CaseOf>
void merge_shard_parts(const std::vector<const ShardFile*>& ordered, std::size_t points, int blocks,
                       const ItemOf& item, const CaseOf& case_of, const McOptions& opt,
                       const std::function<void(int point, McPart&&)>& done) {
  std::vector<std::optional<McPart>> merged(points);
  for (const ShardFile* f : ordered) {
    const auto [a, b] = shard_range(f->id.items, {f->shard_index, f->id.shard_count});
    std::map<int, std::vector<int>> expected;
    for (std::int64_t i = a; i < b; ++i) {
      const SweepItem it = item(i);
      expected[it.point].push_back(it.block);
    }
    std::map<int, McPart> got;
    try {
      ByteReader in(f->payload);
      const std::size_t n = in.count(points, sizeof(int));
      for (std::size_t k = 0; k < n; ++k) {
        const int point = in.get<int>();
        if (point < 0 || static_cast<std::size_t>(point) >= points || !case_of(point) ||
            got.count(point))
          throw BinaryFormatError("a part of point " + std::to_string(point) +
                                  ", not one of this shard's");
        got.emplace(point, read_part(in, *case_of(point), opt));
      }
      if (!in.done()) throw BinaryFormatError("bytes after the statistics");
    } catch (const BinaryFormatError& e) {
      bad(f->path, "/payload_bytes", std::string("its statistics cannot be read: ") + e.what());
    }
    for (auto& [point, part] : got) {
      const auto want = expected.find(point);
      const int kept = part.data.kept_run;
      const std::vector<int> in = part.partial.blocks();
      if (kept >= 0 && !std::binary_search(in.begin(), in.end(), kept / kStatsBlockRuns))
        bad(f->path, "/payload_bytes",
            "its kept run " + std::to_string(kept) + " is not one of its runs");
      if (want == expected.end() || in != want->second)
        bad(f->path, "/items",
            "its statistics are not those of work items [" + std::to_string(a) + ", " +
                std::to_string(b) + ") of shard " + std::to_string(f->shard_index) + "/" +
                std::to_string(f->id.shard_count));
      expected.erase(want);
      std::optional<McPart>& m = merged[static_cast<std::size_t>(point)];
      if (!m)
        m.emplace(std::move(part));
      else
        merge_parts(*m, std::move(part));
      if (static_cast<int>(m->partial.blocks().size()) == blocks) {
        done(point, std::move(*m));
        m.reset();
      }
    }
    if (!expected.empty())
      bad(f->path, "/items",
          "the statistics of point " + std::to_string(expected.begin()->first) + " are missing");
  }
  for (std::size_t p = 0; p < points; ++p)
    if (merged[p])  // the shards are complete (check_shard_set): every item is in one
      throw std::logic_error("merge: point " + std::to_string(p) + " has blocks missing");
}

}  // namespace

McData merge_shards(const std::vector<const ShardFile*>& ordered, const Case& c,
                    const McOptions& opt) {
  const ShardFile& first = *ordered.front();
  if (first.id.kind != "run") bad(first.path, "/identity/kind", "the shards of a sweep");
  const int blocks = blocks_of(opt.runs);
  if (first.id.items != blocks)
    bad(first.path, "/identity/items", "not the blocks of the run count");
  std::optional<McPart> all;
  merge_shard_parts(
      ordered, 1, blocks,
      [](std::int64_t i) {
        return SweepItem{0, static_cast<int>(i)};
      },
      [&c](int) { return &c; }, opt, [&all](int, McPart&& p) { all.emplace(std::move(p)); });
  if (!all) bad(first.path, "/items", "no statistics in any shard");
  all->data.shards = static_cast<int>(ordered.size());
  // The summaries on this process's threads (`merge --threads`), the same numbers at any.
  all->data.threads = resolved_threads(opt.threads);
  return finish_monte_carlo(c, opt, std::move(*all));
}

std::uint64_t study_fingerprint(const Study& s) {
  return fnv1a64(s.echo.dump() + "|" + s.base_echo.dump() + "|" + std::to_string(s.runs) + "|" +
                 std::to_string(s.seed));
}

void merge_sweep_shards(const std::vector<const ShardFile*>& ordered, const Study& s,
                        const SweepPlan& plan,
                        const std::function<void(int point, McPart&&)>& done) {
  const ShardFile& first = *ordered.front();
  if (first.id.kind != "sweep") bad(first.path, "/identity/kind", "the shards of a run");
  if (first.id.study_fingerprint != study_fingerprint(s))
    bad(first.path, "/identity/study_fingerprint",
        "the study " + first.id.study_file +
            " (or its base case) now differs from the one the shards were computed from");
  if (first.id.items != plan.items())
    bad(first.path, "/identity/items", "not the work items of the study");
  merge_shard_parts(
      ordered, plan.points.size(), plan.blocks_per_point,
      [&plan](std::int64_t i) { return plan.item(i); },
      [&plan](int point) -> const Case* {
        const auto& c = plan.cases[static_cast<std::size_t>(point)];
        return c ? &*c : nullptr;
      },
      sweep_point_options(s, 0), done);
}

}  // namespace platalign
