#pragma once
/// \file rng.hpp
/// Reproducible randomness (one documented scheme, README "Randomness").
///
/// Engine: xoshiro256** (Blackman & Vigna 2018), seeded by SplitMix64.
/// Stream of a run: state = SplitMix64 expansion of
///   mix(case seed, run index, noise source)
/// so each (seed, run, source) triple has its own independent stream, whatever thread
/// or order the run is computed in. Normals: the ziggurat of Marsaglia & Tsang (2000) with
/// 256 layers on 64-bit draws (own code; std::normal_distribution differs between
/// standard libraries). Per-sample noise (the accelerometer's) comes from CounterNormals:
/// index k's values depend on (seed, run, source, k) only, so a sample's noise is the same
/// whichever other samples are formed.
#include <Eigen/Dense>
#include <array>
#include <cstdint>

namespace platalign {

/// The noise sources of one run; each gets its own stream.
enum class NoiseSource : std::uint64_t {
  kInitialAttitude = 1,  ///< level/azimuth dispersion
  kSensorErrors = 2,     ///< per-run draws of bias, scale, misalignment ...
  kGyroNoise = 3,        ///< white rate noise held per torque period
  kAccelNoise = 4,       ///< accelerometer noise per sample
};

/// SplitMix64 step (Steele, Lea, Flood 2014); also the seed mixer.
std::uint64_t splitmix64(std::uint64_t& state);

namespace rng_detail {
/// The ziggurat's 256 layers: x[0] = v / f(r) (the base strip's width, tail included),
/// x[1] = r, x[i + 1] = f^-1(v / x[i] + f(x[i])), x[256] = 0, and f[i] = f(x[i]) with
/// f(x) = exp(-x^2 / 2); every layer has the area v.
struct ZigguratTables {
  static constexpr double kR = 3.6541528853610088;  ///< the base strip's edge
  static constexpr double kV = 0.00492867323399;    ///< each layer's area
  std::array<double, 257> x{}, f{};
};
const ZigguratTables& ziggurat_tables();
}  // namespace rng_detail

class Rng {
 public:
  /// Stream for (seed, run index, source).
  Rng(std::uint64_t seed, std::uint64_t run_index, NoiseSource source);
  /// Raw engine seeded directly (state from SplitMix64 of `seed`).
  explicit Rng(std::uint64_t seed);

  std::uint64_t next_u64();
  /// Uniform in [0, 1) with 53 random bits.
  double uniform();
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal (ziggurat).
  double normal();
  /// n standard normals into out[0..n): n calls of normal().
  void fill_normals(double* out, std::size_t n);
  /// Componentwise mean + sigma .* N(0, 1).
  Eigen::Vector3d normal3(const Eigen::Vector3d& mean, const Eigen::Vector3d& sigma);

 private:
  std::array<std::uint64_t, 4> s_{};
};

/// Counter-based normals: the values of index k come from a SplitMix64 sequence started at
/// mix(key, k), key = mix(seed, run, source), by the same ziggurat. Drawing index k needs no
/// other index, and gives the same values whichever others are drawn.
class CounterNormals {
 public:
  CounterNormals(std::uint64_t seed, std::uint64_t run_index, NoiseSource source);
  /// n standard normals of index k into out[0..n).
  void draw(std::uint64_t k, double* out, int n) const;

 private:
  std::uint64_t key_;
};

}  // namespace platalign
