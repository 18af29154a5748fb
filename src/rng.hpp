#pragma once
/// \file rng.hpp
/// Reproducible randomness (one documented scheme, README "Randomness").
///
/// Engine: xoshiro256** (Blackman & Vigna 2018), seeded by SplitMix64.
/// Stream of a run: state = SplitMix64 expansion of
///   mix(case seed, run index, noise source)
/// so each (seed, run, source) triple has its own independent stream, whatever thread
/// or order the run is computed in. Normals: Marsaglia polar method on 53-bit uniforms
/// (own code; std::normal_distribution differs between standard libraries).
#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <vector>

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
  /// Standard normal.
  double normal();
  /// n standard normals into out[0..n): bit for bit n calls of normal(), in two passes
  /// (the pairs accepted without a branch, then their logarithms) so that the rejection
  /// test does not stall the pipeline.
  void fill_normals(double* out, std::size_t n);
  /// n normals of which only those with `wanted[i]` are formed into out[i] (the others
  /// are not written): bit for bit n calls of normal() where wanted and skip_normal()
  /// where not, the stream after it included; the pairs' uniforms are drawn in one
  /// branch-free pass and a logarithm is taken only for a pair with a wanted value.
  void fill_normals(double* out, std::size_t n, const unsigned char* wanted);
  /// Advance the stream past one normal without computing it: the values that follow
  /// are bit for bit those after a call of normal() (the polar method's pair is drawn;
  /// its logarithm is taken only if the pair's second value is read).
  void skip_normal();
  /// Componentwise mean + sigma .* N(0, 1).
  Eigen::Vector3d normal3(const Eigen::Vector3d& mean, const Eigen::Vector3d& sigma);

 private:
  std::array<std::uint64_t, 4> s_{};
  bool has_spare_ = false;
  bool spare_pending_ = false;  ///< spare_ not formed yet: it is v sqrt(-2 ln s / s)
  double spare_ = 0.0;
  double spare_v_ = 0.0, spare_s_ = 0.0;
  /// The polar method's acceptance of a pair with s = u^2 + v^2.
  static bool accept(double s) { return s < 1.0 && s != 0.0; }
  /// One accepted pair of the polar method.
  void draw_pair(double& u, double& v, double& s);
  /// `pairs` accepted pairs (u, v, s) into uvs[3a..3a+3), in draw_pair()'s order.
  void draw_pairs(std::vector<double>& uvs, std::size_t pairs);
};

}  // namespace platalign
