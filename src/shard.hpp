#pragma once
/// \file shard.hpp
/// Shards without MPI (docs/distributed.md): `run CASE --shard I/N --out PART` computes
/// shard I's contiguous share of the Monte Carlo's blocks, `sweep STUDY --shard I/N --out
/// PART` its share of the study's (point, block) work items (SweepPlan), and each writes
/// them as a shard file; `merge PART...` reads all N, checks that they are the shards of one
/// computation, each once, and makes the report of the unsharded command bit for bit.
///
/// A shard file: the line `platalign-shard/1`, one line of JSON (the header: what was
/// computed, which shard, its timing), then exactly header /payload_bytes bytes with
/// FNV-1a checksum /fnv1a64 (of the header without it and the payload): a count, then per part its
/// point index and the part (write_part). The same part bytes are what MPI ranks send each other.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "case.hpp"
#include "io/binary.hpp"
#include "montecarlo.hpp"
#include "study.hpp"
#include "sweep.hpp"

namespace platalign {

/// The most shards a computation is split into (`--shard I/N`).
inline constexpr int kMaxShards = 1 << 20;

// --- Parts as bytes (shards and MPI ranks) ---------------------------------------------------

/// A part's facts (kept run, threads, timings, statistics memory) and its partial statistics.
void write_part(ByteWriter& out, const McPart& part);
/// A part written by write_part() for a Monte Carlo of `c` with `opt`; BinaryFormatError for
/// bytes that are not one. Its kept run is to be recomputed (kept_computed false).
McPart read_part(ByteReader& in, const Case& c, const McOptions& opt);
/// `from` merged into `into` (parts of one Monte Carlo over disjoint blocks): the
/// statistics (McPartial::merge), the lowest kept run, the phase times, statistics time
/// and wall time summed, the largest thread count and statistics memory.
void merge_parts(McPart& into, McPart&& from);

// --- Shard files -----------------------------------------------------------------------------

/// What every shard of one computation shares. Shards merge only when all of it is equal.
struct ShardIdentity {
  std::string kind = "run";  ///< "run" (a case's Monte Carlo) or "sweep" (a study's)
  std::string case_file;     ///< run: as named on the command line (the report's /case/file)
  nlohmann::json case_doc;   ///< run: the case file's document as read
  std::string study_file;    ///< sweep: as named on the command line
  std::uint64_t study_fingerprint = 0;  ///< sweep: study_fingerprint() of the study
  std::uint64_t seed = 1;
  int runs = 0;
  McEngine engine = McEngine::kStreamed;
  bool keep_per_run = true;
  std::uint64_t percentile_memory_bytes = kDefaultPercentileMemoryBytes;
  std::int64_t items = 0;  ///< the work items shared out: blocks (run), SweepPlan::items()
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
  double wall_s = 0.0;  ///< the shard's computing time (its parts' wall times summed)
  std::string payload;
};

/// The shard file's bytes for shard `index`: its parts, each with its point index (0 for a
/// run).
std::string shard_file_bytes(const ShardIdentity& id, int index,
                             const std::vector<std::pair<int, const McPart*>>& parts);
/// Read a shard file; InputError naming the file (and the field) for anything that is not a
/// whole, undamaged shard file of this build.
ShardFile read_shard_file(const std::string& path);
/// InputError (exit 2) naming the file and the field unless `shards` are the N shards of
/// one computation each once (another kind, case, study, seed, run count, engine, build...;
/// a shard missing or twice). Returns them in shard order.
std::vector<const ShardFile*> check_shard_set(const std::vector<ShardFile>& shards);

/// The case a run shard identity describes (its document parsed as the run parsed it, with
/// the seed and run count of the command line); McOptions to match.
Case shard_case(const ShardIdentity& id);
McOptions shard_options(const ShardIdentity& id, int threads);

/// The statistics of a run's shards, in the order check_shard_set() returns them:
/// run_monte_carlo() of the unsharded run bit for bit (McData::shards = N; the summaries on
/// opt.threads).
McData merge_shards(const std::vector<const ShardFile*>& ordered, const Case& c,
                    const McOptions& opt);

/// What identifies a study's computation: its file as read, its base case as merged, its
/// runs and seed.
std::uint64_t study_fingerprint(const Study& s);
/// A sweep's shards (check_shard_set() order) merged point by point: each point's part,
/// once all its blocks are in, handed to `done` (for finish_sweep_point()).
void merge_sweep_shards(const std::vector<const ShardFile*>& ordered, const Study& s,
                        const SweepPlan& plan,
                        const std::function<void(int point, McPart&&)>& done);

}  // namespace platalign
