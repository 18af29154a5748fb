#pragma once
/// \file shard.hpp
/// Shards of a Monte Carlo without MPI (docs/distributed.md): `run CASE --shard I/N --out
/// PART` computes shard I's blocks (McShard) and writes them as a shard file; `merge PART...`
/// reads all N, checks that they are the shards of one Monte Carlo, each once, and
/// merges them into the statistics the unsharded run computes, bit for bit.
///
/// A shard file: the line `platalign-shard/1`, one line of JSON (the header: what the
/// Monte Carlo is, which shard, its timing), then the partial statistics (McPartial::write)
/// of exactly header /payload_bytes bytes with FNV-1a checksum /payload_fnv1a64.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "case.hpp"
#include "montecarlo.hpp"

namespace platalign {

/// The most shards a Monte Carlo is split into (`--shard I/N`).
inline constexpr int kMaxShards = 1 << 20;

/// What every shard of one Monte Carlo shares. Shards merge only when all of it is equal.
struct ShardIdentity {
  std::string case_file;    ///< as named on the command line (the report's /case/file)
  nlohmann::json case_doc;  ///< the case file's document as read
  std::uint64_t seed = 1;
  int runs = 0;
  McEngine engine = McEngine::kStreamed;
  bool keep_per_run = true;
  std::uint64_t percentile_memory_bytes = kDefaultPercentileMemoryBytes;
  int shard_count = 1;
  /// The JSON form of the header's identity fields (with the version and revision built).
  nlohmann::json to_json() const;
};

/// One shard as read back.
struct ShardFile {
  std::string path;
  nlohmann::json header;
  ShardIdentity id;
  int shard_index = 0;
  std::string payload;  ///< McPartial::write()'s bytes
};

/// The shard file's bytes for part `part` of shard `index`.
std::string shard_file_bytes(const ShardIdentity& id, int index, const McPart& part);
/// Read a shard file; InputError naming the file (and the field) for anything that is not a
/// whole, undamaged shard file of this version.
ShardFile read_shard_file(const std::string& path);

/// The case a shard identity describes (its document parsed as the run parsed it, with the
/// seed and run count of the command line); McOptions to match.
Case shard_case(const ShardIdentity& id);
McOptions shard_options(const ShardIdentity& id, int threads);

/// Merge the shard files of one Monte Carlo: InputError (exit 2) naming the file and the
/// field when they are not the N shards of one Monte Carlo each once (another case, seed,
/// run count, engine, version...; a shard missing or twice). The result as
/// run_monte_carlo() of the unsharded run, bit for bit (McData::shards = N).
McData merge_shards(const std::vector<ShardFile>& shards, const Case& c, const McOptions& opt);

}  // namespace platalign
