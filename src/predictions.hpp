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
  /// The gyro's angle random walk N over the window: the platform's tilt is a random walk
  /// of variance N^2 t that the solver reads as a drift. Two-epoch: the mean rate between
  /// the epochs, 3 N / (Omega_ie cos L sqrt(t_b - t_a)).
  double azimuth_arw_two_epoch_rad = 0.0;
  /// The drift floor and the two-epoch noise in quadrature (the paper's budget).
  double azimuth_two_epoch_rad = 0.0;
  /// The optimal fit: the samples' noise across the arc, least squares over the used
  /// samples, 3 sigma_a / (g Omega_ie cos L sqrt(sum (t_k - t_mean)^2)).
  double azimuth_optimal_noise_rad = 0.0;
  /// The optimal fit: the least-squares slope of the random walk over the used samples,
  /// 3 N sqrt(sum_m dt_m (sum_{k>=m} w_k)^2) / (S Omega_ie cos L), w_k = t_k - t_mean,
  /// S = sum w_k^2 (6 N^2 / (5 L) in the continuous limit).
  double azimuth_arw_optimal_rad = 0.0;
  /// The drift floor and the optimal fit's noise in quadrature.
  double azimuth_optimal_rad = 0.0;
  /// Level noise of the solver: 3 sigma_a / (g sqrt(n)), n the samples it uses (2 or K),
  /// and the random walk's tilt at the window end against the window's mean tilt,
  /// 3 N sqrt(L / 3), in quadrature.
  double level_noise_rad = 0.0;
  /// The chosen solver's level and azimuth 1-sigma: bias floor and level noise in
  /// quadrature; the two-epoch or optimal azimuth with its random-walk term in
  /// quadrature. The attitude P0 of "from_sensors".
  double level_sigma_rad = 0.0;
  double azimuth_sigma_rad = 0.0;
};

/// The predictions for a case's sensors, site and coarse window.
CoarsePredictions predict_coarse(const Case& c);

/// The text printed beside them in the report.
extern const char* const kCoarsePredictionsExplanation;

}  // namespace platalign
