// Unit tests of src/rng.hpp: reproducibility, the published engine, distributions.
#define BOOST_TEST_MODULE rng
#include <algorithm>
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "rng.hpp"

using namespace platalign;

namespace {

// Reference implementations transcribed from Vigna's public-domain code
// (prng.di.unimi.it: splitmix64.c and xoshiro256starstar.c), independent of src/.
struct RefSplitMix64 {
  std::uint64_t x;
  std::uint64_t next() {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9;
    z = (z ^ (z >> 27)) * 0x94d049bb133111eb;
    return z ^ (z >> 31);
  }
};

struct RefXoshiro256ss {
  std::uint64_t s[4];
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  explicit RefXoshiro256ss(std::uint64_t seed) {
    RefSplitMix64 sm{seed};
    for (auto& w : s) w = sm.next();
  }
  std::uint64_t next() {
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
};

std::vector<std::uint64_t> draw_u64(Rng r, int n) {
  std::vector<std::uint64_t> v(n);
  for (auto& x : v) x = r.next_u64();
  return v;
}

double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// The ziggurat as Marsaglia & Tsang (2000) state it, one loop, on the published tables'
// recurrence (src/rng.cpp splits it into an inline rectangle test and an out-of-line rest):
// pins the exact sequence of normals a stream gives.
template <class Next>
double reference_ziggurat(Next next) {
  const auto& z = rng_detail::ziggurat_tables();
  const double r = rng_detail::ZigguratTables::kR;
  const auto unit = [](std::uint64_t u) { return static_cast<double>(u >> 11) * 0x1.0p-53; };
  for (;;) {
    const std::uint64_t u = next();
    const int i = static_cast<int>(u & 0xFF);
    const double x = static_cast<double>(static_cast<std::int64_t>(u) >> 11) * 0x1.0p-52 * z.x[i];
    if (std::fabs(x) < z.x[i + 1]) return x;
    if (i == 0) {
      double a, b;
      do {
        a = -std::log(1.0 - unit(next())) / r;
        b = -std::log(1.0 - unit(next()));
      } while (b + b < a * a);
      return x < 0.0 ? -(r + a) : r + a;
    }
    const double y = z.f[i] + unit(next()) * (z.f[i + 1] - z.f[i]);
    if (y < std::exp(-0.5 * x * x)) return x;
  }
}

}  // namespace

BOOST_AUTO_TEST_CASE(splitmix64_published_first_output) {
  // The first SplitMix64 output from state 0 is the published 0xE220A8397B1DCDAF.
  std::uint64_t st = 0;
  BOOST_TEST(splitmix64(st) == 0xE220A8397B1DCDAFULL);
  BOOST_TEST(st == 0x9E3779B97F4A7C15ULL);  // the state advanced by the golden gamma
  RefSplitMix64 ref{0};
  BOOST_TEST(ref.next() == 0xE220A8397B1DCDAFULL);  // the reference agrees with the publication
  // The next outputs agree with the reference too.
  for (int i = 0; i < 10; ++i) BOOST_TEST(splitmix64(st) == ref.next());
}

BOOST_AUTO_TEST_CASE(raw_engine_is_xoshiro256starstar) {
  for (std::uint64_t seed : {0ULL, 1ULL, 42ULL, 0xFFFFFFFFFFFFFFFFULL}) {
    RefXoshiro256ss ref(seed);
    Rng r(seed);
    // First 3 values required by the brief; 1000 for good measure.
    for (int i = 0; i < 1000; ++i) BOOST_TEST_REQUIRE(r.next_u64() == ref.next());
  }
}

BOOST_AUTO_TEST_CASE(streams_reproducible_and_distinct) {
  const auto a = draw_u64(Rng(7, 3, NoiseSource::kGyroNoise), 64);
  const auto b = draw_u64(Rng(7, 3, NoiseSource::kGyroNoise), 64);
  BOOST_TEST(a == b);
  // Changing any of the triple changes the stream. Two 64-bit words colliding by chance:
  // probability 2^-64 per position; we require that no position matches at all
  // (64 positions: 64 * 2^-64).
  const std::vector<std::vector<std::uint64_t>> others = {
      draw_u64(Rng(7, 4, NoiseSource::kGyroNoise), 64),
      draw_u64(Rng(7, 2, NoiseSource::kGyroNoise), 64),
      draw_u64(Rng(8, 3, NoiseSource::kGyroNoise), 64),
      draw_u64(Rng(7, 3, NoiseSource::kAccelNoise), 64),
      draw_u64(Rng(7, 3, NoiseSource::kSensorErrors), 64),
      draw_u64(Rng(7, 3, NoiseSource::kInitialAttitude), 64),
      draw_u64(Rng(7), 64),
  };
  for (const auto& o : others)
    for (int i = 0; i < 64; ++i) BOOST_TEST(o[i] != a[i]);
  // Normals are reproducible too.
  Rng n1(1, 0, NoiseSource::kAccelNoise), n2(1, 0, NoiseSource::kAccelNoise);
  for (int i = 0; i < 101; ++i) BOOST_TEST(n1.normal() == n2.normal());
}

BOOST_AUTO_TEST_CASE(uniform_in_unit_interval) {
  // Documented scheme: 53 high bits of next_u64 scaled by 2^-53.
  Rng r1(5, 0, NoiseSource::kSensorErrors), r2(5, 0, NoiseSource::kSensorErrors);
  for (int i = 0; i < 1000; ++i)
    BOOST_TEST(r1.uniform() == static_cast<double>(r2.next_u64() >> 11) * 0x1.0p-53);

  Rng r(11);
  const int N = 200000;
  double sum = 0.0, lo = 1.0, hi = 0.0;
  for (int i = 0; i < N; ++i) {
    const double u = r.uniform();
    sum += u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  BOOST_TEST(lo >= 0.0);
  BOOST_TEST(hi < 1.0);
  // Mean: sigma = sqrt(1/12/N); 5-sigma bound (false-failure probability 6e-7).
  BOOST_TEST(std::abs(sum / N - 0.5) <= 5.0 * std::sqrt(1.0 / 12.0 / N));
  // Range version maps into [lo, hi).
  for (int i = 0; i < 1000; ++i) {
    const double u = r.uniform(-2.0, 3.0);
    BOOST_TEST((u >= -2.0 && u < 3.0));
  }
}

BOOST_AUTO_TEST_CASE(normal_moments_and_cdf) {
  Rng r(2024, 0, NoiseSource::kGyroNoise);
  const int N = 200000;
  std::vector<double> x(N);
  double sum = 0.0;
  for (auto& v : x) {
    v = r.normal();
    sum += v;
  }
  const double mean = sum / N;
  double ss = 0.0, s4 = 0.0;
  for (double v : x) {
    ss += (v - mean) * (v - mean);
    s4 += std::pow(v - mean, 4);
  }
  const double var = ss / (N - 1);
  // 5-sigma bounds (two-sided false-failure probability 5.7e-7 each):
  //   mean:     sd = 1/sqrt(N)        = 2.24e-3  -> bound 1.12e-2
  //   variance: sd = sqrt(2/(N-1))    = 3.16e-3  -> bound 1.58e-2
  //   4th central moment (3 for a normal): sd = sqrt(96/N) = 2.19e-2 -> bound 0.11
  BOOST_TEST(std::abs(mean) <= 5.0 / std::sqrt(double(N)));
  BOOST_TEST(std::abs(var - 1.0) <= 5.0 * std::sqrt(2.0 / (N - 1)));
  BOOST_TEST(std::abs(s4 / N - 3.0) <= 5.0 * std::sqrt(96.0 / N));

  // Empirical CDF at a few points: binomial sd sqrt(p(1-p)/N) <= 1.12e-3; 5-sigma each.
  std::sort(x.begin(), x.end());
  for (double z : {-2.5, -1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.5}) {
    const double p = normal_cdf(z);
    const double emp = double(std::lower_bound(x.begin(), x.end(), z) - x.begin()) / N;
    BOOST_TEST(std::abs(emp - p) <= 5.0 * std::sqrt(p * (1 - p) / N), "z=" << z);
  }
  // Full Kolmogorov-Smirnov statistic: P(sqrt(N) D > 1.95) = 1e-3 (asymptotic
  // Kolmogorov distribution), so the bound 1.95/sqrt(N) = 4.4e-3 fails by chance 0.1 %.
  double D = 0.0;
  for (int i = 0; i < N; ++i) {
    const double F = normal_cdf(x[i]);
    D = std::max({D, std::abs(F - double(i) / N), std::abs(F - double(i + 1) / N)});
  }
  BOOST_TEST_MESSAGE("normal(): mean " << mean << ", var " << var << ", KS D " << D);
  BOOST_TEST(D <= 1.95 / std::sqrt(double(N)));
}

BOOST_AUTO_TEST_CASE(normal3_mean_and_sigma) {
  Rng a(3, 1, NoiseSource::kSensorErrors), b(3, 1, NoiseSource::kSensorErrors);
  const Eigen::Vector3d mean(1.0, -2.0, 0.5), sigma(0.1, 0.0, 3.0);
  const Eigen::Vector3d v = a.normal3(mean, sigma);
  for (int i = 0; i < 3; ++i) {
    const double n = b.normal();  // componentwise, in order
    BOOST_TEST(v(i) == mean(i) + sigma(i) * n);
  }
  BOOST_TEST(v(1) == -2.0);  // zero sigma gives the mean exactly
}

// fill_normals(n) is n calls of normal(), bit for bit.
BOOST_AUTO_TEST_CASE(fill_normals_is_repeated_normal_bit_for_bit) {
  // 200 000 draws: about 2000 go beyond their rectangle and about 100 into the tail.
  for (const std::size_t n : {0u, 1u, 2u, 7u, 1000u, 200000u}) {
    Rng a(31, 2, NoiseSource::kGyroNoise), b(31, 2, NoiseSource::kGyroNoise);
    std::vector<double> x(n);
    a.fill_normals(x.data(), n);
    std::size_t same = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double y = b.normal();
      same += std::memcmp(&x[i], &y, sizeof y) == 0;
    }
    BOOST_TEST(same == n, "n " << n);
    BOOST_TEST(a.normal() == b.normal());  // the streams go on together
  }
}

// normal() is the one-loop ziggurat on the stream's draws, bit for bit, tail included.
BOOST_AUTO_TEST_CASE(normal_is_the_reference_ziggurat_bit_for_bit) {
  Rng a(5, 9, NoiseSource::kGyroNoise), draws(5, 9, NoiseSource::kGyroNoise);
  std::size_t same = 0, tail = 0;
  constexpr std::size_t n = 200000;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = a.normal();
    const double y = reference_ziggurat([&draws] { return draws.next_u64(); });
    same += std::memcmp(&x, &y, sizeof x) == 0;
    tail += std::fabs(y) > rng_detail::ZigguratTables::kR;
  }
  BOOST_TEST(same == n);
  BOOST_TEST(tail > 10u);                        // the tail branch was taken (expected about 50)
  BOOST_TEST(a.next_u64() == draws.next_u64());  // the same draws consumed
}

// The ziggurat's layers (closed form): every layer has the area v, the base strip
// r f(r) + the tail's integral sqrt(pi/2) erfc(r/sqrt 2) too, and the top layer closes on
// x = 0 (x_255 (1 - f(x_255)) = v), which fixes r for 256 layers.
BOOST_AUTO_TEST_CASE(ziggurat_layers_have_equal_areas) {
  const auto& z = rng_detail::ziggurat_tables();
  const double r = rng_detail::ZigguratTables::kR, v = rng_detail::ZigguratTables::kV;
  const auto f = [](double x) { return std::exp(-0.5 * x * x); };
  BOOST_TEST(z.x[1] == r);
  BOOST_TEST(z.x[256] == 0.0);
  BOOST_TEST(std::abs(r * f(r) + std::sqrt(std::acos(-1.0) / 2.0) * std::erfc(r / std::sqrt(2.0)) -
                      v) <= 1e-10 * v);
  BOOST_TEST(std::abs(z.x[0] * z.f[1] - v) <= 1e-15 * v);
  for (int i = 1; i < 255; ++i) {
    BOOST_TEST(z.x[i + 1] < z.x[i]);
    BOOST_TEST(std::abs(z.x[i] * (z.f[i + 1] - z.f[i]) - v) <= 1e-9 * v, "layer " << i);
  }
  BOOST_TEST(std::abs(z.x[255] * (1.0 - z.f[255]) - v) <= 1e-9 * v);
}

// The ziggurat's rare paths carry their share: the tail beyond r (P = erfc(r/sqrt 2) =
// 2.58e-4), the far tail beyond 4.5, and 256 equiprobable bins (the wedges of every layer)
// by chi-square. 4e6 draws; bounds at 5 binomial sigma, chi-square at p = 1e-6.
BOOST_AUTO_TEST_CASE(ziggurat_tails_and_wedges) {
  Rng rng(20261224, 0, NoiseSource::kGyroNoise);
  const int N = 4000000;
  const double r = rng_detail::ZigguratTables::kR;
  const int bins = 256;
  std::vector<double> edges(bins - 1);  // Phi^-1(j / bins) by bisection on erfc
  const auto cdf = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  for (int j = 1; j < bins; ++j) {
    double lo = -10.0, hi = 10.0;
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      (cdf(mid) < double(j) / bins ? lo : hi) = mid;
    }
    edges[j - 1] = 0.5 * (lo + hi);
  }
  std::vector<long> count(bins, 0);
  long beyond_r = 0, beyond_45 = 0, negative_tail = 0;
  for (int i = 0; i < N; ++i) {
    const double x = rng.normal();
    ++count[std::upper_bound(edges.begin(), edges.end(), x) - edges.begin()];
    if (std::abs(x) > r) ++beyond_r;
    if (x < -r) ++negative_tail;
    if (std::abs(x) > 4.5) ++beyond_45;
  }
  const auto within = [N](long k, double p) {
    return std::abs(k - N * p) <= 5.0 * std::sqrt(N * p * (1 - p));
  };
  const double p_r = std::erfc(r / std::sqrt(2.0)), p_45 = std::erfc(4.5 / std::sqrt(2.0));
  BOOST_TEST(within(beyond_r, p_r), beyond_r << " beyond r, expected " << N * p_r);
  BOOST_TEST(within(negative_tail, p_r / 2), negative_tail << " below -r");
  BOOST_TEST(within(beyond_45, p_45), beyond_45 << " beyond 4.5, expected " << N * p_45);
  double chi2 = 0.0;
  const double e = double(N) / bins;
  for (long k : count) chi2 += (k - e) * (k - e) / e;
  const double dof = bins - 1, zq = 4.753;  // p = 1e-6, Wilson-Hilferty
  const double crit = dof * std::pow(1.0 - 2.0 / (9 * dof) + zq * std::sqrt(2.0 / (9 * dof)), 3);
  BOOST_TEST_MESSAGE("ziggurat: " << beyond_r << " beyond r (" << N * p_r << " expected), "
                                  << beyond_45 << " beyond 4.5 (" << N * p_45 << "), chi2 " << chi2
                                  << " of " << dof << " dof");
  BOOST_TEST(chi2 <= crit);
}

// Counter-based normals: index k's values depend on (seed, run, source, k) alone, in any
// order of drawing; different triples or indices give different values; over the indices
// they are standard normal and uncorrelated from one index to the next.
BOOST_AUTO_TEST_CASE(counter_normals_are_per_index_and_normal) {
  const CounterNormals a(7, 3, NoiseSource::kAccelNoise), b(7, 3, NoiseSource::kAccelNoise);
  double x[3], y[3];
  a.draw(5, x, 3);
  b.draw(9, y, 3);  // another index first: no effect on index 5
  b.draw(5, y, 3);
  for (int i = 0; i < 3; ++i) BOOST_TEST(std::memcmp(&x[i], &y[i], sizeof x[i]) == 0);
  for (const CounterNormals& o : {CounterNormals(7, 4, NoiseSource::kAccelNoise),
                                  CounterNormals(8, 3, NoiseSource::kAccelNoise),
                                  CounterNormals(7, 3, NoiseSource::kGyroNoise)}) {
    o.draw(5, y, 3);
    for (int i = 0; i < 3; ++i) BOOST_TEST(x[i] != y[i]);
  }
  a.draw(6, y, 3);
  for (int i = 0; i < 3; ++i) BOOST_TEST(x[i] != y[i]);
  // Over 2e5 indices, 3 values each: moments, KS and the lag-one correlation between the
  // indices' first values (sd 1/sqrt(N)), at 5 sigma / the 0.1 % KS bound.
  const int N = 200000;
  std::vector<double> v(3 * static_cast<std::size_t>(N));
  for (int k = 0; k < N; ++k) a.draw(static_cast<std::uint64_t>(k + 1), &v[3 * k], 3);
  double sum = 0.0, ss = 0.0, lag = 0.0, within_index = 0.0;
  for (double t : v) sum += t;
  const double mean = sum / v.size();
  for (double t : v) ss += (t - mean) * (t - mean);
  for (int k = 0; k + 1 < N; ++k) lag += v[3 * k] * v[3 * (k + 1)];
  for (int k = 0; k < N; ++k) within_index += v[3 * k] * v[3 * k + 1];
  const double var = ss / (v.size() - 1);
  BOOST_TEST(std::abs(mean) <= 5.0 / std::sqrt(double(v.size())));
  BOOST_TEST(std::abs(var - 1.0) <= 5.0 * std::sqrt(2.0 / (v.size() - 1)));
  BOOST_TEST(std::abs(lag / (N - 1)) <= 5.0 / std::sqrt(double(N - 1)));
  BOOST_TEST(std::abs(within_index / N) <= 5.0 / std::sqrt(double(N)));
  std::sort(v.begin(), v.end());
  double D = 0.0;
  const double n = double(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double F = normal_cdf(v[i]);
    D = std::max({D, std::abs(F - double(i) / n), std::abs(F - double(i + 1) / n)});
  }
  BOOST_TEST_MESSAGE("counter normals: mean " << mean << ", var " << var << ", KS D " << D);
  BOOST_TEST(D <= 1.95 / std::sqrt(n));
}
