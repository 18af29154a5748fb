#include "predictions.hpp"

#include <cmath>
#include <vector>

#include "coarse.hpp"

namespace platalign {

const char* const kCoarsePredictionsExplanation =
    "level = horizontal accelerometer bias / g; azimuth (still platform) = east drift / "
    "(Omega_ie cos L). With the inertial-frame TRIAD/optimal coarse solution the "
    "bias term nabla_E tan L / g of the textbook gyrocompass limit does not appear: "
    "an inertially fixed bias shifts both gravity samples alike (see README). Two-epoch "
    "solvers add the samples' noise across the arc: 3 sqrt(2) sigma_a / (g Omega_ie cos L dt), "
    "in quadrature with the drift term. The optimal fit averages the noise over all its "
    "samples: 3 sigma_a / (g Omega_ie cos L sqrt(sum (t_k - t_mean)^2)). The gyro's angle "
    "random walk N tilts the platform like a drift: 3 N / (Omega_ie cos L sqrt(t_b - t_a)) for "
    "two epochs, the least-squares slope of the walk for the optimal fit (about "
    "3 N sqrt(6 / (5 L)) / (Omega_ie cos L) over a window L), in quadrature. The chosen "
    "solver's 1-sigma values are the attitude P0 of a filter tuned from_sensors.";

CoarsePredictions predict_coarse(const Case& c) {
  const double g = c.gravity.magnitude(c.site);
  const auto& ab = c.accelerometer.bias;
  const auto& db = c.gyro.drift_bias;
  // Horizontal bias 1-sigma: with a uniform azimuth, any n-axis component of an
  // isotropic p-axis bias has the per-axis sigma (the rms over axes, a mean counted as a
  // dispersion across runs, if not isotropic).
  auto rms = [](const Vec3& mean, const Vec3& sigma) {
    return std::sqrt((mean.cwiseAbs2() + sigma.cwiseAbs2()).mean());
  };
  const double sb = ab.enabled ? rms(ab.mean, ab.sigma) : 0.0;
  const double sd = db.enabled ? rms(db.mean, db.sigma) : 0.0;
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
  // The gyro's angle random walk: N = sigma_T sqrt(T) (sensor_noise.hpp).
  const double N = c.gyro.noise_enabled ? c.gyro.noise_sigma_rad_per_s * std::sqrt(T) : 0.0;
  const double earth = kOmegaIe * coslat;
  p.azimuth_arw_two_epoch_rad = 3.0 * N / (earth * std::sqrt(tb - ta));
  p.azimuth_two_epoch_rad = std::hypot(p.azimuth_drift_floor_rad, p.azimuth_two_epoch_noise_rad);
  // The optimal fit's samples: every stride-th of the window, and its last (coarse.cpp).
  const int K = c.coarse_periods();
  const double t0 = c.accelerometer.sample == SampleKind::kPeriodMean ? 0.5 * T : 0.0;
  std::vector<double> t;
  for (int i = 0; i < K; i += c.coarse.stride) t.push_back((i + 1) * T - t0);
  if (t.back() != K * T - t0) t.push_back(K * T - t0);
  double t_mean = 0.0;
  for (double x : t) t_mean += x / static_cast<double>(t.size());
  double spread = 0.0;  // S = sum w_k^2
  for (double x : t) spread += (x - t_mean) * (x - t_mean);
  p.azimuth_optimal_noise_rad = 3.0 * sa / (g * earth * std::sqrt(spread));
  // Var(slope of W) = N^2 sum_j sum_k w_j w_k min(t_j, t_k) / S^2, with min(t_j, t_k) the
  // sum of the steps dt_m up to the earlier one: N^2 sum_m dt_m (sum_{k>=m} w_k)^2 / S^2.
  // (The random walk starts with the window at t = 0; t_k is the walk's time.)
  double tail = 0.0, walk = 0.0;
  for (std::size_t m = t.size(); m-- > 0;) {
    tail += t[m] - t_mean;
    const double dt = t[m] - (m > 0 ? t[m - 1] : 0.0);
    walk += dt * tail * tail;
  }
  p.azimuth_arw_optimal_rad = 3.0 * N * std::sqrt(walk) / (spread * earth);
  p.azimuth_optimal_rad = std::hypot(p.azimuth_drift_floor_rad, p.azimuth_optimal_noise_rad);
  const int solver = coarse_solver_index(c.coarse.solver);
  const bool two_epoch = solver < 0 || coarse_solvers()[solver].two_epoch;
  const double window = c.timing.coarse_duration_s;
  p.level_noise_rad =
      std::hypot(3.0 * sa / (g * std::sqrt(two_epoch ? 2.0 : static_cast<double>(t.size()))),
                 3.0 * N * std::sqrt(window / 3.0));
  p.level_sigma_rad = std::hypot(p.level_bias_floor_rad, p.level_noise_rad) / 3.0;
  p.azimuth_sigma_rad =
      (two_epoch ? std::hypot(p.azimuth_two_epoch_rad, p.azimuth_arw_two_epoch_rad)
                 : std::hypot(p.azimuth_optimal_rad, p.azimuth_arw_optimal_rad)) /
      3.0;
  return p;
}

}  // namespace platalign
