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
  // Normals are reproducible too (the spare must not leak between instances).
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

// skip_normal() advances the stream exactly as normal() does: any pattern of skipped and
// drawn values gives, at the drawn positions, the bits of the all-drawn stream (both
// halves of the polar method's pair, so both the lazy and the formed spare are covered).
BOOST_AUTO_TEST_CASE(skip_normal_keeps_the_stream_bit_for_bit) {
  Rng all(9, 4, NoiseSource::kAccelNoise);
  std::vector<double> ref(3000);
  for (double& x : ref) x = all.normal();
  Rng pick(9, 4, NoiseSource::kAccelNoise);
  Rng pattern(123);  // which positions to skip: irregular, about half
  int skipped = 0, same = 0, drawn = 0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    if (pattern.uniform() < 0.5) {
      pick.skip_normal();
      ++skipped;
    } else {
      ++drawn;
      const double x = pick.normal();
      same += std::memcmp(&x, &ref[i], sizeof x) == 0;
    }
  }
  BOOST_TEST(skipped > 1000);
  BOOST_TEST(drawn > 1000);
  BOOST_TEST(same == drawn);
  // The test can fail: a stream that skips one value too many is off from there on.
  Rng off(9, 4, NoiseSource::kAccelNoise);
  off.skip_normal();
  off.skip_normal();
  BOOST_TEST(off.normal() != ref[1]);
}

// fill_normals(n, wanted) is normal() where wanted and skip_normal() where not, bit for
// bit, whatever the parity of n, of the stream's position (a pending spare before, one
// left after) and of the mask (all, none, irregular); unwanted slots are not written.
BOOST_AUTO_TEST_CASE(masked_fill_normals_is_normal_or_skip_bit_for_bit) {
  Rng pattern(77);
  for (const std::size_t before : {0u, 1u, 2u})
    for (const std::size_t n : {0u, 1u, 2u, 7u, 1000u})
      for (const int mask : {0, 1, 2}) {
        std::vector<unsigned char> wanted(n);
        for (auto& w : wanted)
          w = mask == 0 ? 1 : mask == 1 ? 0 : static_cast<unsigned char>(pattern.uniform() < 0.3);
        Rng a(31, 2, NoiseSource::kAccelNoise), b(31, 2, NoiseSource::kAccelNoise);
        for (std::size_t i = 0; i < before; ++i) {
          a.normal();
          b.normal();
        }
        const double sentinel = -12345.0;
        std::vector<double> x(n, sentinel);
        a.fill_normals(x.data(), n, wanted.data());
        std::size_t same = 0;
        for (std::size_t i = 0; i < n; ++i) {
          if (wanted[i]) {
            const double y = b.normal();
            same += std::memcmp(&x[i], &y, sizeof y) == 0;
          } else {
            b.skip_normal();
            same += x[i] == sentinel;
          }
        }
        BOOST_TEST(same == n, "before " << before << ", n " << n << ", mask " << mask);
        BOOST_TEST(a.normal() == b.normal());  // the streams go on together
        BOOST_TEST(a.normal() == b.normal());
      }
}

// fill_normals(n) is n calls of normal(), bit for bit, whatever the parity of n and of
// the stream's position (a pending spare before, one left after).
BOOST_AUTO_TEST_CASE(fill_normals_is_repeated_normal_bit_for_bit) {
  for (const std::size_t before : {0u, 1u, 2u})
    for (const std::size_t n : {0u, 1u, 2u, 7u, 1000u}) {
      Rng a(31, 2, NoiseSource::kGyroNoise), b(31, 2, NoiseSource::kGyroNoise);
      for (std::size_t i = 0; i < before; ++i) {
        a.normal();
        b.normal();
      }
      std::vector<double> x(n);
      a.fill_normals(x.data(), n);
      std::size_t same = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const double y = b.normal();
        same += std::memcmp(&x[i], &y, sizeof y) == 0;
      }
      BOOST_TEST(same == n, "before " << before << ", n " << n);
      // The streams go on together: the spare and the engine state are the same.
      BOOST_TEST(a.normal() == b.normal());
      BOOST_TEST(a.normal() == b.normal());
    }
}
