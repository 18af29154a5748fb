#pragma once
/// \file predictions.hpp
/// Analytic static-base limits of the coarse alignment, printed beside the Monte Carlo
/// (docs/conventions.md, "Static-base limits"; README "Findings"). 3-sigma values, rad.
#include "case.hpp"

namespace platalign {

struct CoarsePredictions {
  /// Level: horizontal accelerometer bias / g.
  double level_bias_floor_rad = 0.0;
  /// Azimuth of a still platform: east drift / (Omega_ie cos L).
  double azimuth_drift_floor_rad = 0.0;
  /// Two-epoch solvers (paper, TRIAD): the samples' noise across the arc between the
  /// epochs, 3 sqrt(2) sigma_a / (g Omega_ie cos L dt).
  double azimuth_two_epoch_noise_rad = 0.0;
  /// The drift floor and the two-epoch noise in quadrature.
  double azimuth_two_epoch_rad = 0.0;
  /// The optimal fit: the samples' noise across the arc, least squares over the used
  /// samples, 3 sigma_a / (g Omega_ie cos L sqrt(sum (t_k - t_mean)^2)).
  double azimuth_optimal_noise_rad = 0.0;
  /// The drift floor and the optimal fit's noise in quadrature.
  double azimuth_optimal_rad = 0.0;
  /// Level noise of the solver: 3 sigma_a / (g sqrt(n)), n the samples it uses (2 or K).
  double level_noise_rad = 0.0;
  /// The chosen solver's level and azimuth 1-sigma: bias floor and level noise in
  /// quadrature; the two-epoch or optimal azimuth. The attitude P0 of "from_sensors".
  double level_sigma_rad = 0.0;
  double azimuth_sigma_rad = 0.0;
};

/// The predictions for a case's sensors, site and coarse window.
CoarsePredictions predict_coarse(const Case& c);

/// The text printed beside them in the report.
extern const char* const kCoarsePredictionsExplanation;

}  // namespace platalign
