#pragma once
/// \file stats.hpp
/// Monte Carlo statistics: sample moments, 3-sigma with its chi-square confidence
/// interval, percentiles of |x|, NEES band. Inputs are in run-index order, so results
/// are bit-identical whatever the thread count.
#include <vector>

namespace platalign {

struct Summary {
  int n = 0;
  double mean = 0.0;
  double std = 0.0;                ///< sample standard deviation (n - 1)
  double three_sigma = 0.0;        ///< 3 * std (the paper's "standard deviation (3 sigma)")
  double three_sigma_ci_lo = 0.0;  ///< 95 % interval on 3 sigma (chi-square, n - 1 dof)
  double three_sigma_ci_hi = 0.0;
  double max_abs = 0.0;
  double rms = 0.0;                                    ///< root mean square sqrt(sum x^2 / n)
  double p50_abs = 0.0, p95_abs = 0.0, p99_abs = 0.0;  ///< percentiles of |x|
};

/// Every field of a and b the same bit for bit (NaN equal to the same NaN).
bool same_bits(const Summary& a, const Summary& b);
bool same_bits(const std::vector<Summary>& a, const std::vector<Summary>& b);

/// Summary of a sample (NaNs ignored). Percentiles: linear interpolation between
/// order statistics (type 7 of Hyndman & Fan).
Summary summarize(const std::vector<double>& x);

/// 95 % interval factors on sigma from n samples: [lo, hi] multiply the sample std.
void sigma_ci95(int n, double* lo, double* hi);

/// 95 % band of the average of n independent chi-square(dof) variables divided by n.
void chi2_mean_band95(int dof, int n, double* lo, double* hi);

/// Percentile p in [0, 1] of a sorted sample (type 7).
double percentile_sorted(const std::vector<double>& sorted, double p);

}  // namespace platalign
