#include "earth.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

namespace platalign {

Mat3 C_e_n(const Site& site) {
  const double sL = std::sin(site.latitude_rad), cL = std::cos(site.latitude_rad);
  const double sl = std::sin(site.longitude_rad), cl = std::cos(site.longitude_rad);
  Mat3 C;
  C << -sL * cl, -sL * sl, cL,  //
      cL * cl, cL * sl, sL,     //
      -sl, cl, 0.0;
  return C;
}

Mat3 C_i_e(double t_s) {
  const double theta = kOmegaIe * t_s;
  const double s = std::sin(theta), c = std::cos(theta);
  Mat3 C;
  C << c, s, 0.0,  //
      -s, c, 0.0,  //
      0.0, 0.0, 1.0;
  return C;
}

Mat3 C_i_n(const Site& site, double t_s) { return C_e_n(site) * C_i_e(t_s); }

Mat3 C_i_n_at_period(const Site& site, double T, int k) {
  if (k < 0) return C_i_n(site, k * T);
  struct Table {
    // The key by bit pattern: a NaN site is served by its own table, and -0 and +0 (whose
    // sines differ in sign) by two.
    std::uint64_t latitude = 0, longitude = 0, period = 0;
    std::vector<std::optional<Mat3>> C;
  };
  const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
  const auto serves = [&](const Table& t) {
    return !t.C.empty() && t.latitude == bits(site.latitude_rad) &&
           t.longitude == bits(site.longitude_rad) && t.period == bits(T);
  };
  thread_local Table tables[2];  // [0]: the one used last
  if (!serves(tables[0])) {
    std::swap(tables[0], tables[1]);
    if (!serves(tables[0]))
      tables[0] = Table{bits(site.latitude_rad), bits(site.longitude_rad), bits(T), {}};
  }
  Table& t = tables[0];
  const auto i = static_cast<std::size_t>(k);
  if (i >= t.C.size()) t.C.resize(i + 1);
  if (!t.C[i]) t.C[i] = C_i_n(site, k * T);
  return *t.C[i];
}

Vec3 w_ie_i() { return Vec3(0.0, 0.0, kOmegaIe); }

double normal_gravity_wgs84(double latitude_rad, double height_m) {
  constexpr double gamma_e = 9.7803253359;   // equatorial normal gravity, m/s^2
  constexpr double k = 0.00193185265241;     // Somigliana constant
  constexpr double e2 = 6.69437999013e-3;    // first eccentricity squared
  constexpr double a = 6378137.0;            // semi-major axis, m
  constexpr double f = 1.0 / 298.257223563;  // flattening
  constexpr double m = 0.00344978650684;     // omega^2 a^2 b / GM
  const double s2 = std::pow(std::sin(latitude_rad), 2);
  const double gamma = gamma_e * (1.0 + k * s2) / std::sqrt(1.0 - e2 * s2);
  const double h = height_m;
  return gamma * (1.0 - 2.0 / a * (1.0 + f + m - 2.0 * f * s2) * h + 3.0 / (a * a) * h * h);
}

double GravityModel::magnitude(const Site& site) const {
  return kind == Kind::kConstant ? constant_mps2
                                 : normal_gravity_wgs84(site.latitude_rad, site.height_m);
}

Vec3 f_static_n(double g_mps2) { return Vec3(0.0, g_mps2, 0.0); }

}  // namespace platalign
