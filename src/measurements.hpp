#pragma once
/// \file measurements.hpp
/// What a real platform computer has during alignment, and nothing else: its timing,
/// the rates it commanded, its accelerometer samples, and its own model of the site
/// (position and normal gravity, which a computer is given or computes). The coarse and
/// fine alignment take only these; the simulator's truth lives in truth.hpp and is read
/// only by the scoring (scoring.hpp).
#include <vector>

#include "case.hpp"
#include "earth.hpp"
#include "timeline.hpp"

namespace platalign {

/// The navigation computer's model of where it stands.
struct NavSite {
  Site site;            ///< latitude, longitude, height (SI)
  double g_mps2 = 0.0;  ///< normal gravity magnitude at the site, m/s^2
  static NavSite of(const Case& c) { return {c.site, c.gravity.magnitude(c.site)}; }
};

/// One run's measurements, sampled at the torque-period boundaries t_k = k T.
struct Measurements {
  Timeline timeline;
  SampleKind sample = SampleKind::kInstantaneous;  ///< how each f sample was formed
  std::vector<Vec3> w_cmd_p;   ///< [k-1]: command over period k, rad/s (Eq 6-7 input)
  std::vector<Vec3> f_meas_p;  ///< [k-1]: accelerometer output of sample k, m/s^2 (Eq 8)
  int periods() const { return static_cast<int>(w_cmd_p.size()); }
};

}  // namespace platalign
