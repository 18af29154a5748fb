#include "sensors.hpp"

namespace platalign {

bool SensorErrors::has_f_dependent_drift() const {
  return K_g1.cwiseAbs().maxCoeff() > 0.0 || K_g3.cwiseAbs().maxCoeff() > 0.0;
}

Mat3 SensorErrors::torquer_matrix() const { return C_sg_p + Mat3(dK_G.asDiagonal()); }

Mat3 installation_matrix(const Eigen::Matrix<double, 6, 1>& m) {
  Mat3 C = Mat3::Identity();
  C(0, 1) = m(0);
  C(0, 2) = m(1);
  C(1, 0) = m(2);
  C(1, 2) = m(3);
  C(2, 0) = m(4);
  C(2, 1) = m(5);
  return C;
}

namespace {
template <int N>
Eigen::Matrix<double, N, 1> draw(const RandomTerm<N>& t, Rng& rng) {
  // Always consume the draws, so switching one term off leaves the others' values
  // unchanged for the same seed.
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v(i) = t.mean(i) + t.sigma(i) * rng.normal();
  return t.enabled ? v : Eigen::Matrix<double, N, 1>::Zero();
}
Mat3 as_mat3(const Eigen::Matrix<double, 9, 1>& v) {
  Mat3 M;
  M << v(0), v(1), v(2), v(3), v(4), v(5), v(6), v(7), v(8);
  return M;
}
}  // namespace

SensorErrors draw_sensor_errors(const Case& c, Rng& rng) {
  const auto& a = c.accelerometer;
  const auto& g = c.gyro;
  SensorErrors e;
  e.K_a0 = draw(a.bias, rng);
  e.K_a1 = draw(a.scale_factor, rng);
  e.K_a1s = draw(a.asymmetry, rng);
  e.C_p_sa = installation_matrix(draw(a.misalignment, rng));
  e.sigma_a_mps2 = a.noise_enabled ? a.noise_sigma_mps2 : 0.0;
  e.k_g0 = draw(g.drift_bias, rng);
  e.K_g1 = as_mat3(draw(g.g_sensitive, rng));
  e.K_g3 = as_mat3(draw(g.cross_terms, rng));
  e.sigma_g_rad_per_s = g.noise_enabled ? g.noise_sigma_rad_per_s : 0.0;
  e.C_sg_p = installation_matrix(draw(g.torquer_misalignment, rng));
  e.dK_G = draw(g.torquer_scale_factor, rng);
  return e;
}

Vec3 accelerometer_output(const SensorErrors& e, const Vec3& f_p) {
  const Vec3 a = e.C_p_sa * f_p;                                                    // Eq 9
  return e.K_a0 + a + e.K_a1.cwiseProduct(a) + e.K_a1s.cwiseProduct(a.cwiseAbs());  // Eq 8
}

Vec3 drift_f_dependent(const SensorErrors& e, const Vec3& f_p) {
  const Vec3 cross(f_p.x() * f_p.y(), f_p.x() * f_p.z(), f_p.y() * f_p.z());
  return e.K_g1 * f_p + e.K_g3 * cross;  // Eq 17, first-order and cross terms
}

}  // namespace platalign
