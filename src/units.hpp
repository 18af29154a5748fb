#pragma once
/// \file units.hpp
/// Unit conversions used only at the edges (case loading, report writing).
/// Inside the library everything is SI: rad, rad/s, m/s^2, s.
#include <numbers>

namespace platalign::units {

inline constexpr double pi = std::numbers::pi;
inline constexpr double deg = pi / 180.0;        ///< 1 degree in rad
inline constexpr double arcsec = deg / 3600.0;   ///< 1 arcsecond in rad
inline constexpr double hour = 3600.0;           ///< 1 hour in s
inline constexpr double deg_per_h = deg / hour;  ///< 1 deg/h in rad/s
inline constexpr double deg_per_s = deg;         ///< 1 deg/s in rad/s
/// Conventional standard gravity (CGPM 1901), the unit behind "µg" and "/g".
inline constexpr double g0 = 9.80665;                              ///< m/s^2
inline constexpr double micro_g = 1e-6 * g0;                       ///< 1 µg in m/s^2
inline constexpr double ppm = 1e-6;                                ///< dimensionless
inline constexpr double deg_per_h_per_g = deg_per_h / g0;          ///< (deg/h)/g in (rad/s)/(m/s^2)
inline constexpr double deg_per_h_per_g2 = deg_per_h / (g0 * g0);  ///< (deg/h)/g^2
/// Noise densities. 1 deg/sqrt(h) = (pi/180) rad / sqrt(3600 s) in rad/sqrt(s); a density
/// per sqrt(Hz) is one per 1/sqrt(s), so 1 µg/sqrt(Hz) = 1 µg sqrt(s) in m/s^2 sqrt(s) and
/// 1 (deg/h)/sqrt(Hz) = 1/60 deg/sqrt(h).
inline constexpr double deg_per_sqrt_h = deg / 60.0;        ///< rad/sqrt(s)
inline constexpr double deg_per_h_per_sqrt_hz = deg_per_h;  ///< rad/s sqrt(s) = rad/sqrt(s)
inline constexpr double micro_g_per_sqrt_hz = micro_g;      ///< m/s^2 sqrt(s)

}  // namespace platalign::units
