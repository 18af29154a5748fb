#include "shard.hpp"

#include <algorithm>
#include <bit>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include "io/binary.hpp"
#include "io/json_reader.hpp"
#include "version.hpp"

namespace platalign {

using nlohmann::json;

namespace {

constexpr const char* kMagic = "platalign-shard/1";

const char* byte_order() { return std::endian::native == std::endian::little ? "little" : "big"; }

json phase_times_json(const PhaseTimes& t) {
  return {{"draw_s", t.draw_s},
          {"truth_s", t.truth_s},
          {"coarse_s", t.coarse_s},
          {"fine_s", t.fine_s},
          {"scoring_s", t.scoring_s}};
}

[[noreturn]] void bad(const std::string& path, const std::string& field, const std::string& what) {
  throw InputError(path + (field.empty() ? "" : ": " + field) + ": " + what);
}

}  // namespace

json ShardIdentity::to_json() const {
  return {{"version", kVersion},
          {"git_revision", kGitRevision},
          {"byte_order", byte_order()},
          {"case_file", case_file},
          {"case", case_doc},
          {"seed", seed},
          {"runs", runs},
          {"engine", engine_name(engine)},
          {"per_run", keep_per_run},
          {"percentile_memory_bytes", percentile_memory_bytes},
          {"shard_count", shard_count}};
}

std::string shard_file_bytes(const ShardIdentity& id, int index, const McPart& part) {
  ByteWriter w;
  part.partial.write(w);
  const std::string payload = w.release();
  const auto [first, last] = shard_blocks(id.runs, {index, id.shard_count});
  json h = {{"schema", kMagic},
            {"identity", id.to_json()},
            {"shard_index", index},
            {"blocks", {first, last}},
            {"kept_run", part.data.kept_run},
            {"failed_runs", part.partial.failed()},
            {"threads", part.data.threads},
            {"wall_s", part.data.wall_s},
            {"statistics_s", part.data.statistics_s},
            {"statistics_bytes", part.data.stats_peak_bytes},
            {"cpu_s", phase_times_json(part.data.phase_times)},
            {"payload_bytes", payload.size()},
            {"payload_fnv1a64", fnv1a64(payload)}};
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
            "; `run --shard I/N --out PART` writes them)");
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
    f.id.case_file = i.at("case_file").get<std::string>();
    f.id.case_doc = i.at("case");
    f.id.seed = i.at("seed").get<std::uint64_t>();
    f.id.runs = i.at("runs").get<int>();
    f.id.engine = i.at("engine") == "reference" ? McEngine::kReference : McEngine::kStreamed;
    f.id.keep_per_run = i.at("per_run").get<bool>();
    f.id.percentile_memory_bytes = i.at("percentile_memory_bytes").get<std::uint64_t>();
    f.id.shard_count = i.at("shard_count").get<int>();
    f.shard_index = h.at("shard_index").get<int>();
    if (f.id.runs < 1) bad(path, "/identity/runs", "expected at least 1 run");
    if (f.id.shard_count < 1 || f.shard_index < 0 || f.shard_index >= f.id.shard_count)
      bad(path, "/shard_index",
          "shard " + std::to_string(f.shard_index) + " of " + std::to_string(f.id.shard_count) +
              " (expected 0 <= I < N)");
    const auto size = h.at("payload_bytes").get<std::uint64_t>();
    if (bytes.size() - (l2 + 1) != size)
      bad(path, "/payload_bytes",
          "the file holds " + std::to_string(bytes.size() - (l2 + 1)) + " bytes of statistics, " +
              "its header says " + std::to_string(size) + " (a truncated or appended file)");
    f.payload = bytes.substr(l2 + 1);
    if (fnv1a64(f.payload) != h.at("payload_fnv1a64").get<std::uint64_t>())
      bad(path, "/payload_fnv1a64", "the statistics do not match their checksum (a damaged file)");
  } catch (const json::exception& e) {
    bad(path, "", std::string("malformed shard header: ") + e.what());
  }
  return f;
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

McData merge_shards(const std::vector<ShardFile>& shards, const Case& c, const McOptions& opt) {
  if (shards.empty()) throw InputError("merge: no shard files given");
  const ShardFile& first = shards.front();
  const json id0 = first.id.to_json();
  const int n = first.id.shard_count;
  std::map<int, const ShardFile*> by_index;
  for (const ShardFile& f : shards) {
    const json id = f.id.to_json();
    for (const auto& [key, value] : id0.items())
      if (id.at(key) != value)
        bad(f.path, "/identity/" + key,
            "differs from " + first.path + "'s: the shards of another Monte Carlo (" +
                (key == "case" ? std::string("another case document")
                               : id.at(key).dump() + " against " + value.dump()) +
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
      if (!by_index.count(i)) {
        if (count++ < 10) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
      }
    if (count > 10) missing += ", ...";
    bad(first.path, "/identity/shard_count",
        "the Monte Carlo has " + std::to_string(n) + " shards; " + std::to_string(count) +
            " of them missing (shard " + missing + ")");
  }
  McPart merged{start_monte_carlo(c, opt),
                McPartial(stats_layout(c), 0, opt.keep_per_run, 0)};  // replaced below
  McData& d = merged.data;
  bool have = false;
  for (const auto& [index, f] : by_index) {
    ByteReader in(f->payload);
    McPartial p = [&] {
      try {
        McPartial q =
            McPartial::read(in, d.layout, d.percentile_capacity, opt.keep_per_run, opt.runs);
        if (!in.done()) throw BinaryFormatError("bytes after the statistics");
        return q;
      } catch (const BinaryFormatError& e) {
        bad(f->path, "", std::string("its statistics cannot be read: ") + e.what());
      }
    }();
    const auto [b0, b1] = shard_blocks(opt.runs, {index, n});
    std::vector<int> expected;
    for (int b = b0; b < b1; ++b) expected.push_back(b);
    if (p.blocks() != expected)
      bad(f->path, "/blocks",
          "its statistics are not those of blocks [" + std::to_string(b0) + ", " +
              std::to_string(b1) + ") of shard " + std::to_string(index) + "/" + std::to_string(n));
    const json& h = f->header;
    const int kept = h.at("kept_run").get<int>();
    if (kept >= 0 && (d.kept_run < 0 || kept < d.kept_run)) d.kept_run = kept;
    d.threads = std::max(d.threads, h.at("threads").get<int>());
    d.wall_s += h.at("wall_s").get<double>();
    d.statistics_s += h.at("statistics_s").get<double>();
    d.stats_peak_bytes = std::max(d.stats_peak_bytes, h.at("statistics_bytes").get<std::size_t>());
    const json& t = h.at("cpu_s");
    d.phase_times += PhaseTimes{t.at("draw_s").get<double>(), t.at("truth_s").get<double>(),
                                t.at("coarse_s").get<double>(), t.at("fine_s").get<double>(),
                                t.at("scoring_s").get<double>()};
    if (!have) {
      merged.partial = std::move(p);
      have = true;
    } else {
      merged.partial.merge(std::move(p));
    }
  }
  d.shards = n;
  d.kept_computed = false;
  return finish_monte_carlo(c, opt, std::move(merged));
}

}  // namespace platalign
