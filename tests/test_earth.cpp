// Unit tests of src/earth.hpp: Eq 2-4 frames and WGS-84 normal gravity.
#define BOOST_TEST_MODULE earth
#include <algorithm>
#include <boost/test/unit_test.hpp>
#include <cmath>

#include "earth.hpp"
#include "units.hpp"

using namespace platalign;

namespace {
double max_abs(const Mat3& M) { return M.cwiseAbs().maxCoeff(); }

Site site(double lat_deg, double lon_deg, double h = 0.0) {
  Site s;
  s.latitude_rad = lat_deg * units::deg;
  s.longitude_rad = lon_deg * units::deg;
  s.height_m = h;
  return s;
}

// Sites spanning both hemispheres, both longitudes signs, the equator and near-poles.
const double kSites[][2] = {{28.2, 112.9}, {0.0, 0.0},     {-33.9, 18.4}, {45.0, -75.0},
                            {89.0, 10.0},  {-89.5, 200.0}, {60.0, 359.0}};
}  // namespace

BOOST_AUTO_TEST_CASE(C_e_n_is_a_rotation_with_NUE_axes) {
  for (const auto& s : kSites) {
    const Site st = site(s[0], s[1]);
    const double L = st.latitude_rad, lam = st.longitude_rad;
    const Mat3 C = C_e_n(st);
    // 9 products of sines and cosines: rounding a few eps.
    BOOST_TEST(orthonormality_error(C) <= 1e-15 * 4);
    BOOST_TEST(std::abs(C.determinant() - 1.0) <= 1e-15 * 4);
    // Earth axis e_z in n (N-U-E): north component cos L, up sin L, east 0.
    const Vec3 ez_n = C * Vec3::UnitZ();
    BOOST_TEST((ez_n - Vec3(std::cos(L), std::sin(L), 0.0)).norm() <= 1e-15 * 4);
    // Site direction (geodetic normal) maps to up.
    const Vec3 r_e(std::cos(L) * std::cos(lam), std::cos(L) * std::sin(lam), std::sin(L));
    BOOST_TEST((C * r_e - Vec3(0.0, 1.0, 0.0)).norm() <= 1e-15 * 4);
    // East is perpendicular to the meridian plane: e_z x r_e normalised.
    const Vec3 east_e = Vec3::UnitZ().cross(r_e).normalized();
    BOOST_TEST((C * east_e - Vec3(0.0, 0.0, 1.0)).norm() <= 1e-15 * 8);
    // North = up x east (right-handed N-U-E: x = y cross z).
    BOOST_TEST((C * r_e.cross(east_e) - Vec3(1.0, 0.0, 0.0)).norm() <= 1e-15 * 8);
  }
}

BOOST_AUTO_TEST_CASE(C_i_e_rotates_with_the_earth) {
  BOOST_TEST(max_abs(C_i_e(0.0) - Mat3::Identity()) == 0.0);
  for (double t : {1.0, 10.0, 480.0, 3600.0, 86164.1}) {
    const Mat3 C = C_i_e(t);
    const double th = kOmegaIe * t;
    BOOST_TEST(orthonormality_error(C) <= 1e-15 * 4);
    // A point fixed in i appears to turn by -theta in e (coordinates, Eq 3): the
    // transpose is the active rotation exp(theta e_z), i.e. e turns by +Omega t about z.
    BOOST_TEST(max_abs(C.transpose() - exp_so3(th * Vec3::UnitZ())) <= 1e-15 * 4);
    // The earth axis is fixed.
    BOOST_TEST((C * Vec3::UnitZ() - Vec3::UnitZ()).norm() == 0.0);
    // Composition: C_i_e(t1 + t2) = C_i_e(t2) C_i_e(t1) (rotation about one axis).
    BOOST_TEST(max_abs(C_i_e(t + 7.0) - C_i_e(7.0) * C) <= 1e-14);
  }
  // A sidereal day (2 pi / Omega) brings it back to I (rounding of sin/cos of 2 pi).
  BOOST_TEST(max_abs(C_i_e(2 * units::pi / kOmegaIe) - Mat3::Identity()) <= 1e-14);
  BOOST_TEST((w_ie_i() - Vec3(0.0, 0.0, 7.292115e-5)).norm() == 0.0);
}

BOOST_AUTO_TEST_CASE(C_i_n_is_product_and_gravity_cone) {
  for (const auto& s : kSites) {
    const Site st = site(s[0], s[1]);
    const double L = st.latitude_rad;
    for (double t : {0.0, 5.0, 480.0, 20000.0}) {
      BOOST_TEST(max_abs(C_i_n(st, t) - C_e_n(st) * C_i_e(t)) <= 1e-15 * 4);
      // Up in i (r_i = C_n_i [0,1,0]) lies on the cone of half-angle 90 - L about z,
      // with azimuth lambda + Omega t.
      const Vec3 up_i = C_i_n(st, t).transpose() * Vec3::UnitY();
      BOOST_TEST(std::abs(std::asin(std::clamp(up_i.z(), -1.0, 1.0)) - L) <= 1e-12);
      if (std::abs(s[0]) < 89.0) {
        const double az = std::atan2(up_i.y(), up_i.x());
        const double expect = st.longitude_rad + kOmegaIe * t;
        BOOST_TEST(std::abs(std::remainder(az - expect, 2 * units::pi)) <= 1e-12);
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(wgs84_gravity_published_values) {
  // TR8350.2: gamma_e = 9.7803253359, gamma_p = 9.8321849378 m/s^2 (10 digits given).
  BOOST_TEST(std::abs(normal_gravity_wgs84(0.0, 0.0) - 9.7803253359) <= 1e-9);
  BOOST_TEST(std::abs(normal_gravity_wgs84(units::pi / 2, 0.0) - 9.8321849378) <= 1e-9);
  BOOST_TEST(std::abs(normal_gravity_wgs84(-units::pi / 2, 0.0) - 9.8321849378) <= 1e-9);
  // Symmetric in latitude, increasing pole-wards.
  for (double L : {10.0, 28.2, 45.0, 80.0}) {
    BOOST_TEST(normal_gravity_wgs84(L * units::deg, 0.0) ==
               normal_gravity_wgs84(-L * units::deg, 0.0));
    BOOST_TEST(normal_gravity_wgs84(L * units::deg, 0.0) >
               normal_gravity_wgs84((L - 5) * units::deg, 0.0));
  }
}

BOOST_AUTO_TEST_CASE(wgs84_gravity_closed_form_and_height_gradient) {
  // Somigliana + second-order free-air correction, written out here from the spec.
  const double ge = 9.7803253359, k = 0.00193185265241, e2 = 6.69437999013e-3, a = 6378137.0,
               f = 1.0 / 298.257223563, m = 0.00344978650684;
  for (double Ld : {0.0, 12.5, 28.2, 45.0, 67.0, 90.0}) {
    const double L = Ld * units::deg, s2 = std::sin(L) * std::sin(L);
    const double g0 = ge * (1 + k * s2) / std::sqrt(1 - e2 * s2);
    for (double h : {0.0, 100.0, 1000.0, 8848.0}) {
      const double expect = g0 * (1 - 2 * h / a * (1 + f + m - 2 * f * s2) + 3 * h * h / (a * a));
      BOOST_TEST(std::abs(normal_gravity_wgs84(L, h) - expect) <=
                 1e-14 * expect);  // same formula, rounding
    }
    // Exact finite-difference slope over 0..100 m (the formula is quadratic in h).
    const double slope = (normal_gravity_wgs84(L, 100.0) - normal_gravity_wgs84(L, 0.0)) / 100.0;
    const double slope_expect = -g0 * (2.0 / a * (1 + f + m - 2 * f * s2) - 3.0 * 100.0 / (a * a));
    // Cancellation of two ~9.8 values differing by 3e-4: ~1e-15/3e-4 ~ 3e-12 relative.
    BOOST_TEST(std::abs(slope - slope_expect) <= 1e-10 * std::abs(slope_expect));
    // Textbook free-air gradient 3.086e-6 s^-2: equator 3.088e-6, pole 3.083e-6 by the
    // formula, so within 0.2 % everywhere.
    BOOST_TEST(std::abs(-slope - 3.086e-6) <= 0.002 * 3.086e-6);
  }
}

BOOST_AUTO_TEST_CASE(gravity_model_and_static_force) {
  GravityModel gm;
  const Site st = site(28.2, 112.9, 50.0);
  BOOST_TEST(gm.magnitude(st) == normal_gravity_wgs84(st.latitude_rad, 50.0));
  gm.kind = GravityModel::Kind::kConstant;
  gm.constant_mps2 = 9.8;
  BOOST_TEST(gm.magnitude(st) == 9.8);
  BOOST_TEST((f_static_n(9.8) - Vec3(0.0, 9.8, 0.0)).norm() == 0.0);
}
