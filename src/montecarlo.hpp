#pragma once
/// \file montecarlo.hpp
/// Monte Carlo engine. Run r draws everything from the streams of (seed, r) (rng.hpp),
/// writes its results into slot r, and the statistics are computed afterwards in run
/// order: bit-identical for any thread count and any run order.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "alignment.hpp"

namespace platalign {

struct McOptions {
  int runs = 1000;
  int threads = 0;          ///< 0: all hardware threads
  std::uint64_t seed = 1;
  bool progress = false;    ///< progress bar on stderr
  int keep_run = 0;         ///< the run kept in full (Figs 3-8 of the report)
};

/// Per-run results, kept compactly (per-epoch series in float: 7 significant digits
/// are ample for envelopes and keep 1000 runs x 470 epochs x 19 series near 36 MB).
struct McData {
  int runs = 0;
  int fine_epochs = 0;
  int coarse_epochs = 0;
  std::vector<double> fine_t_s;    ///< [E]
  std::vector<double> coarse_t_s;  ///< [J]
  std::vector<std::uint8_t> ok;    ///< [runs]
  std::vector<std::string> failure;  ///< [runs], empty when ok
  // End-of-phase values, SI, [runs].
  std::vector<Vec3> coarse_abg, fine_abg, fine_abg_sigma, drift_error, bias_error;
  std::vector<Vec3> drift_sigma, bias_sigma;
  std::vector<double> fine_nees;
  std::array<std::vector<Vec3>, 3> coarse_abg_by_solver;  ///< [paper, triad, optimal][run]
  // Per-epoch series: [run][epoch][component] flattened.
  enum Series { kAbg = 0, kAbgSigma = 3, kDriftErr = 6, kBiasErr = 9, kDriftSigma = 12,
                kBiasSigma = 15, kNees = 18, kSeriesWidth = 19 };
  std::vector<float> fine_series;    ///< runs * E * kSeriesWidth
  std::vector<float> coarse_series;  ///< runs * J * 3 (alpha, beta, gamma)
  CvodeStats cvode;                  ///< summed over all runs
  RunResult kept;                    ///< the run `keep_run` in full
  double wall_s = 0.0;
  int threads = 1;

  float fine(int run, int epoch, int k) const {
    return fine_series[(static_cast<std::size_t>(run) * fine_epochs + epoch) * kSeriesWidth + k];
  }
  float coarse(int run, int epoch, int k) const {
    return coarse_series[(static_cast<std::size_t>(run) * coarse_epochs + epoch) * 3 + k];
  }
  int failed() const;
};

McData run_monte_carlo(const Case& c, const McOptions& opt);

}  // namespace platalign
