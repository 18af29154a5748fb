#include "mc_stats.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <system_error>
#include <thread>

namespace platalign {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

/// gamma = (1 + alpha) / (1 - alpha): bucket k holds |x| in (gamma^(k-1), gamma^k].
const double kSketchGamma = (1.0 + kSketchRelativeAccuracy) / (1.0 - kSketchRelativeAccuracy);
const double kSketchLogGamma = std::log(kSketchGamma);

int sketch_key(double abs_x) {
  return static_cast<int>(std::ceil(std::log(abs_x) / kSketchLogGamma));
}
/// The value that represents bucket k: within a factor 1 +- alpha of all it holds.
double sketch_value(int key) { return 2.0 * std::pow(kSketchGamma, key) / (kSketchGamma + 1.0); }

}  // namespace

// --- Moments -----------------------------------------------------------------------

void Moments::add(double x) {
  if (std::isnan(x)) return;
  ++n;
  const double a = std::abs(x);
  if (a > max_abs) max_abs = a;
  if (std::isinf(x)) {
    (x > 0 ? pos_inf : neg_inf) += 1;
    return;
  }
  const std::int64_t nf = n - pos_inf - neg_inf;
  const double d = x - mean;
  mean += d / static_cast<double>(nf);
  m2 += d * (x - mean);
}

void Moments::merge(const Moments& o) {
  const std::int64_t na = n - pos_inf - neg_inf, nb = o.n - o.pos_inf - o.neg_inf;
  if (nb > 0) {
    if (na == 0) {
      mean = o.mean;
      m2 = o.m2;
    } else {
      const double nt = static_cast<double>(na + nb);
      const double d = o.mean - mean;
      mean += d * (static_cast<double>(nb) / nt);
      m2 += o.m2 + d * d * (static_cast<double>(na) * static_cast<double>(nb) / nt);
    }
  }
  n += o.n;
  pos_inf += o.pos_inf;
  neg_inf += o.neg_inf;
  max_abs = std::max(max_abs, o.max_abs);
}

Summary summary_of(const Moments& m, const AbsQuantiles* q) {
  Summary s;
  s.n = static_cast<int>(m.n);
  if (m.n == 0) {
    s.mean = s.std = s.three_sigma = s.max_abs = s.p50_abs = s.p95_abs = s.p99_abs = kNan;
    s.three_sigma_ci_lo = s.three_sigma_ci_hi = s.rms = kNan;
    return s;
  }
  const bool inf = m.pos_inf + m.neg_inf > 0;
  if (inf) {
    s.mean = m.pos_inf && m.neg_inf ? kNan : (m.pos_inf ? 1.0 : -1.0) * HUGE_VAL;
    s.std = kNan;
    s.rms = HUGE_VAL;
  } else {
    s.mean = m.mean;
    // One run has no sample standard deviation (n - 1 = 0): undefined, null in the report.
    s.std = s.n > 1 ? std::sqrt(m.m2 / (s.n - 1)) : kNan;
    s.rms =
        std::sqrt((m.m2 + static_cast<double>(m.n) * m.mean * m.mean) / static_cast<double>(m.n));
  }
  s.three_sigma = 3.0 * s.std;
  double lo, hi;
  sigma_ci95(s.n, &lo, &hi);
  s.three_sigma_ci_lo = s.three_sigma * lo;
  s.three_sigma_ci_hi = s.three_sigma * hi;
  s.max_abs = m.max_abs;
  if (q && q->count() > 0) {
    static const double kP[3] = {0.50, 0.95, 0.99};
    double v[3];
    q->percentiles(kP, 3, v);
    // The exact buffers are single precision: a float rounded up may exceed the double
    // max |x| by a few 1e-8; the percentile never does.
    for (double& x : v) x = std::min(x, m.max_abs);
    s.p50_abs = v[0];
    s.p95_abs = v[1];
    s.p99_abs = v[2];
  } else {
    s.p50_abs = s.p95_abs = s.p99_abs = kNan;
  }
  return s;
}

// --- Order statistics ----------------------------------------------------------------

void select_order_statistics(const float* v, std::size_t n, const std::size_t* ranks,
                             std::size_t count, float* out) {
  for (std::size_t k = 0; k < count; ++k) {
    if (ranks[k] >= n) throw std::logic_error("select_order_statistics: rank beyond the values");
    if (k > 0 && ranks[k] <= ranks[k - 1])
      throw std::logic_error("select_order_statistics: ranks not ascending and distinct");
  }
  if (count == 0) return;
  // Non-negative floats order as their bit patterns do. Pass 0 finds the keys' range; pass
  // 1 histograms the keys over it in at most kBuckets buckets of 2^shift keys each, and the
  // bucket of each rank follows from the running count; pass 2 gathers the needed buckets'
  // values, each bucket into its own stretch of one buffer, in which the ranks are then
  // selected. No comparison of the bulk depends on the data: no mispredicted branches,
  // unlike a partition; and only the range's buckets are cleared and scanned.
  constexpr std::uint32_t kBuckets = 1024;
  // The magnitude's bits: -0 orders as 0 (a negative value, outside the contract, as its
  // magnitude).
  const auto key = [](float f) { return std::bit_cast<std::uint32_t>(f) & 0x7FFFFFFFu; };
  std::uint32_t lo = 0x7FFFFFFFu, hi = 0;
  for (std::size_t i = 0; i < n; ++i) {
    lo = std::min(lo, key(v[i]));
    hi = std::max(hi, key(v[i]));
  }
  int shift = 0;
  while ((hi >> shift) - (lo >> shift) >= kBuckets) ++shift;
  const std::uint32_t base = lo >> shift;
  const std::uint32_t buckets = (hi >> shift) - base + 1;
  const auto bucket_of = [&](float f) { return (key(f) >> shift) - base; };
  std::uint32_t hist[kBuckets];
  std::fill_n(hist, buckets, 0u);
  for (std::size_t i = 0; i < n; ++i) ++hist[bucket_of(v[i])];
  // Each rank's bucket and its rank within it; the distinct needed buckets (ascending,
  // as the ranks are), each with its stretch [start, start + hist) of the buffer.
  struct Need {
    std::uint32_t bucket;
    std::size_t below;  ///< values in lower buckets
  };
  struct Stretch {
    std::uint32_t bucket;
    std::size_t start, fill;
  };
  thread_local std::vector<Need> need;
  thread_local std::vector<Stretch> stretch;
  need.resize(count);
  stretch.clear();
  std::size_t cum = 0, gathered = 0;
  std::uint32_t b = 0;
  for (std::size_t k = 0; k < count; ++k) {
    while (cum + hist[b] <= ranks[k]) cum += hist[b++];
    need[k] = {b, cum};
    if (stretch.empty() || stretch.back().bucket != b) {
      stretch.push_back({b, gathered, gathered});
      gathered += hist[b];
    }
  }
  // slot[bucket]: 1 + its stretch's index, 0 for a bucket not needed.
  std::uint32_t slot[kBuckets];
  std::fill_n(slot, buckets, 0u);
  for (std::size_t s = 0; s < stretch.size(); ++s)
    slot[stretch[s].bucket] = static_cast<std::uint32_t>(s + 1);
  thread_local std::vector<float> cand;
  cand.resize(gathered);
  for (std::size_t i = 0; i < n; ++i)
    if (const std::uint32_t s = slot[bucket_of(v[i])]) cand[stretch[s - 1].fill++] = v[i];
  std::size_t k = 0;
  for (const Stretch& st : stretch) {
    const auto first = cand.begin() + static_cast<std::ptrdiff_t>(st.start);
    const auto last = cand.begin() + static_cast<std::ptrdiff_t>(st.fill);
    auto from = first;
    for (; k < count && need[k].bucket == st.bucket; ++k) {
      const auto at = first + static_cast<std::ptrdiff_t>(ranks[k] - need[k].below);
      std::nth_element(from, at, last);
      out[k] = *at;
      from = at + 1;
    }
  }
}

// --- FloatArena ----------------------------------------------------------------------

FloatArena::FloatArena(std::size_t floats) : floats_(floats) {
  if (floats == 0) return;
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  const std::size_t bytes = floats * sizeof(float);
  // Mapped with a huge page's room to spare, so that the buffer can start on one.
  map_bytes_ = bytes + kHuge;
  map_ = ::mmap(nullptr, map_bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (map_ == MAP_FAILED) throw std::bad_alloc();
  const auto at = reinterpret_cast<std::uintptr_t>(map_);
  const std::uintptr_t aligned = (at + kHuge - 1) & ~(kHuge - 1);
  base_ = reinterpret_cast<float*>(aligned);
  // Advice only: without transparent huge pages the buffer is the same, in small pages.
  (void)::madvise(base_, bytes, MADV_HUGEPAGE);
}

FloatArena::~FloatArena() {
  if (map_) ::munmap(map_, map_bytes_);
}

float* FloatArena::take(std::size_t n) {
  if (n > floats_ - used_) return nullptr;
  float* p = base_ + used_;
  used_ += n;
  return p;
}

// --- AbsQuantiles --------------------------------------------------------------------

std::int64_t AbsQuantiles::count() const {
  return sketch_ ? n_ : static_cast<std::int64_t>(exact_.size());
}

void AbsQuantiles::clear() {
  exact_.clear();  // keeps the buffer for the next block
  keyed_ = false;
  keys_.clear();
  key_zeros_ = key_infs_ = 0;
  sketch_ = false;
  zeros_ = infs_ = n_ = 0;
  lo_key_ = 0;
  buckets_.clear();
}

std::size_t AbsQuantiles::bytes() const {
  return exact_.capacity() * sizeof(float) + buckets_.capacity() * sizeof(std::uint32_t) +
         keys_.capacity() * sizeof(int);
}

void AbsQuantiles::to_keys() {
  if (sketch_ || keyed_) throw std::logic_error("AbsQuantiles::to_keys: not a block's values");
  keyed_ = true;
  keys_.clear();
  for (const float f : exact_) {
    const double a = f;  // as to_sketch() reads them
    if (a == 0.0)
      ++key_zeros_;
    else if (std::isinf(a))
      ++key_infs_;
    else
      keys_.push_back(sketch_key(a));
  }
  exact_.clear();
}

void AbsQuantiles::sketch_add(double a, std::uint64_t count) {
  n_ += static_cast<std::int64_t>(count);
  if (a == 0.0) {
    zeros_ += static_cast<std::int64_t>(count);
    return;
  }
  if (std::isinf(a)) {
    infs_ += static_cast<std::int64_t>(count);
    return;
  }
  sketch_add_key(sketch_key(a), count);
}

void AbsQuantiles::sketch_add_key(int k, std::uint64_t count) {
  if (buckets_.empty()) {
    lo_key_ = k;
    buckets_.assign(1, 0);
  }
  const int hi_key = lo_key_ + static_cast<int>(buckets_.size()) - 1;
  if (k < lo_key_ || k > hi_key) {
    // The new key range: at most kSketchMaxBuckets keys ending at the highest key; every
    // key below its start is counted in its lowest bucket. The state is a function of the
    // keys added only (the lowest bucket = everything at or below it), whatever the order.
    const int new_hi = std::max(hi_key, k);
    const int new_lo = std::max(std::min(lo_key_, k), new_hi - kSketchMaxBuckets + 1);
    if (new_lo != lo_key_ || new_hi != hi_key) {
      std::vector<std::uint32_t> b(static_cast<std::size_t>(new_hi - new_lo + 1), 0);
      for (std::size_t i = 0; i < buckets_.size(); ++i)
        b[static_cast<std::size_t>(std::max(lo_key_ + static_cast<int>(i), new_lo) - new_lo)] +=
            buckets_[i];
      buckets_.swap(b);  // exactly the range's size: no growth beyond kSketchMaxBuckets
      lo_key_ = new_lo;
    }
  }
  buckets_[static_cast<std::size_t>(std::max(k, lo_key_) - lo_key_)] +=
      static_cast<std::uint32_t>(count);
}

void AbsQuantiles::to_sketch() {
  if (sketch_) return;
  sketch_ = true;
  decltype(exact_) values;
  values.swap(exact_);  // frees the buffer (a slice of an arena stays the arena's)
  for (float a : values) sketch_add(a, 1);
}

void AbsQuantiles::merge(const AbsQuantiles& o, std::size_t capacity) {
  if (o.keyed_) {
    // What sketch_add() would do with each value, the keys taken beforehand.
    if (!sketch_) throw std::logic_error("AbsQuantiles::merge: keyed values into an exact cell");
    n_ += o.key_zeros_ + o.key_infs_ + static_cast<std::int64_t>(o.keys_.size());
    zeros_ += o.key_zeros_;
    infs_ += o.key_infs_;
    for (const int k : o.keys_) sketch_add_key(k, 1);
    return;
  }
  if (!sketch_ && !o.sketch_ && exact_.size() + o.exact_.size() <= capacity) {
    exact_.insert(exact_.end(), o.exact_.begin(), o.exact_.end());
    return;
  }
  to_sketch();
  if (!o.sketch_) {
    for (float a : o.exact_) sketch_add(a, 1);
    return;
  }
  n_ += o.zeros_ + o.infs_;
  zeros_ += o.zeros_;
  infs_ += o.infs_;
  // The range first (its highest, then its lowest occupied key: one re-layout at most
  // each), then the counts, which then land inside it.
  std::size_t first = 0, last = o.buckets_.size();
  while (first < last && o.buckets_[first] == 0) ++first;
  while (last > first && o.buckets_[last - 1] == 0) --last;
  if (first == last) return;
  sketch_add_key(o.lo_key_ + static_cast<int>(last - 1), 0);
  sketch_add_key(o.lo_key_ + static_cast<int>(first), 0);
  for (std::size_t i = 0; i < o.buckets_.size(); ++i)
    if (o.buckets_[i]) {
      n_ += o.buckets_[i];
      sketch_add_key(o.lo_key_ + static_cast<int>(i), o.buckets_[i]);
    }
}

double AbsQuantiles::sketch_order_statistic(std::int64_t i) const {
  if (i < zeros_) return 0.0;
  i -= zeros_;
  for (std::size_t b = 0; b < buckets_.size(); ++b) {
    if (i < static_cast<std::int64_t>(buckets_[b]))
      return sketch_value(lo_key_ + static_cast<int>(b));
    i -= buckets_[b];
  }
  return HUGE_VAL;
}

double AbsQuantiles::percentile(double p) const {
  double out = 0.0;
  percentiles(&p, 1, &out);
  return out;
}

void AbsQuantiles::percentiles(const double* p, int n, double* out) const {
  if (!sketch_) {
    if (exact_.empty()) {
      for (int i = 0; i < n; ++i) out[i] = kNan;
      return;
    }
    // The order statistics each percentile interpolates between (select_order_statistics:
    // the values a full sort would put there, at a fraction of its cost).
    const std::size_t size = exact_.size();
    std::vector<std::size_t> heap_ranks;
    std::size_t local[16];
    std::size_t* ranks = local;
    if (2 * static_cast<std::size_t>(n) > std::size(local)) {
      heap_ranks.resize(2 * static_cast<std::size_t>(n));
      ranks = heap_ranks.data();
    }
    std::size_t count = 0;
    for (int i = 0; i < n; ++i) {
      const double h = (static_cast<double>(size) - 1.0) * p[i];
      const auto lo = static_cast<std::size_t>(std::floor(h));
      ranks[count++] = lo;
      ranks[count++] = std::min(lo + 1, size - 1);
    }
    std::sort(ranks, ranks + count);
    count = static_cast<std::size_t>(std::unique(ranks, ranks + count) - ranks);
    std::vector<float> heap_values;
    float local_values[16];
    float* at_rank = count <= std::size(local_values)
                         ? local_values
                         : (heap_values.resize(count), heap_values.data());
    select_order_statistics(exact_.data(), size, ranks, count, at_rank);
    auto s = [&](std::size_t r) -> double {
      return at_rank[std::lower_bound(ranks, ranks + count, r) - ranks];
    };
    // percentile_sorted()'s interpolation, reading only the selected ranks.
    for (int i = 0; i < n; ++i) {
      const double h = (static_cast<double>(size) - 1.0) * p[i];
      const auto lo = static_cast<std::size_t>(std::floor(h));
      const std::size_t hi = std::min(lo + 1, size - 1);
      const double a = s(lo), b = s(hi);
      out[i] =
          b == a || h == static_cast<double>(lo) ? a : a + (h - static_cast<double>(lo)) * (b - a);
    }
    return;
  }
  for (int i = 0; i < n; ++i) out[i] = sketch_percentile(p[i]);
}

double AbsQuantiles::sketch_percentile(double p) const {
  if (n_ == 0) return kNan;
  const double h = (static_cast<double>(n_) - 1.0) * p;
  const auto lo = static_cast<std::int64_t>(std::floor(h));
  const std::int64_t hi = std::min(lo + 1, n_ - 1);
  const double a = sketch_order_statistic(lo), b = sketch_order_statistic(hi);
  // Two infinities among them: no inf - inf; on an order statistic: no 0 * inf.
  if (a == b || h == static_cast<double>(lo)) return a;
  return a + (h - static_cast<double>(lo)) * (b - a);
}

void AbsQuantiles::write(ByteWriter& out) const {
  if (keyed_) throw std::logic_error("AbsQuantiles::write: a block's keyed values");
  out.put<std::uint8_t>(sketch_ ? 1 : 0);
  if (!sketch_) {
    out.put_vector(exact_);
    return;
  }
  out.put(zeros_);
  out.put(infs_);
  out.put(n_);
  out.put(lo_key_);
  out.put_vector(buckets_);
}

void AbsQuantiles::read(ByteReader& in) {
  const auto kind = in.get<std::uint8_t>();
  if (kind > 1)
    throw BinaryFormatError("a percentile cell of unknown kind " + std::to_string(kind));
  keyed_ = false;
  keys_.clear();
  key_zeros_ = key_infs_ = 0;
  sketch_ = kind == 1;
  if (!sketch_) {
    zeros_ = infs_ = n_ = 0;
    buckets_.clear();
    const std::size_t n = in.count(std::numeric_limits<std::uint32_t>::max(), sizeof(float));
    exact_.resize(n);  // within the reserved buffer when it fits
    in.get_array(exact_.data(), n);
    return;
  }
  decltype(exact_)().swap(exact_);
  zeros_ = in.get<std::int64_t>();
  infs_ = in.get<std::int64_t>();
  n_ = in.get<std::int64_t>();
  lo_key_ = in.get<int>();
  in.get_vector(buckets_, kSketchMaxBuckets);
  std::int64_t sum = zeros_ + infs_;
  for (const auto b : buckets_) sum += b;
  if (zeros_ < 0 || infs_ < 0 || sum != n_)
    throw BinaryFormatError("a percentile sketch whose counts do not add up");
}

// --- StatsLayout ---------------------------------------------------------------------

StatsLayout StatsLayout::make(int fine_epochs, const std::vector<bool>& fine_quantiles,
                              int coarse_epochs, int solvers) {
  StatsLayout l;
  l.fine_epochs = fine_epochs;
  l.coarse_epochs = coarse_epochs;
  l.solvers = solvers;
  l.fine_width_ = static_cast<int>(fine_quantiles.size());
  l.quantile_index_.assign(static_cast<std::size_t>(l.cells()), -1);
  for (int e = 0; e < fine_epochs; ++e)
    for (int k = 0; k < l.fine_width_; ++k)
      if (fine_quantiles[k]) l.quantile_index_[l.fine_cell(e, k)] = l.quantile_cells_++;
  for (int c = l.coarse_cell(0, 0); c < l.cells(); ++c) l.quantile_index_[c] = l.quantile_cells_++;
  return l;
}

int StatsLayout::fine_cell(int epoch, int k) const { return epoch * fine_width_ + k; }
int StatsLayout::coarse_cell(int epoch, int k) const {
  return fine_epochs * fine_width_ + epoch * 3 + k;
}
int StatsLayout::coarse_final_cell(int k) const { return coarse_cell(coarse_epochs, k); }
int StatsLayout::solver_cell(int s, int k) const { return coarse_final_cell(3) + s * 3 + k; }
int StatsLayout::cells() const { return solver_cell(solvers, 0); }

// --- BlockStats ----------------------------------------------------------------------

void BlockStats::reset(const StatsLayout& layout, int b, bool keep_per_run) {
  block = b;
  runs = failed = ok_runs = 0;
  values.resize(static_cast<std::size_t>(layout.cells()) * kStatsBlockRuns);
  moments.clear();
  quantiles.resize(static_cast<std::size_t>(layout.quantile_cells()));
  for (auto& q : quantiles) q.clear();
  failures.clear();
  per_run.assign(keep_per_run ? kStatsBlockRuns * McPartial::kPerRunValues : 0, kNan);
  cvode = CvodeStats{};
}

void BlockStats::add_run(const StatsLayout& layout, int run, const RunRow& row, bool keep_per_run) {
  const int in_block = run - block * kStatsBlockRuns;
  if (in_block != runs) throw std::logic_error("BlockStats: runs must be added in order");
  ++runs;
  cvode += row.cvode;
  if (!row.ok) {  // a failed run is counted, never in a statistic
    ++failed;
    failures.emplace_back(run, row.failure);
    return;
  }
  double* v = &values[static_cast<std::size_t>(ok_runs++) * layout.cells()];
  const int W = layout.fine_width();
  const std::size_t fine = static_cast<std::size_t>(layout.fine_epochs) * W;
  std::copy(row.fine.begin(), row.fine.begin() + static_cast<std::ptrdiff_t>(fine), v);
  std::copy(row.coarse.begin(), row.coarse.begin() + layout.coarse_epochs * 3,
            v + layout.coarse_cell(0, 0));
  for (int k = 0; k < 3; ++k) v[layout.coarse_final_cell(k)] = row.coarse_final[k];
  std::copy(row.by_solver.begin(), row.by_solver.begin() + layout.solvers * 3,
            v + layout.solver_cell(0, 0));
  if (keep_per_run) {
    double* p = &per_run[static_cast<std::size_t>(in_block * McPartial::kPerRunValues)];
    const int last = layout.fine_epochs - 1;
    for (int k = 0; k < 3; ++k) {
      p[k] = row.coarse_final[k];
      p[3 + k] = last >= 0 ? row.fine[static_cast<std::size_t>(last * W + k)] : kNan;
    }
  }
}

void BlockStats::summarise(const StatsLayout& layout, bool keys) {
  // The cells in tiles small enough for the cache: within a tile, run-major loops over the
  // block's row-major values (contiguous, vectorisable) whose moments stay in L1; every
  // cell still sees its runs in run order, so each cell's arithmetic is the per-cell
  // two-pass sum, bit for bit.
  constexpr std::size_t kTile = 256;
  const std::size_t cells = static_cast<std::size_t>(layout.cells());
  moments.assign(cells, Moments{});
  double sum[kTile], max_abs[kTile], mean[kTile], m2[kTile];
  for (std::size_t c0 = 0; c0 < cells; c0 += kTile) {
    const std::size_t n = std::min(kTile, cells - c0);
    Moments* m = &moments[c0];
    const auto value = [&](int r, std::size_t c) { return values[r * cells + c0 + c]; };
    // A tile whose values are all finite (every tile, unless a run stopped early or a cell
    // is NaN by definition) takes the branch-free passes below, any other the general ones:
    // the same operations on each value in the same order, so the same bits.
    std::size_t non_finite = 0;
    for (int r = 0; r < ok_runs; ++r)
      for (std::size_t c = 0; c < n; ++c)
        non_finite += !(std::abs(value(r, c)) <= std::numeric_limits<double>::max());
    std::fill(sum, sum + n, 0.0);
    std::fill(max_abs, max_abs + n, 0.0);
    std::fill(m2, m2 + n, 0.0);
    if (non_finite == 0) {
      for (int r = 0; r < ok_runs; ++r) {
        const double* row = &values[r * cells + c0];
        for (std::size_t c = 0; c < n; ++c) {
          const double a = std::abs(row[c]);
          max_abs[c] = a > max_abs[c] ? a : max_abs[c];
          sum[c] += row[c];
        }
      }
      for (std::size_t c = 0; c < n; ++c) {
        m[c].n = ok_runs;
        m[c].max_abs = max_abs[c];
        mean[c] = ok_runs > 0 ? sum[c] / static_cast<double>(ok_runs) : 0.0;
      }
      for (int r = 0; r < ok_runs; ++r) {
        const double* row = &values[r * cells + c0];
        for (std::size_t c = 0; c < n; ++c) m2[c] += (row[c] - mean[c]) * (row[c] - mean[c]);
      }
      for (std::size_t c = 0; c < n; ++c) {
        m[c].mean = mean[c];
        m[c].m2 = m2[c];
      }
    } else {
      for (int r = 0; r < ok_runs; ++r) {
        const double* row = &values[r * cells + c0];
        for (std::size_t c = 0; c < n; ++c) {
          const double x = row[c];
          if (std::isnan(x)) continue;
          ++m[c].n;
          const double a = std::abs(x);
          if (a > m[c].max_abs) m[c].max_abs = a;
          if (std::isinf(x))
            (x > 0 ? m[c].pos_inf : m[c].neg_inf) += 1;
          else
            sum[c] += x;
        }
      }
      for (std::size_t c = 0; c < n; ++c) {
        const std::int64_t nf = m[c].n - m[c].pos_inf - m[c].neg_inf;
        if (nf > 0) m[c].mean = sum[c] / static_cast<double>(nf);
      }
      for (int r = 0; r < ok_runs; ++r) {
        const double* row = &values[r * cells + c0];
        for (std::size_t c = 0; c < n; ++c) {
          const double x = row[c];
          if (std::isfinite(x)) m[c].m2 += (x - m[c].mean) * (x - m[c].mean);
        }
      }
    }
    // Each percentile cell's values in run order.
    for (std::size_t c = 0; c < n; ++c) {
      const int q = layout.quantile_cell(static_cast<int>(c0 + c));
      if (q < 0) continue;
      AbsQuantiles& aq = quantiles[static_cast<std::size_t>(q)];
      if (non_finite == 0) {
        float* out = aq.extend(static_cast<std::size_t>(ok_runs));
        for (int r = 0; r < ok_runs; ++r) out[r] = static_cast<float>(std::abs(value(r, c)));
      } else {
        for (int r = 0; r < ok_runs; ++r)
          if (!std::isnan(value(r, c))) aq.append(std::abs(value(r, c)));
      }
    }
  }
  if (keys)
    for (auto& q : quantiles) q.to_keys();
}

// --- McPartial -----------------------------------------------------------------------

McPartial::McPartial(const StatsLayout& layout, std::size_t exact_capacity, bool keep_per_run,
                     int runs, bool reserve)
    : layout_(layout),
      exact_capacity_(exact_capacity),
      keep_per_run_(keep_per_run),
      runs_(runs),
      quantiles_(static_cast<std::size_t>(layout.quantile_cells())) {
  // The exact buffers at their final size at once: min(runs, capacity) values per cell.
  // When they will stay exact (runs <= capacity), side by side in one arena; when the
  // cells will become sketches, on the heap, which reuses the freed buffers for the
  // buckets (an arena holds its memory until the partial goes: 73 MB peak RSS against
  // 54 MB at 10^4 baseline runs, measured).
  const std::size_t per_cell =
      std::min<std::size_t>(static_cast<std::size_t>(runs), exact_capacity_);
  if (reserve) {
    if (static_cast<std::size_t>(runs) <= exact_capacity_)
      arena_ = std::make_unique<FloatArena>(per_cell * quantiles_.size());
    for (auto& q : quantiles_) q.reserve(per_cell, arena_.get());
  }
  if (keep_per_run_) per_run_.assign(static_cast<std::size_t>(runs) * kPerRunValues, kNan);
  blocks_in_.assign(static_cast<std::size_t>((runs + kStatsBlockRuns - 1) / kStatsBlockRuns),
                    false);
}

bool McPartial::has_block(int b) const {
  return b >= 0 && b < static_cast<int>(blocks_in_.size()) && blocks_in_[b];
}

void McPartial::insert(int level, std::int64_t index, Node node) {
  for (;;) {
    const auto sib = nodes_.find({level, index ^ 1});
    if (sib == nodes_.end()) {
      nodes_.emplace(std::make_pair(level, index), std::move(node));
      return;
    }
    // The left child (even index) is the earlier runs, whichever finished first.
    Node left = (index & 1) ? std::move(sib->second) : std::move(node);
    const Node& right = (index & 1) ? node : sib->second;
    for (std::size_t c = 0; c < left.cells.size(); ++c) left.cells[c].merge(right.cells[c]);
    std::vector<Moments> spare = std::move((index & 1) ? node.cells : sib->second.cells);
    nodes_.erase(sib);
    spare_cells_.push_back(std::move(spare));
    node = std::move(left);
    ++level;
    index >>= 1;
  }
}

void McPartial::add(BlockStats& b) {
  const int blocks = static_cast<int>(blocks_in_.size());
  if (b.block < 0 || b.block >= blocks)
    throw std::invalid_argument("McPartial: block " + std::to_string(b.block) + " is outside the " +
                                std::to_string(blocks) + " blocks of " + std::to_string(runs_) +
                                " runs");
  if (blocks_in_[b.block])
    throw std::invalid_argument("McPartial: block " + std::to_string(b.block) + " added twice");
  const int size = std::min(kStatsBlockRuns, runs_ - b.block * kStatsBlockRuns);
  if (b.runs != size)
    throw std::invalid_argument("McPartial: block " + std::to_string(b.block) + " has " +
                                std::to_string(b.runs) + " of its " + std::to_string(size) +
                                " runs");
  if (b.moments.empty()) b.summarise(layout_);
  for (std::size_t q = 0; q < quantiles_.size() && q < b.quantiles.size(); ++q)
    if (b.quantiles[q].is_keyed() && quantiles_[q].is_exact())
      throw std::invalid_argument("McPartial: block " + std::to_string(b.block) +
                                  " comes as sketch keys but percentile cell " + std::to_string(q) +
                                  " is still exact");
  blocks_in_[b.block] = true;
  runs_done_ += b.runs;
  failed_ += b.failed;
  cvode_ += b.cvode;
  for (auto& f : b.failures) {
    if (static_cast<int>(failures_.size()) >= kMaxListedFailures &&
        f.first > failures_.rbegin()->first)
      continue;
    failures_.emplace(f.first, std::move(f.second));
    if (static_cast<int>(failures_.size()) > kMaxListedFailures)
      failures_.erase(std::prev(failures_.end()));
  }
  for (std::size_t q = 0; q < quantiles_.size(); ++q)
    quantiles_[q].merge(b.quantiles[q], exact_capacity_);
  if (keep_per_run_)
    for (int i = 0; i < b.runs; ++i)
      for (int k = 0; k < kPerRunValues; ++k)
        per_run_[static_cast<std::size_t>((b.block * kStatsBlockRuns + i) * kPerRunValues + k)] =
            b.per_run[static_cast<std::size_t>(i * kPerRunValues + k)];
  Node node;
  node.cells = std::move(b.moments);
  if (!spare_cells_.empty()) {
    b.moments = std::move(spare_cells_.back());
    spare_cells_.pop_back();
  }
  insert(0, b.block, std::move(node));
}

void McPartial::merge(McPartial&& o) {
  if (!(o.layout_ == layout_) || o.runs_ != runs_ || o.exact_capacity_ != exact_capacity_ ||
      o.keep_per_run_ != keep_per_run_)
    throw std::invalid_argument(
        "McPartial: cannot merge partial statistics of another layout, run count, percentile "
        "capacity or per-run setting");
  for (std::size_t i = 0; i < blocks_in_.size(); ++i)
    if (blocks_in_[i] && o.blocks_in_[i])
      throw std::invalid_argument("McPartial: block " + std::to_string(i) + " is in both partials");
  for (std::size_t i = 0; i < blocks_in_.size(); ++i)
    if (o.blocks_in_[i]) blocks_in_[i] = true;
  runs_done_ += o.runs_done_;
  failed_ += o.failed_;
  cvode_ += o.cvode_;
  for (auto& f : o.failures_) failures_.emplace(f.first, std::move(f.second));
  while (static_cast<int>(failures_.size()) > kMaxListedFailures)
    failures_.erase(std::prev(failures_.end()));
  for (std::size_t q = 0; q < quantiles_.size(); ++q)
    quantiles_[q].merge(o.quantiles_[q], exact_capacity_);
  if (keep_per_run_)
    for (std::size_t i = 0; i < per_run_.size(); ++i)
      if (!std::isnan(o.per_run_[i])) per_run_[i] = o.per_run_[i];
  for (auto& [key, node] : o.nodes_) insert(key.first, key.second, std::move(node));
  o.nodes_.clear();
}

std::vector<Summary> McPartial::summaries(int threads) const {
  if (runs_done_ != runs_)
    throw std::logic_error("McPartial: " + std::to_string(runs_done_) + " of " +
                           std::to_string(runs_) + " runs merged");
  // The nodes left are the binary decomposition of the block range, earliest first.
  std::vector<std::pair<std::int64_t, const Node*>> order;
  for (const auto& [key, node] : nodes_) order.emplace_back(key.second << key.first, &node);
  std::sort(order.begin(), order.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Moments> total(static_cast<std::size_t>(layout_.cells()));
  for (const auto& [start, node] : order)
    for (std::size_t c = 0; c < total.size(); ++c) total[c].merge(node->cells[c]);
  std::vector<Summary> out(total.size());
  // Every cell's summary on its own (its percentiles are most of the cost): split into
  // contiguous ranges over the threads, the same numbers at any count.
  auto range = [&](std::size_t from, std::size_t to) {
    for (std::size_t c = from; c < to; ++c) {
      const int q = layout_.quantile_cell(static_cast<int>(c));
      out[c] = summary_of(total[c], q >= 0 ? &quantiles_[static_cast<std::size_t>(q)] : nullptr);
    }
  };
  const std::size_t n = total.size();
  const auto T = static_cast<std::size_t>(std::max(1, std::min(threads, 64)));
  std::vector<std::thread> pool;
  try {
    for (std::size_t t = 1; t < T; ++t) pool.emplace_back(range, n * t / T, n * (t + 1) / T);
  } catch (const std::system_error&) {  // fewer threads: the rest is done below
  }
  range(0, n * 1 / T);
  for (std::size_t t = pool.size() + 1; t < T; ++t) range(n * t / T, n * (t + 1) / T);
  for (auto& th : pool) th.join();
  return out;
}

std::vector<int> McPartial::blocks() const {
  std::vector<int> b;
  for (std::size_t i = 0; i < blocks_in_.size(); ++i)
    if (blocks_in_[i]) b.push_back(static_cast<int>(i));
  return b;
}

void McPartial::write(ByteWriter& out) const {
  const std::vector<int> in = blocks();
  out.put_vector(in);
  out.put(runs_done_);
  out.put(failed_);
  out.put(cvode_);
  out.put<std::uint64_t>(failures_.size());
  for (const auto& [run, reason] : failures_) {
    out.put(run);
    out.put_string(reason);
  }
  if (keep_per_run_)
    for (const int b : in) {
      const std::size_t from = static_cast<std::size_t>(b) * kStatsBlockRuns * kPerRunValues;
      const std::size_t to = std::min(per_run_.size(), from + kStatsBlockRuns * kPerRunValues);
      out.put_array(per_run_.data() + from, to - from);
    }
  out.put<std::uint64_t>(nodes_.size());
  for (const auto& [key, node] : nodes_) {
    out.put(key.first);
    out.put(key.second);
    out.put_vector(node.cells);
  }
  out.put<std::uint64_t>(quantiles_.size());
  for (const auto& q : quantiles_) q.write(out);
}

McPartial McPartial::read(ByteReader& in, const StatsLayout& layout, std::size_t exact_capacity,
                          bool keep_per_run, int runs) {
  McPartial p(layout, exact_capacity, keep_per_run, runs, false);
  const std::size_t blocks = p.blocks_in_.size();
  std::vector<int> list;
  in.get_vector(list, blocks);
  for (std::size_t i = 0; i < list.size(); ++i)
    if (list[i] < 0 || static_cast<std::size_t>(list[i]) >= blocks ||
        (i > 0 && list[i] <= list[i - 1]))
      throw BinaryFormatError("block list not ascending within the " + std::to_string(blocks) +
                              " blocks");
  std::int64_t expected_runs = 0;
  for (const int b : list) {
    p.blocks_in_[static_cast<std::size_t>(b)] = true;
    expected_runs += std::min(kStatsBlockRuns, runs - b * kStatsBlockRuns);
  }
  p.runs_done_ = in.get<std::int64_t>();
  p.failed_ = in.get<std::int64_t>();
  if (p.runs_done_ != expected_runs || p.failed_ < 0 || p.failed_ > p.runs_done_)
    throw BinaryFormatError("run counts that do not match the blocks");
  p.cvode_ = in.get<CvodeStats>();
  const std::size_t failures = in.count(kMaxListedFailures, 1);
  for (std::size_t i = 0; i < failures; ++i) {
    const int run = in.get<int>();
    p.failures_.emplace(run, in.get_string(1u << 20));
  }
  if (keep_per_run)
    for (const int b : list) {
      const std::size_t from = static_cast<std::size_t>(b) * kStatsBlockRuns * kPerRunValues;
      const std::size_t to = std::min(p.per_run_.size(), from + kStatsBlockRuns * kPerRunValues);
      in.get_array(p.per_run_.data() + from, to - from);
    }
  const std::size_t nodes = in.count(2 * blocks + 64, 1);
  for (std::size_t i = 0; i < nodes; ++i) {
    const int level = in.get<int>();
    const auto index = in.get<std::int64_t>();
    if (level < 0 || level > 62 || index < 0 || blocks == 0 ||
        index > ((static_cast<std::int64_t>(blocks) - 1) >> level))
      throw BinaryFormatError("a merge-tree node outside the blocks");
    Node node;
    in.get_vector(node.cells, static_cast<std::uint64_t>(layout.cells()));
    if (node.cells.size() != static_cast<std::size_t>(layout.cells()))
      throw BinaryFormatError("a merge-tree node of another layout");
    if (!p.nodes_.emplace(std::make_pair(level, index), std::move(node)).second)
      throw BinaryFormatError("a merge-tree node twice");
  }
  if (in.count(p.quantiles_.size(), 1) != p.quantiles_.size())
    throw BinaryFormatError("percentile cells of another layout");
  for (auto& q : p.quantiles_) q.read(in);
  return p;
}

bool McPartial::all_sketched() const {
  for (const auto& q : quantiles_)
    if (q.is_exact()) return false;
  return true;
}

bool McPartial::percentiles_exact() const {
  for (const auto& q : quantiles_)
    if (!q.is_exact()) return false;
  return true;
}

std::size_t McPartial::bytes() const {
  std::size_t b = per_run_.capacity() * sizeof(double);
  for (const auto& [key, node] : nodes_) b += node.cells.capacity() * sizeof(Moments);
  for (const auto& cells : spare_cells_) b += cells.capacity() * sizeof(Moments);
  for (const auto& q : quantiles_) b += q.bytes() + sizeof(AbsQuantiles);
  return b;
}

}  // namespace platalign
