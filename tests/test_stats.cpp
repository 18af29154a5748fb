#define BOOST_TEST_MODULE stats
#include <boost/test/unit_test.hpp>
#include <cmath>

#include "rng.hpp"
#include "stats.hpp"

using namespace platalign;

BOOST_AUTO_TEST_CASE(moments_and_percentiles_closed_form) {
  // 1..101: mean 51, sample variance n(n+1)/12 = 101*102/12 = 858.5.
  std::vector<double> x;
  for (int i = 1; i <= 101; ++i) x.push_back(i % 2 ? i : -i);  // signs must not matter for |x|
  std::vector<double> y;
  for (int i = 1; i <= 101; ++i) y.push_back(i);
  const Summary s = summarize(y);
  BOOST_TEST(s.n == 101);
  BOOST_TEST(s.mean == 51.0, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(s.std == std::sqrt(858.5), boost::test_tools::tolerance(1e-14));
  BOOST_TEST(s.three_sigma == 3.0 * std::sqrt(858.5), boost::test_tools::tolerance(1e-14));
  // Type-7 percentiles of 1..101: p -> 1 + 100 p.
  BOOST_TEST(s.p50_abs == 51.0, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(s.p95_abs == 96.0, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(s.p99_abs == 100.0, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(s.max_abs == 101.0);
  const Summary sx = summarize(x);
  BOOST_TEST(sx.max_abs == 101.0);
  BOOST_TEST(sx.p50_abs == 51.0, boost::test_tools::tolerance(1e-15));
}

BOOST_AUTO_TEST_CASE(nan_values_are_ignored) {
  const Summary s = summarize({1.0, std::nan(""), 3.0});
  BOOST_TEST(s.n == 2);
  BOOST_TEST(s.mean == 2.0);
  BOOST_TEST(std::isnan(summarize({std::nan("")}).mean));
}

BOOST_AUTO_TEST_CASE(sigma_interval_against_tabulated_chi_square) {
  // n = 11 (10 dof): chi2_0.025 = 3.246973, chi2_0.975 = 20.483177 (standard tables).
  double lo, hi;
  sigma_ci95(11, &lo, &hi);
  BOOST_TEST(lo == std::sqrt(10.0 / 20.483177), boost::test_tools::tolerance(1e-6));
  BOOST_TEST(hi == std::sqrt(10.0 / 3.246973), boost::test_tools::tolerance(1e-6));
  // Large n: Wilson-Hilferty chi2_p(k) ~ k (1 - 2/(9k) + z sqrt(2/(9k)))^3, accurate to
  // ~1e-5 relative at k = 999.
  sigma_ci95(1000, &lo, &hi);
  const double k = 999.0;
  auto wh = [&](double z) {
    return k * std::pow(1.0 - 2.0 / (9 * k) + z * std::sqrt(2.0 / (9 * k)), 3);
  };
  BOOST_TEST(lo == std::sqrt(k / wh(1.959964)), boost::test_tools::tolerance(1e-5));
  BOOST_TEST(hi == std::sqrt(k / wh(-1.959964)), boost::test_tools::tolerance(1e-5));
}

BOOST_AUTO_TEST_CASE(interval_covers_the_true_sigma_95_percent) {
  // Coverage of the 95 % interval over 2000 experiments of n = 30 normals: the count of
  // misses is Binomial(2000, 0.05): mean 100, sd 9.7 -> accept 60..140 (4 sd).
  Rng rng(2024);
  int misses = 0;
  for (int e = 0; e < 2000; ++e) {
    std::vector<double> x(30);
    for (auto& v : x) v = 2.0 * rng.normal();
    const Summary s = summarize(x);
    if (!(s.three_sigma_ci_lo <= 6.0 && 6.0 <= s.three_sigma_ci_hi)) ++misses;
  }
  BOOST_TEST_MESSAGE("misses " << misses << " of 2000 (expected 100)");
  BOOST_TEST(misses > 60);
  BOOST_TEST(misses < 140);
}

BOOST_AUTO_TEST_CASE(nees_band) {
  // Mean of n chi2(9): 9 +- 1.96 sqrt(18/n) for large n.
  double lo, hi;
  chi2_mean_band95(9, 1000, &lo, &hi);
  BOOST_TEST(std::abs(lo - (9 - 1.96 * std::sqrt(18.0 / 1000))) < 0.01);
  BOOST_TEST(std::abs(hi - (9 + 1.96 * std::sqrt(18.0 / 1000))) < 0.01);
}
