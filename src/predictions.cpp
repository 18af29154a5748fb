#include "predictions.hpp"

#include <cmath>

namespace platalign {

const char* const kCoarsePredictionsExplanation =
    "level = horizontal accelerometer bias / g; azimuth (still platform) = east drift / "
    "(Omega_ie cos L). With the inertial-frame TRIAD/optimal coarse solution the "
    "bias term nabla_E tan L / g of the textbook gyrocompass limit does not appear: "
    "an inertially fixed bias shifts both gravity samples alike (see README). Two-epoch "
    "solvers add the samples' noise across the arc: 3 sqrt(2) sigma_a / (g Omega_ie cos L dt), "
    "in quadrature with the drift term.";

CoarsePredictions predict_coarse(const Case& c) {
  const double g = c.gravity.magnitude(c.site);
  const auto& ab = c.accelerometer.bias;
  const auto& db = c.gyro.drift_bias;
  // Horizontal bias 1-sigma: with a uniform azimuth, any n-axis component of an
  // isotropic p-axis bias has the per-axis sigma (mean over axes if not isotropic).
  const double sb = ab.enabled ? ab.sigma.mean() : 0.0;
  const double sd = db.enabled ? db.sigma.mean() : 0.0;
  const double coslat = std::cos(c.site.latitude_rad);
  // Two-epoch solvers: the arc between the epochs, along E, has length g Omega cos L dt;
  // the noise across it (N) of the two samples turns the azimuth.
  const double T = c.timing.torque_period_s;
  const double ta = c.coarse.epoch_a_or_first(T);
  const double tb = c.coarse.epoch_b_or_last(c.timing.coarse_duration_s);
  const double sa = c.accelerometer.noise_enabled ? c.accelerometer.noise_sigma_mps2 : 0.0;
  CoarsePredictions p;
  p.level_bias_floor_rad = 3.0 * sb / g;
  p.azimuth_drift_floor_rad = 3.0 * sd / (kOmegaIe * coslat);
  p.azimuth_two_epoch_noise_rad = 3.0 * std::sqrt(2.0) * sa / (g * kOmegaIe * coslat * (tb - ta));
  p.azimuth_two_epoch_rad = std::hypot(p.azimuth_drift_floor_rad, p.azimuth_two_epoch_noise_rad);
  return p;
}

}  // namespace platalign
