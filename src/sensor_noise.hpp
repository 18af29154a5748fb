#pragma once
/// \file sensor_noise.hpp
/// Data-sheet noise terms and the truth model's noise, both ways, SI throughout
/// (docs/conventions.md, "Sensor noise in data-sheet units").
///
/// The truth model draws one gyro rate-noise value per torque period T and holds it over
/// the period (the platform integrates it into attitude), and one accelerometer noise
/// value per sample. A data sheet gives white noise as a density N: angle random walk
/// (ARW, rad/sqrt(s)) for a gyro, velocity random walk (VRW, (m/s^2)/sqrt(Hz)) for an
/// accelerometer, with the time-domain meaning var(angle after t) = N^2 t, i.e.
/// var(mean rate over tau) = N^2 / tau (IEEE Std 952, Allan variance of white rate noise),
/// or as an rms sigma in a stated noise bandwidth B with the data-sheet convention
/// sigma = N sqrt(B). Averaging over T has the noise bandwidth B = 1/T in that convention.
#include <cmath>

namespace platalign::noise {

/// Gyro: the held rate sigma over T whose angle variance per period, (sigma T)^2, is the
/// ARW's N^2 T: sigma_T = N / sqrt(T).
inline double held_rate_sigma_from_arw(double arw, double T) { return arw / std::sqrt(T); }
/// Gyro: ARW of a rate sigma quoted in bandwidth B: N = sigma / sqrt(B).
inline double arw_from_rate_sigma(double sigma, double bandwidth_hz) {
  return sigma / std::sqrt(bandwidth_hz);
}
/// Gyro: the held rate sigma over T of a rate sigma quoted in bandwidth B:
/// sigma_T = sigma / sqrt(B T) (= sigma when B = 1/T).
inline double held_rate_sigma_from_rate_sigma(double sigma, double bandwidth_hz, double T) {
  return sigma / std::sqrt(bandwidth_hz * T);
}
/// Gyro: the ARW the held rate sigma over T stands for: N = sigma_T sqrt(T).
inline double arw_from_held_rate_sigma(double sigma_T, double T) { return sigma_T * std::sqrt(T); }

/// Accelerometer: a VRW N taken as the noise of the velocity increment over each sample
/// period T divided by T (an integrating accelerometer): sigma_sample = N / sqrt(T).
inline double sample_sigma_from_vrw(double vrw, double T) { return vrw / std::sqrt(T); }
/// Accelerometer: the VRW of a per-sample sigma quoted in bandwidth B: N = sigma / sqrt(B).
inline double vrw_from_sample_sigma(double sigma, double bandwidth_hz) {
  return sigma / std::sqrt(bandwidth_hz);
}

}  // namespace platalign::noise
