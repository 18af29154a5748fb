#include "stats.hpp"

#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <cstring>

namespace platalign {

double percentile_sorted(const std::vector<double>& s, double p) {
  if (s.empty()) return std::nan("");
  const double h = (static_cast<double>(s.size()) - 1.0) * p;
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, s.size() - 1);
  // Equal neighbours (two infinities among them) are the percentile; no inf - inf. On an
  // order statistic itself, it is the percentile: no 0 * inf beside an infinity.
  if (s[hi] == s[lo] || h == static_cast<double>(lo)) return s[lo];
  return s[lo] + (h - static_cast<double>(lo)) * (s[hi] - s[lo]);
}

void sigma_ci95(int n, double* lo, double* hi) {
  if (n < 2) {
    *lo = std::nan("");
    *hi = std::nan("");
    return;
  }
  // The factors depend on n only, and a report asks for the same few n thousands of times
  // (every cell of every epoch): a small direct-mapped cache per thread. Plain arrays, so
  // trivially destructible: no TLS destructor to register (which allocates, and aborts the
  // process when memory is exhausted).
  struct Cache {
    int n[64];
    double lo[64], hi[64];
  };
  thread_local Cache cache{};  // n = 0: empty (n >= 2 here)
  const int slot = n % 64;
  if (cache.n[slot] == n) {
    *lo = cache.lo[slot];
    *hi = cache.hi[slot];
    return;
  }
  // (n-1) s^2 / sigma^2 ~ chi2(n-1)  =>  sigma in [s sqrt((n-1)/q_hi), s sqrt((n-1)/q_lo)].
  const boost::math::chi_squared chi(n - 1);
  const double q_lo = boost::math::quantile(chi, 0.025);
  const double q_hi = boost::math::quantile(chi, 0.975);
  *lo = std::sqrt((n - 1) / q_hi);
  *hi = std::sqrt((n - 1) / q_lo);
  cache.n[slot] = n;
  cache.lo[slot] = *lo;
  cache.hi[slot] = *hi;
}

void chi2_mean_band95(int dof, int n, double* lo, double* hi) {
  // Sum of n independent chi2(dof) is chi2(n dof).
  const boost::math::chi_squared chi(static_cast<double>(dof) * n);
  *lo = boost::math::quantile(chi, 0.025) / n;
  *hi = boost::math::quantile(chi, 0.975) / n;
}

namespace {
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
}  // namespace

bool same_bits(const Summary& a, const Summary& b) {
  return a.n == b.n && same(a.mean, b.mean) && same(a.std, b.std) &&
         same(a.three_sigma, b.three_sigma) && same(a.three_sigma_ci_lo, b.three_sigma_ci_lo) &&
         same(a.three_sigma_ci_hi, b.three_sigma_ci_hi) && same(a.max_abs, b.max_abs) &&
         same(a.rms, b.rms) && same(a.p50_abs, b.p50_abs) && same(a.p95_abs, b.p95_abs) &&
         same(a.p99_abs, b.p99_abs);
}

bool same_bits(const std::vector<Summary>& a, const std::vector<Summary>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!same_bits(a[i], b[i])) return false;
  return true;
}

Summary summarize(const std::vector<double>& x) {
  Summary s;
  std::vector<double> v;
  v.reserve(x.size());
  for (double e : x)
    if (!std::isnan(e)) v.push_back(e);
  s.n = static_cast<int>(v.size());
  if (v.empty()) {
    s.mean = s.std = s.three_sigma = s.max_abs = s.p50_abs = s.p95_abs = s.p99_abs = std::nan("");
    s.three_sigma_ci_lo = s.three_sigma_ci_hi = s.rms = std::nan("");
    return s;
  }
  // Two-pass mean and variance, summed in index order.
  double sum = 0.0;
  for (double e : v) sum += e;
  s.mean = sum / s.n;
  double ss = 0.0;
  for (double e : v) ss += (e - s.mean) * (e - s.mean);
  // One sample has no sample standard deviation (n - 1 = 0): undefined (null in a report).
  s.std = s.n > 1 ? std::sqrt(ss / (s.n - 1)) : std::nan("");
  double sq = 0.0;
  for (double e : v) sq += e * e;
  s.rms = std::sqrt(sq / s.n);
  s.three_sigma = 3.0 * s.std;
  double lo, hi;
  sigma_ci95(s.n, &lo, &hi);
  s.three_sigma_ci_lo = s.three_sigma * lo;
  s.three_sigma_ci_hi = s.three_sigma * hi;
  std::vector<double> a(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) a[i] = std::abs(v[i]);
  std::sort(a.begin(), a.end());
  s.max_abs = a.back();
  s.p50_abs = percentile_sorted(a, 0.50);
  s.p95_abs = percentile_sorted(a, 0.95);
  s.p99_abs = percentile_sorted(a, 0.99);
  return s;
}

}  // namespace platalign
