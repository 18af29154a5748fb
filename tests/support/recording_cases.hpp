#pragma once
/// Test support of the recording tests (test_recording_consistency, test_robustness_recording):
/// a tiny simulated case (the paper's baseline over 10 s coarse + 30 s fine), one run of it,
/// and its samples as a CSV recording -- as they were, or as a careless logger would have
/// written them (commands negated, x and z axes swapped, rad under a deg_per_s header).
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "alignment.hpp"
#include "case.hpp"
#include "units.hpp"

namespace platalign::test {

/// cases/paper_baseline.json over 40 s (`total_s`), with `overrides` merged onto it.
inline nlohmann::json tiny_baseline_doc(double total_s = 40.0,
                                        nlohmann::json overrides = nlohmann::json::object()) {
  std::ifstream in(std::string(PLATALIGN_SOURCE_DIR) + "/cases/paper_baseline.json");
  nlohmann::json doc = nlohmann::json::parse(in);
  doc["name"] = "tiny_baseline";
  doc["timing"]["total_duration_s"] = total_s;
  doc["claims"] = nlohmann::json::array();
  doc["monte_carlo"]["runs"] = 2;
  doc.merge_patch(overrides);
  return doc;
}

/// How a recording's samples are written.
enum class Contradiction {
  kNone,            ///< as the run made them (rad/s, m/s^2)
  kNegatedCommand,  ///< w_cmd with its sign flipped
  kSwappedAxes,     ///< the x and z columns of the rate and the specific force exchanged
  kRadUnderDeg,     ///< the rad/s values under a deg_per_s header
};

/// The samples of run r as CSV at 17 digits. `t_of(k)`: the timestamp of sample k (1-based),
/// k T by default; `drop`: a sample (1-based) left out.
template <class TimeOf>
std::string recording_csv(const RunResult& r, Contradiction how, TimeOf t_of, int drop = 0) {
  std::ostringstream s;
  s << std::setprecision(17);
  const char* rate_unit = how == Contradiction::kRadUnderDeg ? "deg_per_s" : "rad_per_s";
  s << "t_s,w_cmd_x_" << rate_unit << ",w_cmd_y_" << rate_unit << ",w_cmd_z_" << rate_unit
    << ",f_x_mps2,f_y_mps2,f_z_mps2\n";
  for (int k = 1; k <= r.sim.periods(); ++k) {
    if (k == drop) continue;
    Vec3 w = r.sim.meas.w_cmd_p[k - 1], f = r.sim.meas.f_meas_p[k - 1];
    if (how == Contradiction::kNegatedCommand) w = -w;
    if (how == Contradiction::kSwappedAxes) {
      std::swap(w.x(), w.z());
      std::swap(f.x(), f.z());
    }
    s << t_of(k) << "," << w.x() << "," << w.y() << "," << w.z() << "," << f.x() << "," << f.y()
      << "," << f.z() << "\n";
  }
  return s.str();
}

inline std::string recording_csv(const RunResult& r, Contradiction how = Contradiction::kNone) {
  const double T = r.sim.meas.timeline.torque_period_s;
  return recording_csv(r, how, [T](int k) { return k * T; });
}

}  // namespace platalign::test
