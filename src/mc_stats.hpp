#pragma once
/// \file mc_stats.hpp
/// Streaming, mergeable Monte Carlo statistics: what a Monte Carlo keeps instead of every
/// run's history (docs/algorithm.md, "Streaming statistics").
///
/// * Moments (count, mean, M2, max |x|) by two passes over a block of kStatsBlockRuns
///   consecutive runs, and by Chan's pairwise merge between blocks. The
///   blocks are merged as the nodes of one fixed binary tree over the block index (node
///   (l, i) = merge(node (l-1, 2i), node (l-1, 2i+1))): the result does not depend on the
///   order in which blocks finish, on the thread count, or on how the blocks are split
///   into shards.
/// * Percentiles of |x|: exact (type 7) from per-cell buffers while every cell holds at
///   most `exact_capacity` values (a memory parameter, McOptions::percentile_memory_bytes);
///   beyond, a log-bucket quantile sketch of relative accuracy kSketchRelativeAccuracy
///   with at most kSketchMaxBuckets buckets per cell (the lowest ones collapse). Both are
///   functions of the multiset of values only: order-independent as well.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "cvode.hpp"
#include "io/binary.hpp"
#include "stats.hpp"

namespace platalign {

/// Runs per block: the unit of work and of the merge tree. A constant, so the tree (and
/// therefore every rounding) is the same for any thread count.
inline constexpr int kStatsBlockRuns = 16;
/// The percentile sketch: relative accuracy alpha (an estimated percentile of |x| lies
/// within a factor 1 +- alpha of the exact one), buckets per cell.
inline constexpr double kSketchRelativeAccuracy = 0.005;
inline constexpr int kSketchMaxBuckets = 2048;
/// Failed runs listed by index and reason in the report (the lowest indices); all are
/// counted.
inline constexpr int kMaxListedFailures = 1000;

/// Count, mean, sum of squared deviations and max |x| of a stream of values; NaNs are
/// skipped, infinities counted (then mean = the infinity, or NaN for both signs; std NaN),
/// as summarize() treats them.
struct Moments {
  std::int64_t n = 0;  ///< non-NaN values, infinities included
  std::int64_t pos_inf = 0, neg_inf = 0;
  double mean = 0.0;  ///< of the finite values
  double m2 = 0.0;    ///< sum of squared deviations of the finite values
  double max_abs = 0.0;
  void add(double x);
  /// this <- this (+) right, Chan et al.'s update; `this` is the earlier runs.
  void merge(const Moments& right);
};

/// The order statistics of ranks[0..count) (ascending, distinct, each < n; rank 0 the
/// least; std::logic_error otherwise) of n non-negative floats, not NaN (-0 is 0): out[k] is the
/// value a sort would put at ranks[k]. Exact; a radix histogram locates each rank's bucket, so the
/// values are read twice per distinct bucket and compared only within it.
void select_order_statistics(const float* v, std::size_t n, const std::size_t* ranks,
                             std::size_t count, float* out);

/// One contiguous, zero-filled block of memory for the exact percentile buffers of a
/// partial (tens of MB for a large layout), advised to the kernel as transparent huge
/// pages: its first touch then costs one page fault per 2 MiB instead of one per 4 KiB
/// (measured: ~0.1 s of a 1000-run baseline on this VM). Hands out slices, never frees
/// them one by one; its memory goes with it.
class FloatArena {
 public:
  explicit FloatArena(std::size_t floats);
  ~FloatArena();
  FloatArena(const FloatArena&) = delete;
  FloatArena& operator=(const FloatArena&) = delete;
  /// n floats of the arena, or null when it has not that much left.
  float* take(std::size_t n);
  const float* begin() const { return base_; }
  const float* end() const { return base_ + floats_; }

 private:
  void* map_ = nullptr;
  std::size_t map_bytes_ = 0;
  float* base_ = nullptr;
  std::size_t floats_ = 0, used_ = 0;
};

/// The allocator of the exact percentile buffers: slices of an arena when it has one and
/// room, the heap otherwise (a block's buffers, a buffer that outgrows its slice).
template <class T>
struct ArenaAllocator {
  using value_type = T;
  /// A copy keeps its own allocator: an arena is never shared between two partials.
  using propagate_on_container_copy_assignment = std::false_type;
  using propagate_on_container_move_assignment = std::true_type;
  using propagate_on_container_swap = std::true_type;
  FloatArena* arena = nullptr;           ///< where new buffers come from
  const T *lo = nullptr, *hi = nullptr;  ///< its memory: deallocate() reads only this
  ArenaAllocator() = default;
  explicit ArenaAllocator(FloatArena* a) : arena(a), lo(a->begin()), hi(a->end()) {}
  template <class U>
  ArenaAllocator(const ArenaAllocator<U>& o) : arena(o.arena), lo(o.lo), hi(o.hi) {}  // NOLINT
  /// A copy of a buffer is the heap's: it may outlive the arena.
  ArenaAllocator select_on_container_copy_construction() const { return {}; }
  T* allocate(std::size_t n) {
    if (arena)
      if (T* p = arena->take(n)) return p;
    return std::allocator<T>{}.allocate(n);
  }
  void deallocate(T* p, std::size_t n) {
    // A slice goes with the arena; the test reads no memory of it, so a cell may be freed
    // after its arena (a partial moved onto another).
    const auto at = reinterpret_cast<std::uintptr_t>(p);
    if (at >= reinterpret_cast<std::uintptr_t>(lo) && at < reinterpret_cast<std::uintptr_t>(hi))
      return;
    std::allocator<T>{}.deallocate(p, n);
  }
  friend bool operator==(const ArenaAllocator& a, const ArenaAllocator& b) {
    return a.arena == b.arena;
  }
};

/// Percentiles of |x|: exact while the count stays within a capacity, a sketch beyond.
class AbsQuantiles {
 public:
  /// Append |x| (x not NaN) without a capacity check: the per-block buffers.
  /// Kept in single precision (7 significant digits, ample for a percentile; half the
  /// memory).
  void append(double abs_x) { exact_.push_back(static_cast<float>(abs_x)); }
  /// Room for n more exact values at the end, returned for the caller to write: the same
  /// values in the same places as n append() calls (the buffer's capacity may differ).
  float* extend(std::size_t n) {
    exact_.resize(exact_.size() + n);
    return exact_.data() + exact_.size() - n;
  }
  /// Room for n exact values, allocated once (no doubling growth), from `arena` if given
  /// (the cell then must not outlive it).
  void reserve(std::size_t n, FloatArena* arena = nullptr) {
    if (arena) exact_ = std::vector<float, ArenaAllocator<float>>(ArenaAllocator<float>(arena));
    exact_.reserve(n);
  }
  /// Add another cell's values; beyond `capacity` values in all, switch to the sketch.
  void merge(const AbsQuantiles& o, std::size_t capacity);
  std::int64_t count() const;
  bool is_exact() const { return !sketch_; }
  /// Percentile p in [0, 1] of |x| (type 7 between order statistics; NaN when empty).
  double percentile(double p) const;
  /// percentile() of each of p[0..n) into out[0..n), sorting the exact values once.
  void percentiles(const double* p, int n, double* out) const;
  void clear();
  /// Bytes held (buffers and buckets).
  std::size_t bytes() const;
  /// A block's values turned into their sketch keys (the logarithms taken here, in the
  /// worker, not under the merge lock); merge() of keyed values into a sketch adds the
  /// keys in the order the values would have been added: the same sketch bit for bit.
  /// Only for a block bound for a partial whose cell is a sketch already.
  void to_keys();
  bool is_keyed() const { return keyed_; }
  /// Its whole state, exactly (a partial's cell: never keyed); read() replaces this cell's
  /// state with what write() wrote, keeping its reserved buffer for exact values.
  void write(ByteWriter& out) const;
  void read(ByteReader& in);

 private:
  void to_sketch();
  void sketch_add(double abs_x, std::uint64_t count);  ///< counts it in n_
  void sketch_add_key(int key, std::uint64_t count);   ///< does not
  double sketch_order_statistic(std::int64_t i) const;
  double sketch_percentile(double p) const;
  std::vector<float, ArenaAllocator<float>> exact_;
  bool sketch_ = false;
  std::int64_t zeros_ = 0, infs_ = 0, n_ = 0;  ///< sketch: exact zeros, infinities, all
  int lo_key_ = 0;                             ///< key of buckets_[0] (the collapsed one)
  std::vector<std::uint32_t> buckets_;
  bool keyed_ = false;     ///< to_keys(): the values are in keys_ (+ the two counts)
  std::vector<int> keys_;  ///< the finite non-zero values' keys, in value order
  std::int64_t key_zeros_ = 0, key_infs_ = 0;
};

/// Summary (stats.hpp) of a cell from its moments and, if any, its percentiles (else the
/// percentile fields are NaN).
Summary summary_of(const Moments& m, const AbsQuantiles* q);

/// One run as the statistics see it: the fine series of every epoch (FineSeries rows,
/// montecarlo.hpp), the coarse history, the window-end solution and every solver's.
struct RunRow {
  bool ok = false;
  std::string failure;         ///< when !ok
  std::vector<double> fine;    ///< [epoch * FineSeries::kWidth + k]
  std::vector<double> coarse;  ///< [history epoch * 3 + k], NaN where none
  double coarse_final[3] = {0, 0, 0};
  std::vector<double> by_solver;  ///< [solver * 3 + k]
  CvodeStats cvode;
};

/// Where every statistic lives: one cell per (fine epoch, FineSeries component), per
/// (coarse history epoch, axis), per window-end axis and per (solver, axis). Percentiles
/// are kept for the cells of alpha, beta, gamma and the state errors, not for the
/// filter's sigmas or the NEES (only their means are reported).
struct StatsLayout {
  int fine_epochs = 0, coarse_epochs = 0, solvers = 0;
  int fine_cell(int epoch, int k) const;
  int coarse_cell(int epoch, int k) const;
  int coarse_final_cell(int k) const;
  int solver_cell(int s, int k) const;
  int cells() const;
  /// Index into the percentile cells, -1 for a cell without percentiles.
  int quantile_cell(int cell) const { return quantile_index_[cell]; }
  int quantile_cells() const { return quantile_cells_; }
  int fine_width() const { return fine_width_; }
  /// `fine_quantiles[k]`: whether FineSeries component k keeps percentiles.
  static StatsLayout make(int fine_epochs, const std::vector<bool>& fine_quantiles,
                          int coarse_epochs, int solvers);
  bool operator==(const StatsLayout&) const = default;

 private:
  std::vector<int> quantile_index_;
  int quantile_cells_ = 0;
  int fine_width_ = 0;
};

/// The statistics of one block of consecutive runs, accumulated by one worker: the runs'
/// values are buffered (at most kStatsBlockRuns rows) and summarised by two passes per
/// cell when the block is added (the leaves of the merge tree).
struct BlockStats {
  int block = -1;
  int runs = 0, failed = 0;
  std::vector<double> values;  ///< [successful run in block * cells + cell]
  int ok_runs = 0;
  std::vector<Moments> moments;         ///< [cell], filled by summarise()
  std::vector<AbsQuantiles> quantiles;  ///< [quantile cell], filled by summarise()
  std::vector<std::pair<int, std::string>> failures;
  std::vector<double> per_run;  ///< [run in block * McPartial::kPerRunValues + i], if kept
  CvodeStats cvode;
  /// Start block `b` afresh (buffers kept for reuse).
  void reset(const StatsLayout& layout, int b, bool keep_per_run);
  /// Add run `run` (the next one of the block, in order).
  void add_run(const StatsLayout& layout, int run, const RunRow& row, bool keep_per_run);
  /// The moments and percentile buffers of the block's cells (McPartial::add calls it);
  /// with `keys`, the percentile buffers as sketch keys (AbsQuantiles::to_keys: for a
  /// partial whose cells are all sketches, McPartial::all_sketched).
  void summarise(const StatsLayout& layout, bool keys = false);
};

/// The statistics of a set of runs so far: a partial result that merges with others.
class McPartial {
 public:
  /// `reserve`: the exact buffers at their final size at once (a partial that will hold
  /// every block); else they grow with the blocks added (the part of a shard or rank).
  McPartial(const StatsLayout& layout, std::size_t exact_capacity, bool keep_per_run, int runs,
            bool reserve = true);
  // Its cells point into its arena: moved whole (the arena with them), never copied.
  McPartial(McPartial&&) = default;
  McPartial& operator=(McPartial&&) = default;
  McPartial(const McPartial&) = delete;
  McPartial& operator=(const McPartial&) = delete;
  /// Add a finished block (its percentile buffers are moved out; its moments buffer is
  /// swapped for a recycled one of the same size). One call at a time.
  /// Throws std::invalid_argument for a block outside the runs, an incomplete block or a
  /// block already in (nothing is changed then).
  void add(BlockStats& block);
  /// Merge another partial over disjoint blocks (any order: the tree fixes the result).
  /// Throws std::invalid_argument, changing nothing, when the other partial has another
  /// layout, run count, percentile capacity or per-run setting, or shares a block.
  void merge(McPartial&& other);

  // The finished statistics (the merge tree folded; every block must be present).
  std::int64_t runs_done() const { return runs_done_; }
  std::int64_t failed() const { return failed_; }
  const std::map<int, std::string>& listed_failures() const { return failures_; }
  const CvodeStats& cvode() const { return cvode_; }
  /// Every percentile cell is a sketch (from then on a block may come keyed).
  bool all_sketched() const;
  /// The cell summaries, layout order; call once all blocks are in.
  /// (on `threads` threads: the same numbers at any count).
  std::vector<Summary> summaries(int threads = 1) const;
  const std::vector<double>& per_run() const { return per_run_; }
  /// The per-run values moved out (the partial keeps none afterwards).
  std::vector<double> release_per_run() { return std::move(per_run_); }
  /// Whether block b is in.
  bool has_block(int b) const;
  bool per_run_kept() const { return keep_per_run_; }
  bool percentiles_exact() const;
  std::size_t exact_capacity() const { return exact_capacity_; }
  /// Bytes held by the statistics (moments nodes, percentile state, per-run values).
  std::size_t bytes() const;
  /// The blocks in, ascending.
  std::vector<int> blocks() const;

  /// Its state exactly (docs/distributed.md): the blocks in, the counts, the listed
  /// failures, the per-run values of its blocks, the pending nodes of the merge tree and
  /// the percentile cells. A partial read() back from it merges, summarises and compares
  /// bit for bit as this one: what shards and MPI ranks hand to the merge.
  void write(ByteWriter& out) const;
  /// A partial of this layout, run count, capacity and per-run setting from write()'s
  /// bytes; BinaryFormatError for data that does not fit them.
  static McPartial read(ByteReader& in, const StatsLayout& layout, std::size_t exact_capacity,
                        bool keep_per_run, int runs);

  /// Per-run values kept when keep_per_run: coarse alpha, beta, gamma, fine alpha, beta,
  /// gamma at the end, NaN for failed runs ([run * kPerRunValues + i]).
  static constexpr int kPerRunValues = 6;

 private:
  struct Node {
    std::vector<Moments> cells;
  };
  void insert(int level, std::int64_t index, Node node);
  StatsLayout layout_;
  std::size_t exact_capacity_;
  bool keep_per_run_;
  int runs_;
  std::map<std::pair<int, std::int64_t>, Node> nodes_;  ///< pending tree nodes (level, index)
  /// Moments buffers of merged-away nodes, handed back to the blocks: each is a layout's
  /// worth (~0.5 MB for the baseline), so reusing them spares a page fault per 4 KiB.
  std::vector<std::vector<Moments>> spare_cells_;
  /// The exact buffers of quantiles_ when they stay exact (null when the cells will become
  /// sketches); declared before them: it outlives them.
  std::unique_ptr<FloatArena> arena_;
  std::vector<AbsQuantiles> quantiles_;
  std::map<int, std::string> failures_;  ///< the lowest kMaxListedFailures failed runs
  std::int64_t failed_ = 0, runs_done_ = 0;
  CvodeStats cvode_;
  std::vector<double> per_run_;
  std::vector<bool> blocks_in_;  ///< [block]: added, directly or by a merge
};

}  // namespace platalign
