#include "rng.hpp"

#include <cmath>
#include <vector>

namespace platalign {

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

namespace {
std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
}  // namespace

Rng::Rng(std::uint64_t seed) {
  std::uint64_t sm = seed;
  for (auto& w : s_) w = splitmix64(sm);
}

Rng::Rng(std::uint64_t seed, std::uint64_t run_index, NoiseSource source) {
  // Mix the triple through SplitMix64 so neighbouring indices give unrelated states.
  std::uint64_t sm = seed;
  std::uint64_t h = splitmix64(sm);
  sm = h ^ (run_index * 0xD1B54A32D192ED03ULL);
  h = splitmix64(sm);
  sm = h ^ (static_cast<std::uint64_t>(source) * 0x8CB92BA72F3D8DD7ULL);
  h = splitmix64(sm);
  sm = h;
  for (auto& w : s_) w = splitmix64(sm);
}

std::uint64_t Rng::next_u64() {
  // xoshiro256** 1.0
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double Rng::uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

void Rng::draw_pair(double& u, double& v, double& s) {
  do {
    u = 2.0 * uniform() - 1.0;
    v = 2.0 * uniform() - 1.0;
    s = u * u + v * v;
  } while (!accept(s));
}

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    if (spare_pending_) {
      spare_pending_ = false;
      return spare_v_ * std::sqrt(-2.0 * std::log(spare_s_) / spare_s_);
    }
    return spare_;
  }
  double u, v, s;
  draw_pair(u, v, s);
  const double m = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * m;
  has_spare_ = true;
  return u * m;
}

void Rng::draw_pairs(std::vector<double>& uvs, std::size_t pairs) {
  // Written unconditionally and kept by advancing the count only on acceptance: no branch
  // on the rejection test, which would stall the pipeline once in five pairs.
  uvs.resize(3 * (pairs + 1));
  std::size_t accepted = 0;
  while (accepted < pairs) {
    const double u = 2.0 * uniform() - 1.0;
    const double v = 2.0 * uniform() - 1.0;
    const double s = u * u + v * v;
    double* p = &uvs[3 * accepted];
    p[0] = u;
    p[1] = v;
    p[2] = s;
    accepted += static_cast<std::size_t>(accept(s));
  }
}

void Rng::fill_normals(double* out, std::size_t n) {
  std::size_t i = 0;
  if (n > 0 && has_spare_) out[i++] = normal();
  const std::size_t pairs = (n - i + 1) / 2;
  // Pass 1: the accepted pairs, the uniforms in exactly normal()'s order.
  thread_local std::vector<double> uvs;
  draw_pairs(uvs, pairs);
  // Pass 2: the values, as normal() forms them.
  for (std::size_t a = 0; a < pairs; ++a) {
    const double* p = &uvs[3 * a];
    const double m = std::sqrt(-2.0 * std::log(p[2]) / p[2]);
    out[i++] = p[0] * m;
    if (i < n) {
      out[i++] = p[1] * m;
    } else {  // n odd: the pair's second value is the spare, as after normal()
      spare_ = p[1] * m;
      spare_pending_ = false;
      has_spare_ = true;
    }
  }
}

void Rng::fill_normals(double* out, std::size_t n, const unsigned char* wanted) {
  std::size_t i = 0;
  if (n > 0 && has_spare_) {
    if (wanted[0])
      out[0] = normal();
    else
      skip_normal();
    i = 1;
  }
  const std::size_t pairs = (n - i + 1) / 2;
  thread_local std::vector<double> uvs;
  draw_pairs(uvs, pairs);
  for (std::size_t a = 0; a < pairs; ++a, i += 2) {
    const double* p = &uvs[3 * a];
    const bool second = i + 1 < n;  // else the pair's second value is the spare
    if (wanted[i] || (second && wanted[i + 1])) {
      const double m = std::sqrt(-2.0 * std::log(p[2]) / p[2]);  // as normal() forms it
      if (wanted[i]) out[i] = p[0] * m;
      if (second && wanted[i + 1]) out[i + 1] = p[1] * m;
    }
    if (!second) {  // as after skip_normal(): the spare formed when it is read, same bits
      spare_v_ = p[1];
      spare_s_ = p[2];
      spare_pending_ = true;
      has_spare_ = true;
    }
  }
}

void Rng::skip_normal() {
  if (has_spare_) {
    has_spare_ = spare_pending_ = false;
    return;
  }
  double u, v, s;
  draw_pair(u, v, s);
  spare_v_ = v;
  spare_s_ = s;
  spare_pending_ = true;
  has_spare_ = true;
}

Eigen::Vector3d Rng::normal3(const Eigen::Vector3d& mean, const Eigen::Vector3d& sigma) {
  Eigen::Vector3d x;
  for (int i = 0; i < 3; ++i) x(i) = mean(i) + sigma(i) * normal();
  return x;
}

}  // namespace platalign
