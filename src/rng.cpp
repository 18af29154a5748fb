#include "rng.hpp"

#include <cmath>

namespace platalign {

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

namespace {

std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

/// The triple (seed, run index, source) mixed through SplitMix64, so that neighbouring
/// indices give unrelated states.
std::uint64_t stream_key(std::uint64_t seed, std::uint64_t run_index, NoiseSource source) {
  std::uint64_t sm = seed;
  std::uint64_t h = splitmix64(sm);
  sm = h ^ (run_index * 0xD1B54A32D192ED03ULL);
  h = splitmix64(sm);
  sm = h ^ (static_cast<std::uint64_t>(source) * 0x8CB92BA72F3D8DD7ULL);
  return splitmix64(sm);
}

/// Uniform in [0, 1) from the 53 high bits of a draw.
double unit(std::uint64_t u) { return static_cast<double>(u >> 11) * 0x1.0p-53; }

/// The abscissa a 64-bit draw proposes: the low 8 bits pick the layer `i`, the high 53 the
/// signed fraction of the layer's width (disjoint bits, Doornik 2005).
struct Proposal {
  int i;
  double x;
};
inline Proposal propose(std::uint64_t u, const rng_detail::ZigguratTables& z) {
  const int i = static_cast<int>(u & 0xFF);
  return {i, static_cast<double>(static_cast<std::int64_t>(u) >> 11) * 0x1.0p-52 * z.x[i]};
}

/// The rest of ziggurat() for a proposal outside its layer's rectangle: kept from the
/// wedge with probability (f(x) - f_low) / (f_high - f_low), or taken from the tail beyond
/// r by Marsaglia's (1964) method for the base strip; on a rejection, new proposals as
/// ziggurat() makes them. Out of line: about 1 % of the draws come here.
template <class Next>
[[gnu::noinline]] double ziggurat_beyond_rectangle(Proposal p, Next& next) {
  const auto& z = rng_detail::ziggurat_tables();
  constexpr double r = rng_detail::ZigguratTables::kR;
  for (;;) {
    if (p.i == 0) {  // the tail beyond r
      double a, b;
      do {
        a = -std::log(1.0 - unit(next())) / r;  // 1 - U in (0, 1]
        b = -std::log(1.0 - unit(next()));
      } while (b + b < a * a);
      return p.x < 0.0 ? -(r + a) : r + a;
    }
    const double y = z.f[p.i] + unit(next()) * (z.f[p.i + 1] - z.f[p.i]);
    if (y < std::exp(-0.5 * p.x * p.x)) return p.x;
    p = propose(next(), z);
    if (std::fabs(p.x) < z.x[p.i + 1]) return p.x;
  }
}

/// One standard normal by the ziggurat (Marsaglia & Tsang 2000) on 64-bit draws of
/// `next`: a proposal inside its layer's rectangle is returned at once (about 99 %), any
/// other goes on in ziggurat_beyond_rectangle().
template <class Next>
inline double ziggurat(Next& next, const rng_detail::ZigguratTables& z) {
  const Proposal p = propose(next(), z);
  if (std::fabs(p.x) < z.x[p.i + 1]) return p.x;
  return ziggurat_beyond_rectangle(p, next);
}

}  // namespace

namespace rng_detail {

const ZigguratTables& ziggurat_tables() {
  static const ZigguratTables t = [] {
    ZigguratTables z;
    const auto f = [](double x) { return std::exp(-0.5 * x * x); };
    constexpr double r = ZigguratTables::kR, v = ZigguratTables::kV;
    z.x[0] = v / f(r);
    z.x[1] = r;
    for (int i = 1; i < 255; ++i) z.x[i + 1] = std::sqrt(-2.0 * std::log(v / z.x[i] + f(z.x[i])));
    z.x[256] = 0.0;
    for (int i = 0; i <= 256; ++i) z.f[i] = f(z.x[i]);
    return z;
  }();
  return t;
}

}  // namespace rng_detail

Rng::Rng(std::uint64_t seed) {
  std::uint64_t sm = seed;
  for (auto& w : s_) w = splitmix64(sm);
}

Rng::Rng(std::uint64_t seed, std::uint64_t run_index, NoiseSource source) {
  std::uint64_t sm = stream_key(seed, run_index, source);
  for (auto& w : s_) w = splitmix64(sm);
}

namespace {
/// xoshiro256** 1.0 on a state of four words.
inline std::uint64_t xoshiro256ss(std::array<std::uint64_t, 4>& s) {
  const std::uint64_t result = rotl(s[1] * 5, 7) * 9;
  const std::uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl(s[3], 45);
  return result;
}
}  // namespace

std::uint64_t Rng::next_u64() { return xoshiro256ss(s_); }

double Rng::uniform() { return unit(next_u64()); }

double Rng::normal() {
  auto next = [this] { return xoshiro256ss(s_); };
  return ziggurat(next, rng_detail::ziggurat_tables());
}

void Rng::fill_normals(double* out, std::size_t n) {
  // The state in locals (registers) for the whole fill, the rectangle test inline: the
  // same draws in the same order as n calls of normal().
  std::array<std::uint64_t, 4> s = s_;
  auto next = [&s] { return xoshiro256ss(s); };
  const auto& z = rng_detail::ziggurat_tables();
  for (std::size_t i = 0; i < n; ++i) out[i] = ziggurat(next, z);
  s_ = s;
}

Eigen::Vector3d Rng::normal3(const Eigen::Vector3d& mean, const Eigen::Vector3d& sigma) {
  Eigen::Vector3d x;
  for (int i = 0; i < 3; ++i) x(i) = mean(i) + sigma(i) * normal();
  return x;
}

CounterNormals::CounterNormals(std::uint64_t seed, std::uint64_t run_index, NoiseSource source)
    : key_(stream_key(seed, run_index, source)) {}

void CounterNormals::draw(std::uint64_t k, double* out, int n) const {
  std::uint64_t start = key_ ^ (k * 0xD6E8FEB86659FD93ULL);
  std::uint64_t state = splitmix64(start);  // index k's own place in the sequence
  auto next = [&state] { return splitmix64(state); };
  const auto& z = rng_detail::ziggurat_tables();
  for (int i = 0; i < n; ++i) out[i] = ziggurat(next, z);
}

}  // namespace platalign
