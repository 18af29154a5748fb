#pragma once
/// \file earth.hpp
/// Frames of paper §2.1 and the earth model. n is N-U-E (x north, y up, z east).
#include "rotation.hpp"

namespace platalign {

/// Earth rotation rate, WGS-84 (rad/s).
inline constexpr double kOmegaIe = 7.292115e-5;

/// Site on the earth (SI).
struct Site {
  double latitude_rad = 0.0;   ///< rad, geodetic
  double longitude_rad = 0.0;  ///< rad
  double height_m = 0.0;       ///< m above the ellipsoid
};

/// Eq 2: C_e_n, earth-fixed to local N-U-E.
Mat3 C_e_n(const Site& site);

/// Eq 3: C_i_e(t), theta = Omega_ie (t - t0), t0 = 0, i = e at t0.
Mat3 C_i_e(double t_s);

/// Eq 4: C_i_n(t) = C_e_n C_i_e(t).
Mat3 C_i_n(const Site& site, double t_s);

/// C_i_n(site, k * T), k >= 0, remembered: every run of a Monte Carlo reads the same
/// sample times, and each thread computes each value once for the last two sites and
/// periods it was asked for (the truth's site and the computer's). The same bits as
/// C_i_n(site, k * T).
Mat3 C_i_n_at_period(const Site& site, double T, int k);

/// Earth rate in i (and e) axes: [0, 0, Omega_ie].
Vec3 w_ie_i();

/// WGS-84 Somigliana normal gravity with the second-order free-air height
/// correction (NIMA TR8350.2 Eq 4-1 and 4-3). m/s^2.
double normal_gravity_wgs84(double latitude_rad, double height_m);

/// Gravity model selected by a case.
struct GravityModel {
  enum class Kind { kWgs84Somigliana, kConstant } kind = Kind::kWgs84Somigliana;
  double constant_mps2 = 9.80665;  ///< m/s^2, used when kind == kConstant
  double magnitude(const Site& site) const;
};

/// Specific force on a static base in n: f_n = [0, g, 0] (up).
Vec3 f_static_n(double g_mps2);

}  // namespace platalign
