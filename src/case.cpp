#include "case.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "case_ranges.hpp"
#include "coarse.hpp"
#include "grades.hpp"
#include "io/format.hpp"
#include "io/json_reader.hpp"
#include "paper_claims.hpp"
#include "sensor_noise.hpp"
#include "tuning.hpp"
#include "units.hpp"

namespace platalign {

using nlohmann::json;

namespace {

// ---------------------------------------------------------------------------------
// Defaults in file form. Units in key names; converted to SI in parse_case() only.
// Values are the paper's (§4.1, Table 1) where it states them; every other value is
// an assumption and is listed in the ledger of cases/paper_baseline.json.
// `null` marks a required field (name, site latitude and longitude).
// /grade: null, or a preset of cases/grades/ (compiled in) merged before the file.
// Noise and dispersions come in alternative forms (kAlternativeForms): the defaults give
// a sigma with its bandwidth and three_sigma; a file may give the other form instead.
// /fine/P0, /Q, /R: "from_sensors" (tuning.hpp) or numbers, member by member.
// /monte_carlo/failed_run_allowance: the fraction of runs, in [0, 1], that may fail
// (CVODE failure, degenerate coarse geometry, filter divergence) while a claim can still
// pass; 0: a claim passes only when every run succeeded (src/verdict.hpp).
// /reference, /requirements, /claims: the claims are the user's. Each non-null bound of
// /requirements (3-sigma, arcsec) is one claim, judged at its phase's by_time_s (null: the
// end of the phase -- the coarse window, the run). /claims (null) is the expert form, an
// explicit list, never together with a requirement bound. With neither, a case with
// "reference": "paper" is judged on the paper's claims (src/data/paper_claims.json), any
// other has no claims ("no requirements given"). accept_inconsistent_filter: a fine verdict
// on a filter whose NEES is outside its band stands instead of being indeterminate.
// ---------------------------------------------------------------------------------
const char* const kDefaultsText = R"JSON(
{
  "schema": "platalign-case/1",
  "name": null,
  "description": "",
  "grade": null,
  "site": {"latitude_deg": null, "longitude_deg": null, "height_m": 0.0},
  "gravity": {"model": "wgs84_somigliana", "constant_mps2": 9.80665},
  "timing": {"torque_period_s": 0.1, "filter_period_s": 1.0,
             "coarse_duration_s": 10.0, "total_duration_s": 480.0},
  "initial_attitude": {"roll_deg": 0.0, "pitch_deg": 0.0, "azimuth_deg": 0.0,
                       "level_half_range_deg": 5.0, "azimuth_half_range_deg": 90.0},
  "accelerometer": {
    "bias_ug": {"enabled": true, "mean": [0, 0, 0], "three_sigma": [50, 50, 50]},
    "scale_factor_ppm": {"enabled": false, "mean": [0, 0, 0], "sigma": [0, 0, 0]},
    "asymmetry_ppm": {"enabled": false, "mean": [0, 0, 0], "sigma": [0, 0, 0]},
    "misalignment_arcsec": {"enabled": false, "mean": [0, 0, 0, 0, 0, 0], "sigma": [0, 0, 0, 0, 0, 0]},
    "noise": {"enabled": true, "sigma_ug": 0.1, "bandwidth_hz": 10.0},
    "sample": "instantaneous"
  },
  "gyro": {
    "drift_bias_deg_per_h": {"enabled": true, "mean": [0, 0, 0], "three_sigma": [0.01, 0.01, 0.01]},
    "g_sensitive_deg_per_h_per_g": {"enabled": false, "mean": [0, 0, 0, 0, 0, 0, 0, 0, 0], "sigma": [0, 0, 0, 0, 0, 0, 0, 0, 0]},
    "cross_terms_deg_per_h_per_g2": {"enabled": false, "mean": [0, 0, 0, 0, 0, 0, 0, 0, 0], "sigma": [0, 0, 0, 0, 0, 0, 0, 0, 0]},
    "noise": {"enabled": true, "sigma_deg_per_h": 0.001, "bandwidth_hz": 10.0},
    "torquer_misalignment_arcsec": {"enabled": false, "mean": [0, 0, 0, 0, 0, 0], "sigma": [0, 0, 0, 0, 0, 0]},
    "torquer_scale_factor_ppm": {"enabled": false, "mean": [0, 0, 0], "sigma": [0, 0, 0]}
  },
  "schedule": {
    "coarse": {"preset": "static"},
    "fine": {"preset": "single_axis", "axis": [0, 1, 0], "rate_deg_per_s": 6.0}
  },
  "coarse": {"solver": "optimal", "epoch_a_s": null, "epoch_b_s": null, "stride": 1,
             "min_separation_arcsec": 2.0, "history_step_s": 0.5},
  "fine": {
    "P0": {"level_sigma_arcsec": "from_sensors", "azimuth_sigma_arcsec": "from_sensors",
           "drift_sigma_deg_per_h": "from_sensors", "acc_bias_sigma_ug": "from_sensors"},
    "Q": {"gyro_noise_sigma_deg_per_h": "from_sensors",
          "drift_rw_psd_deg2_per_h2_per_s": "from_sensors",
          "acc_bias_rw_psd_ug2_per_s": "from_sensors"},
    "R": {"sigma_ug": "from_sensors"},
    "feedback_drift": false,
    "feedback_sign": 1,
    "augment": []
  },
  "truth": {"integrator": "factored", "rtol": 1e-12, "atol_rad": 1e-14, "max_steps": 100000},
  "monte_carlo": {"seed": 1, "runs": 1000, "failed_run_allowance": 0.0},
  "reference": "none",
  "requirements": {
    "coarse": {"level_arcsec": null, "azimuth_arcsec": null, "by_time_s": null},
    "fine": {"level_arcsec": null, "azimuth_arcsec": null, "by_time_s": null},
    "accept_inconsistent_filter": false
  },
  "claims": null,
  "assumptions": []
}
)JSON";

/// Keys whose value is replaced wholesale (polymorphic or list-valued).
const std::set<std::string> kReplaceWhole = {
    "/schedule/coarse",  "/schedule/fine",    "/claims",      "/assumptions",
    "/coarse/epoch_a_s", "/coarse/epoch_b_s", "/fine/augment"};

/// The merge runs before there is a merged document to read: errors name the user's
/// file and key path in the reader's format.
[[noreturn]] void fail(const std::string& origin, const std::string& path,
                       const std::string& what) {
  JsonReader(json(), origin).fail(path, what);
}

const char* type_name(const json& j) { return j.type_name(); }

/// Objects whose keys come in alternative forms, exactly one per object. A file that
/// gives any key of a form replaces the current form (the defaults' or a grade's) by that
/// form's template before the merge, so the keys of two forms never mix: a sigma given
/// without its bandwidth is missing its bandwidth, not given the default one.
struct AlternativeForms {
  const char* path;
  std::vector<std::vector<std::string>> forms;
};
const std::vector<AlternativeForms>& alternative_forms() {
  static const std::vector<AlternativeForms> k = [] {
    std::vector<AlternativeForms> v;
    for (const char* term : {"/accelerometer/bias_ug", "/accelerometer/scale_factor_ppm",
                             "/accelerometer/asymmetry_ppm", "/accelerometer/misalignment_arcsec",
                             "/gyro/drift_bias_deg_per_h", "/gyro/g_sensitive_deg_per_h_per_g",
                             "/gyro/cross_terms_deg_per_h_per_g2",
                             "/gyro/torquer_misalignment_arcsec", "/gyro/torquer_scale_factor_ppm"})
      v.push_back({term, {{"sigma"}, {"three_sigma"}}});
    v.push_back({"/accelerometer/noise", {{"vrw_ug_per_sqrt_hz"}, {"sigma_ug", "bandwidth_hz"}}});
    v.push_back({"/gyro/noise", {{"arw_deg_per_sqrt_h"}, {"sigma_deg_per_h", "bandwidth_hz"}}});
    return v;
  }();
  return k;
}
std::string describe_forms(const AlternativeForms& a) {
  std::string out;
  for (std::size_t i = 0; i < a.forms.size(); ++i) {
    if (i) out += " or ";
    for (std::size_t k = 0; k < a.forms[i].size(); ++k) out += (k ? " with " : "") + a.forms[i][k];
  }
  return out;
}
/// Switch base (the object at `path`) to the form the user's object gives, if any.
void choose_form(json& base, const json& user, const std::string& path, const std::string& origin) {
  for (const AlternativeForms& a : alternative_forms()) {
    if (path != a.path) continue;
    int chosen = -1;
    for (std::size_t f = 0; f < a.forms.size(); ++f)
      for (const std::string& key : a.forms[f])
        if (user.contains(key)) {
          if (chosen >= 0 && chosen != static_cast<int>(f))
            fail(origin, path + "/" + key, "give exactly one of " + describe_forms(a));
          chosen = static_cast<int>(f);
        }
    if (chosen < 0) return;
    // A dispersion keeps its length; a noise key of the chosen form is required (null).
    std::size_t length = 0;
    for (const auto& form : a.forms)
      for (const std::string& key : form)
        if (base.contains(key)) {
          if (base[key].is_array()) length = base[key].size();
          base.erase(key);
        }
    for (const std::string& key : a.forms[static_cast<std::size_t>(chosen)])
      base[key] = length > 0 ? json(std::vector<double>(length, 0.0)) : json();
    return;
  }
}

/// The filter tuning values that may be "from_sensors" (tuning.hpp), with their length
/// (1: a number; 3: a vector, one number broadcast).
const std::set<std::string> kTuningObjects = {"/fine/P0", "/fine/Q", "/fine/R"};
const std::set<std::string> kTuningVectors = {"/fine/P0/drift_sigma_deg_per_h",
                                              "/fine/P0/acc_bias_sigma_ug"};
bool is_from_sensors(const json& j) {
  return j.is_string() && j.get<std::string>() == kFromSensors;
}

/// A tuning leaf: "from_sensors", a number, or (a vector) 3 numbers or one broadcast.
void merge_tuning_leaf(json& slot, const json& value, const std::string& key_path,
                       const std::string& origin) {
  const bool vector = kTuningVectors.count(key_path) > 0;
  if (is_from_sensors(value)) {
    slot = value;
  } else if (value.is_number()) {
    slot = vector ? json::array({value, value, value}) : value;
  } else if (vector && value.is_array() && value.size() == 3) {
    for (std::size_t i = 0; i < 3; ++i)
      if (!value[i].is_number())
        fail(origin, key_path + "/" + std::to_string(i), "expected a number");
    slot = value;
  } else {
    fail(origin, key_path,
         std::string("expected \"from_sensors\" or ") +
             (vector ? "a number or an array of 3 numbers" : "a number") + ", got " +
             type_name(value));
  }
}

/// Merge `user` onto `base` (both objects) with type checks; unknown keys rejected.
void merge_into(json& base, const json& user, const std::string& path, const std::string& origin) {
  if (!user.is_object())
    fail(origin, path, std::string("expected an object, got ") + type_name(user));
  choose_form(base, user, path, origin);
  for (auto it = user.begin(); it != user.end(); ++it) {
    const std::string key_path = path + "/" + it.key();
    if (!base.contains(it.key())) fail(origin, key_path, "unknown key");
    json& slot = base[it.key()];
    const json& value = it.value();
    if (kReplaceWhole.count(key_path)) {
      slot = value;
      continue;
    }
    if (kTuningObjects.count(key_path) && is_from_sensors(value)) {
      for (auto& member : slot) member = kFromSensors;  // "P0": "from_sensors": every member
      continue;
    }
    if (kTuningObjects.count(path)) {
      merge_tuning_leaf(slot, value, key_path, origin);
      continue;
    }
    if (slot.is_object()) {
      merge_into(slot, value, key_path, origin);
    } else if (slot.is_null()) {
      slot = value;  // required field, type-checked in parse
    } else if (slot.is_array()) {
      // A vector: an array of the same length, or one number broadcast to all.
      if (value.is_number()) {
        for (auto& e : slot) e = value;
      } else if (value.is_array() && value.size() == slot.size()) {
        for (std::size_t i = 0; i < value.size(); ++i)
          if (!value[i].is_number())
            fail(origin, key_path + "/" + std::to_string(i), "expected a number");
        slot = value;
      } else {
        fail(origin, key_path,
             "expected a number or an array of " + std::to_string(slot.size()) + " numbers");
      }
    } else if (slot.is_number()) {
      if (!value.is_number())
        fail(origin, key_path, std::string("expected a number, got ") + type_name(value));
      if (slot.is_number_integer() && !value.is_number_integer())
        fail(origin, key_path, "expected an integer");
      slot = value;
    } else if (slot.is_boolean()) {
      if (!value.is_boolean())
        fail(origin, key_path, std::string("expected true or false, got ") + type_name(value));
      slot = value;
    } else if (slot.is_string()) {
      if (!value.is_string())
        fail(origin, key_path, std::string("expected a string, got ") + type_name(value));
      slot = value;
    }
  }
}

// Typed reads of the merged document, through the one JSON reader. The defaults mark a
// required field with null, so here null and absent both read "missing required field";
// numbers must be finite and inside their row of case_ranges.cpp (ranged_number).

const json& required(const JsonReader& r, const std::string& path) {
  if (!r.has(path) || r.at(path).is_null()) r.fail(path, "missing required field");
  return r.at(path);
}
std::string fmt(double v) { return format_number(v, 10); }
bool boolean(const JsonReader& r, const std::string& path) {
  (void)required(r, path);
  return r.boolean(path);
}
std::string text(const JsonReader& r, const std::string& path) {
  (void)required(r, path);
  return r.text(path);
}
std::string choice(const JsonReader& r, const std::string& path,
                   const std::vector<std::string>& options) {
  (void)required(r, path);
  return r.choice(path, options);
}
/// A vector field, each component checked against the range of the field (case_ranges).
/// `divisor` turns a file value into the quantity (3 for a three_sigma), before `scale`.
template <int N>
Eigen::Matrix<double, N, 1> vec(const JsonReader& r, const std::string& path, double scale,
                                double divisor = 1.0) {
  const json& j = required(r, path);
  Eigen::Matrix<double, N, 1> v;
  if (!j.is_array() || j.size() != N) r.fail(path, "expected " + std::to_string(N) + " numbers");
  for (int i = 0; i < N; ++i)
    v(i) = ranged_number(r, json_child(path, static_cast<std::size_t>(i)), path) / divisor * scale;
  return v;
}
/// A dispersion: mean and either sigma (1-sigma) or three_sigma (choose_form keeps one).
template <int N>
RandomTerm<N> term(const JsonReader& r, const std::string& path, double scale) {
  RandomTerm<N> t;
  t.enabled = boolean(r, path + "/enabled");
  t.mean = vec<N>(r, path + "/mean", scale);
  t.given_as_three_sigma = r.has(path + "/three_sigma");
  t.sigma = t.given_as_three_sigma ? vec<N>(r, path + "/three_sigma", scale, 3.0)
                                   : vec<N>(r, path + "/sigma", scale);
  return t;
}

/// The bandwidth a noise sigma is quoted in (Hz); required with the sigma form.
double bandwidth(const JsonReader& r, const std::string& noise_path, const char* density_key) {
  const std::string path = noise_path + "/bandwidth_hz";
  if (!r.has(path) || r.at(path).is_null())
    r.fail(path, std::string("missing: a noise sigma needs the noise bandwidth it is quoted in "
                             "(or give the density ") +
                     density_key + " instead)");
  return ranged_number(r, path);
}

/// Is x an integer multiple of unit (to 1e-9 relative)?
bool is_multiple(double x, double unit) {
  const double r = x / unit;
  return std::abs(r - std::round(r)) < 1e-9 * std::max(1.0, r) && std::round(r) >= 1.0;
}

/// A case name names its output folder: one path component that stays inside the
/// output root, whatever the shell or file system.
bool is_safe_name(const std::string& name) {
  if (name.empty() || name.size() > 100 || name == "." || name == ".." || name[0] == '-')
    return false;
  for (const char ch : name)
    if (!((ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') ||
          ch == '.' || ch == '_' || ch == '-'))
      return false;
  return true;
}

Vec3 parse_axis(const JsonReader& r, const json& j, const std::string& path) {
  if (j.is_string()) {
    const std::string s = j.get<std::string>();
    if (s == "x") return Vec3::UnitX();
    if (s == "y") return Vec3::UnitY();
    if (s == "z") return Vec3::UnitZ();
    r.fail(path, "unknown axis \"" + s + "\" (expected x, y, z or a 3-vector)");
  }
  if (!j.is_array() || j.size() != 3) r.fail(path, "expected \"x\", \"y\", \"z\" or 3 numbers");
  Vec3 a;
  for (int i = 0; i < 3; ++i) {
    if (!j[i].is_number()) r.fail(path + "/" + std::to_string(i), "expected a number");
    a(i) = j[i].get<double>();
  }
  if (!a.allFinite()) r.fail(path, "axis components must be finite");
  const double n = a.norm();
  // A direction of any magnitude: one that would overflow or underflow the norm
  // (|a| >= 1e150 or <= 1e-150) is first scaled by its largest component.
  if (n > 1e-150 && n < 1e150) return a / n;
  const double m = a.cwiseAbs().maxCoeff();
  if (!(m > 0.0)) r.fail(path, "axis must be non-zero");
  const Vec3 s = a / m;
  return s / s.norm();
}

void check_keys(const JsonReader& r, const json& obj, const std::string& path,
                const std::set<std::string>& allowed) {
  if (!obj.is_object()) r.fail(path, "expected an object");
  for (auto it = obj.begin(); it != obj.end(); ++it)
    if (!allowed.count(it.key())) r.fail(path + "/" + it.key(), "unknown key");
}

/// The number obj[key] (at path/key), checked against the range of `field` (case_ranges).
double get_ranged(const JsonReader& r, const json& obj, const std::string& path, const char* key,
                  const char* field) {
  if (!obj.contains(key)) r.fail(path + "/" + key, "missing required field");
  const json& j = obj.at(key);
  if (!j.is_number()) r.fail(path + "/" + key, "expected a number");
  return check_range(r, path + "/" + key, j.get<double>(), field);
}
constexpr const char* kRateField = "/schedule/*/rate_deg_per_s";
constexpr const char* kSegmentRateField = "/schedule/*/segments/*/rate_deg_per_s";

Schedule parse_schedule(const JsonReader& r, const std::string& path, double torque_period_s) {
  const json& j = r.at(path);
  if (!j.is_object()) r.fail(path, "expected an object");
  if (!j.contains("preset")) r.fail(path + "/preset", "missing required field");
  Schedule s;
  s.preset = choice(r, path + "/preset", {"static", "single_axis", "multi_axis", "segments"});
  auto check_duration = [&](double d, const std::string& p) {
    if (!is_multiple(d, torque_period_s))
      r.fail(p,
             "must be a positive multiple of the torque period (" + fmt(torque_period_s) + " s)");
  };
  if (s.preset == "static") {
    check_keys(r, j, path, {"preset"});
    s.segments.push_back({torque_period_s, Vec3::Zero()});
  } else if (s.preset == "single_axis") {
    check_keys(r, j, path, {"preset", "axis", "rate_deg_per_s"});
    if (!j.contains("axis")) r.fail(path + "/axis", "missing required field");
    const Vec3 axis = parse_axis(r, j.at("axis"), path + "/axis");
    const double rate = get_ranged(r, j, path, "rate_deg_per_s", kRateField) * units::deg_per_s;
    s.segments.push_back({torque_period_s, rate * axis});
  } else if (s.preset == "multi_axis") {
    check_keys(r, j, path, {"preset", "axes", "rate_deg_per_s", "segment_s"});
    if (!j.contains("axes") || !j.at("axes").is_array() || j.at("axes").empty())
      r.fail(path + "/axes", "expected a non-empty list of axes");
    const double rate = get_ranged(r, j, path, "rate_deg_per_s", kRateField) * units::deg_per_s;
    const double seg = get_ranged(r, j, path, "segment_s", "/schedule/*/segment_s");
    check_duration(seg, path + "/segment_s");
    for (std::size_t i = 0; i < j.at("axes").size(); ++i)
      s.segments.push_back(
          {seg, rate * parse_axis(r, j.at("axes")[i], path + "/axes/" + std::to_string(i))});
  } else {
    check_keys(r, j, path, {"preset", "segments", "repeat"});
    if (j.contains("repeat")) {
      if (!j.at("repeat").is_boolean()) r.fail(path + "/repeat", "expected true or false");
      s.repeat = j.at("repeat").get<bool>();
    }
    if (!j.contains("segments") || !j.at("segments").is_array() || j.at("segments").empty())
      r.fail(path + "/segments", "expected a non-empty list of segments");
    for (std::size_t i = 0; i < j.at("segments").size(); ++i) {
      const std::string sp = path + "/segments/" + std::to_string(i);
      const json& sj = j.at("segments")[i];
      check_keys(r, sj, sp, {"duration_s", "rate_deg_per_s", "axis"});
      Segment seg;
      seg.duration_s = get_ranged(r, sj, sp, "duration_s", "/schedule/*/segments/*/duration_s");
      check_duration(seg.duration_s, sp + "/duration_s");
      if (!sj.contains("rate_deg_per_s")) r.fail(sp + "/rate_deg_per_s", "missing required field");
      const json& rj = sj.at("rate_deg_per_s");
      if (sj.contains("axis")) {
        if (!rj.is_number())
          r.fail(sp + "/rate_deg_per_s", "expected a number when an axis is given");
        const double rate =
            check_range(r, sp + "/rate_deg_per_s", rj.get<double>(), kSegmentRateField);
        seg.w_cmd_p = rate * units::deg_per_s * parse_axis(r, sj.at("axis"), sp + "/axis");
      } else {
        if (!rj.is_array() || rj.size() != 3)
          r.fail(sp + "/rate_deg_per_s", "expected 3 numbers (or a number with an axis)");
        for (int k = 0; k < 3; ++k) {
          if (!rj[k].is_number())
            r.fail(sp + "/rate_deg_per_s/" + std::to_string(k), "expected a number");
          const std::string kp = sp + "/rate_deg_per_s/" + std::to_string(k);
          seg.w_cmd_p(k) =
              check_range(r, kp, rj[k].get<double>(), kSegmentRateField) * units::deg_per_s;
        }
      }
      s.segments.push_back(seg);
    }
  }
  return s;
}

}  // namespace

Vec3 Schedule::command_at(double tau_s) const {
  double cycle = 0.0;
  for (const auto& s : segments) cycle += s.duration_s;
  if (segments.empty() || cycle <= 0.0) return Vec3::Zero();
  if (tau_s >= cycle) {
    if (!repeat) return Vec3::Zero();  // a finished non-repeating schedule holds still
    tau_s = std::fmod(tau_s, cycle);
  }
  double start = 0.0;
  for (const auto& s : segments) {
    if (tau_s < start + s.duration_s) return s.w_cmd_p;
    start += s.duration_s;
  }
  return segments.back().w_cmd_p;
}

Timeline Case::timeline() const { return Timeline::of(timing, coarse.history_step_s); }
int Case::torque_periods() const { return timeline().periods; }
int Case::coarse_periods() const { return timeline().coarse_periods; }
int Case::periods_per_filter() const { return timeline().periods_per_filter; }
int Case::filter_epochs() const { return timeline().fine_epochs; }
Vec3 Case::command_for_period(int k) const {
  // Evaluate the schedule at the middle of the period so that segment boundaries,
  // which are multiples of the period, never fall on a rounding edge.
  const double t_mid = (k - 0.5) * timing.torque_period_s;
  if (k <= coarse_periods()) return coarse_schedule.command_at(t_mid);
  return fine_schedule.command_at(t_mid - timing.coarse_duration_s);
}

const json& case_defaults() {
  static const json defaults = json::parse(kDefaultsText);
  return defaults;
}

const char* case_defaults_text() { return kDefaultsText; }

const std::set<std::string>& case_replaced_whole_keys() { return kReplaceWhole; }

std::vector<CaseAlternativeForms> case_alternative_forms() {
  std::vector<CaseAlternativeForms> out;
  for (const AlternativeForms& a : alternative_forms()) out.push_back({a.path, a.forms});
  return out;
}

const char* to_string(SampleKind s) {
  return s == SampleKind::kInstantaneous ? "instantaneous" : "period_mean";
}
const char* to_string(AugmentKind k) {
  switch (k) {
    case AugmentKind::kTorquerScaleFactor:
      return "torquer_scale_factor";
    case AugmentKind::kTorquerMisalignment:
      return "torquer_misalignment";
    case AugmentKind::kGSensitiveDrift:
      return "g_sensitive_drift";
    case AugmentKind::kDriftCrossTerms:
      return "drift_cross_terms";
    case AugmentKind::kAccScaleFactor:
      return "acc_scale_factor";
    case AugmentKind::kAccAsymmetry:
      return "acc_asymmetry";
    case AugmentKind::kAccMisalignment:
      return "acc_misalignment";
  }
  return "?";
}
int FineSpec::states() const {
  int n = 9;
  for (const AugmentSpec& a : augment) n += static_cast<int>(a.sigma.size());
  return n;
}
int FineSpec::nees_dof() const {
  int n = 9;
  for (const AugmentSpec& a : augment)
    for (double sigma : a.sigma) n += sigma > 0.0 ? 1 : 0;
  return n;
}
const char* to_string(NoiseForm f) {
  return f == NoiseForm::kDensity ? "density" : "sigma_bandwidth";
}

std::vector<std::string> grade_names() {
  std::vector<std::string> names;
  for (const GradeFile& g : kGradeFiles) names.emplace_back(g.name);
  return names;
}

const json& grade_document(const std::string& name, const std::string& origin) {
  static const std::vector<std::pair<std::string, json>> grades = [] {
    std::vector<std::pair<std::string, json>> v;
    for (const GradeFile& g : kGradeFiles) v.emplace_back(std::string(g.name), json::parse(g.json));
    return v;
  }();
  for (const auto& [n, doc] : grades)
    if (n == name) return doc;
  std::string known;
  for (const auto& [n, doc] : grades) known += (known.empty() ? "" : ", ") + n;
  fail(origin, "/grade", "unknown grade \"" + name + "\" (expected one of " + known + ")");
}

const char* to_string(Reference r) { return r == Reference::kPaper ? "paper" : "none"; }

const char* to_string(ClaimsFrom f) {
  switch (f) {
    case ClaimsFrom::kRequirements:
      return "requirements";
    case ClaimsFrom::kClaims:
      return "claims";
    case ClaimsFrom::kPaper:
      return "paper";
    case ClaimsFrom::kNone:
      break;
  }
  return "none";
}

namespace {

// One parser per section of the case; parse_case() calls them in file order, so the
// first bad key reported is the first in the file.

void parse_site(const JsonReader& r, Case& c) {
  namespace u = units;
  // Site. The inertial coarse alignment needs the gravity direction to move in i:
  // at a pole it stays on the earth axis (docs/conventions.md, Eq 14 degenerates).
  const double lat_deg = ranged_number(r, "/site/latitude_deg");
  if (std::abs(lat_deg) >= 89.9)
    r.fail("/site/latitude_deg",
           "|latitude| must be < 89.9 deg: at a pole the gravity direction does not move in "
           "the inertial frame and the coarse alignment (Eq 14-15) is singular");
  c.site.latitude_rad = lat_deg * u::deg;
  c.site.longitude_rad = ranged_number(r, "/site/longitude_deg") * u::deg;
  c.site.height_m = ranged_number(r, "/site/height_m");
  const std::string gm = choice(r, "/gravity/model", {"wgs84_somigliana", "constant"});
  c.gravity.kind =
      gm == "constant" ? GravityModel::Kind::kConstant : GravityModel::Kind::kWgs84Somigliana;
  c.gravity.constant_mps2 = ranged_number(r, "/gravity/constant_mps2");
}

TimingSpec parse_timing(const JsonReader& r) {
  TimingSpec t;
  // Timing.
  t.torque_period_s = ranged_number(r, "/timing/torque_period_s");
  t.filter_period_s = ranged_number(r, "/timing/filter_period_s");
  t.coarse_duration_s = ranged_number(r, "/timing/coarse_duration_s");
  t.total_duration_s = ranged_number(r, "/timing/total_duration_s");
  if (!is_multiple(t.filter_period_s, t.torque_period_s))
    r.fail("/timing/filter_period_s", "must be a multiple of the torque period");
  if (!is_multiple(t.coarse_duration_s, t.torque_period_s))
    r.fail("/timing/coarse_duration_s", "must be a multiple of the torque period");
  if (!(t.total_duration_s > t.coarse_duration_s))
    r.fail("/timing/total_duration_s", "must be longer than the coarse window");
  if (!is_multiple(t.total_duration_s - t.coarse_duration_s, t.filter_period_s))
    r.fail("/timing/total_duration_s",
           "the fine phase (total - coarse) must be a multiple of the filter period");
  if (t.total_duration_s / t.torque_period_s > 1e7)
    r.fail("/timing/total_duration_s", "more than 1e7 torque periods");
  return t;
}

InitialAttitudeSpec parse_initial_attitude(const JsonReader& r) {
  namespace u = units;
  InitialAttitudeSpec ia;
  // Initial attitude.
  ia.roll_center_rad = ranged_number(r, "/initial_attitude/roll_deg") * u::deg;
  ia.pitch_center_rad = ranged_number(r, "/initial_attitude/pitch_deg") * u::deg;
  ia.azimuth_center_rad = ranged_number(r, "/initial_attitude/azimuth_deg") * u::deg;
  ia.level_half_range_rad = ranged_number(r, "/initial_attitude/level_half_range_deg") * u::deg;
  ia.azimuth_half_range_rad = ranged_number(r, "/initial_attitude/azimuth_half_range_deg") * u::deg;
  return ia;
}

AccelerometerSpec parse_accelerometer(const JsonReader& r, const TimingSpec& t) {
  namespace u = units;
  AccelerometerSpec a;
  // Accelerometer (Eq 8-9).
  a.bias = term<3>(r, "/accelerometer/bias_ug", u::micro_g);
  a.scale_factor = term<3>(r, "/accelerometer/scale_factor_ppm", u::ppm);
  a.asymmetry = term<3>(r, "/accelerometer/asymmetry_ppm", u::ppm);
  a.misalignment = term<6>(r, "/accelerometer/misalignment_arcsec", u::arcsec);
  a.noise_enabled = boolean(r, "/accelerometer/noise/enabled");
  // Noise: a VRW, or a per-sample sigma with its bandwidth (sensor_noise.hpp).
  const double T = t.torque_period_s;
  if (r.has("/accelerometer/noise/vrw_ug_per_sqrt_hz")) {
    a.noise_form = NoiseForm::kDensity;
    a.noise_vrw =
        ranged_number(r, "/accelerometer/noise/vrw_ug_per_sqrt_hz") * u::micro_g_per_sqrt_hz;
    a.noise_bandwidth_hz = 1.0 / T;
    a.noise_sigma_mps2 = noise::sample_sigma_from_vrw(a.noise_vrw, T);
  } else {
    a.noise_form = NoiseForm::kSigmaBandwidth;
    a.noise_sigma_mps2 = ranged_number(r, "/accelerometer/noise/sigma_ug") * u::micro_g;
    a.noise_bandwidth_hz = bandwidth(r, "/accelerometer/noise", "vrw_ug_per_sqrt_hz");
    a.noise_vrw = noise::vrw_from_sample_sigma(a.noise_sigma_mps2, a.noise_bandwidth_hz);
  }
  a.sample = choice(r, "/accelerometer/sample", {"instantaneous", "period_mean"}) == "instantaneous"
                 ? SampleKind::kInstantaneous
                 : SampleKind::kPeriodMean;
  return a;
}

GyroSpec parse_gyro(const JsonReader& r, const TimingSpec& t) {
  namespace u = units;
  GyroSpec g;
  // Gyro (Eq 17) and torquer (Eq 16).
  g.drift_bias = term<3>(r, "/gyro/drift_bias_deg_per_h", u::deg_per_h);
  g.g_sensitive = term<9>(r, "/gyro/g_sensitive_deg_per_h_per_g", u::deg_per_h_per_g);
  g.cross_terms = term<9>(r, "/gyro/cross_terms_deg_per_h_per_g2", u::deg_per_h_per_g2);
  g.noise_enabled = boolean(r, "/gyro/noise/enabled");
  // Noise: an ARW, or a rate sigma with its bandwidth, held per torque period (sensor_noise.hpp).
  const double T = t.torque_period_s;
  if (r.has("/gyro/noise/arw_deg_per_sqrt_h")) {
    g.noise_form = NoiseForm::kDensity;
    g.noise_arw = ranged_number(r, "/gyro/noise/arw_deg_per_sqrt_h") * u::deg_per_sqrt_h;
    g.noise_bandwidth_hz = 1.0 / T;
    g.noise_sigma_rad_per_s = noise::held_rate_sigma_from_arw(g.noise_arw, T);
  } else {
    g.noise_form = NoiseForm::kSigmaBandwidth;
    const double sigma = ranged_number(r, "/gyro/noise/sigma_deg_per_h") * u::deg_per_h;
    g.noise_bandwidth_hz = bandwidth(r, "/gyro/noise", "arw_deg_per_sqrt_h");
    g.noise_arw = noise::arw_from_rate_sigma(sigma, g.noise_bandwidth_hz);
    g.noise_sigma_rad_per_s =
        noise::held_rate_sigma_from_rate_sigma(sigma, g.noise_bandwidth_hz, T);
  }
  g.torquer_misalignment = term<6>(r, "/gyro/torquer_misalignment_arcsec", u::arcsec);
  g.torquer_scale_factor = term<3>(r, "/gyro/torquer_scale_factor_ppm", u::ppm);
  return g;
}

CoarseSpec parse_coarse(const JsonReader& r, const TimingSpec& t, const Site& site) {
  namespace u = units;
  CoarseSpec cs;
  // Coarse.
  cs.solver = choice(r, "/coarse/solver", coarse_solver_ids());
  for (const char* key : {"/coarse/epoch_a_s", "/coarse/epoch_b_s"}) {
    const json& e = r.at(key);
    double v = -1.0;
    if (!e.is_null()) {
      v = ranged_number(r, key);
      if (v < t.torque_period_s || v > t.coarse_duration_s)
        r.fail(key, "must be in [" + fmt(t.torque_period_s) + ", " + fmt(t.coarse_duration_s) +
                        "] s (the coarse window), got " + fmt(v));
      if (!is_multiple(v, t.torque_period_s))
        r.fail(key, "must be a multiple of the torque period");
    }
    (std::string(key) == "/coarse/epoch_a_s" ? cs.epoch_a_s : cs.epoch_b_s) = v;
  }
  if (cs.epoch_a_s > 0 && cs.epoch_b_s > 0 && !(cs.epoch_b_s > cs.epoch_a_s))
    r.fail("/coarse/epoch_b_s", "must be later than /coarse/epoch_a_s");
  cs.stride = static_cast<int>(ranged_integer(r, "/coarse/stride"));
  cs.min_separation_rad = ranged_number(r, "/coarse/min_separation_arcsec") * u::arcsec;
  cs.history_step_s = ranged_number(r, "/coarse/history_step_s");
  if (!is_multiple(cs.history_step_s, t.torque_period_s))
    r.fail("/coarse/history_step_s", "must be a multiple of the torque period");
  // The gravity direction turns by about Omega_ie * window * cos(L) over the window.
  const double separation = kOmegaIe * t.coarse_duration_s * std::cos(site.latitude_rad);
  if (separation < cs.min_separation_rad)
    r.fail("/timing/coarse_duration_s",
           "coarse window too short: gravity turns only " + fmt(separation / u::arcsec) +
               " arcsec in i over it, below /coarse/min_separation_arcsec");
  return cs;
}

FineSpec parse_fine(const JsonReader& r) {
  FineSpec f;
  // Fine.
  // P0, Q, R: resolve_tuning() (tuning.cpp), once the sensors and the coarse spec are known.
  f.feedback_drift = boolean(r, "/fine/feedback_drift");
  f.feedback_sign = static_cast<int>(ranged_integer(r, "/fine/feedback_sign"));
  if (f.feedback_sign != 1 && f.feedback_sign != -1)
    r.fail("/fine/feedback_sign", "must be 1 or -1");
  return f;
}

/// Where an augmented block's prior comes from: the sensor term it estimates.
struct AugmentSource {
  AugmentKind kind;
  const char* term;  ///< its key in the case file
};
constexpr AugmentSource kAugmentSources[] = {
    {AugmentKind::kTorquerScaleFactor, "/gyro/torquer_scale_factor_ppm"},
    {AugmentKind::kTorquerMisalignment, "/gyro/torquer_misalignment_arcsec"},
    {AugmentKind::kGSensitiveDrift, "/gyro/g_sensitive_deg_per_h_per_g"},
    {AugmentKind::kDriftCrossTerms, "/gyro/cross_terms_deg_per_h_per_g2"},
    {AugmentKind::kAccScaleFactor, "/accelerometer/scale_factor_ppm"},
    {AugmentKind::kAccAsymmetry, "/accelerometer/asymmetry_ppm"},
    {AugmentKind::kAccMisalignment, "/accelerometer/misalignment_arcsec"},
};

template <int N>
AugmentSpec augment_from(AugmentKind kind, const RandomTerm<N>& t) {
  AugmentSpec a;
  a.kind = kind;
  a.truth_enabled = t.enabled;
  for (int i = 0; i < N; ++i) {
    a.x0.push_back(t.mean(i));
    a.sigma.push_back(t.sigma(i));
  }
  return a;
}

/// /fine/augment: each block's prior from its sensor term (a component of sigma 0 is held at
/// its mean: known exactly); the model needs instantaneous samples (fine_augmented.hpp).
void parse_augment(const JsonReader& r, Case& c) {
  const json& list = r.at("/fine/augment");
  if (!list.is_array()) r.fail("/fine/augment", "expected a list of block names");
  std::vector<std::string> names;
  for (const AugmentSource& s : kAugmentSources) names.emplace_back(to_string(s.kind));
  std::set<std::string> seen;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string p = json_child("/fine/augment", i);
    const std::string name = choice(r, p, names);
    if (!seen.insert(name).second) r.fail(p, "\"" + name + "\" is listed twice");
    const AugmentSource& src =
        kAugmentSources[std::find(names.begin(), names.end(), name) - names.begin()];
    const auto& a = c.accelerometer;
    const auto& g = c.gyro;
    AugmentSpec spec;
    switch (src.kind) {
      case AugmentKind::kTorquerScaleFactor:
        spec = augment_from(src.kind, g.torquer_scale_factor);
        break;
      case AugmentKind::kTorquerMisalignment:
        spec = augment_from(src.kind, g.torquer_misalignment);
        break;
      case AugmentKind::kGSensitiveDrift:
        spec = augment_from(src.kind, g.g_sensitive);
        break;
      case AugmentKind::kDriftCrossTerms:
        spec = augment_from(src.kind, g.cross_terms);
        break;
      case AugmentKind::kAccScaleFactor:
        spec = augment_from(src.kind, a.scale_factor);
        break;
      case AugmentKind::kAccAsymmetry:
        spec = augment_from(src.kind, a.asymmetry);
        break;
      case AugmentKind::kAccMisalignment:
        spec = augment_from(src.kind, a.misalignment);
        break;
    }
    spec.source = src.term;
    // A term off in the truth is estimated all the same, from its prior (the error budget
    // switches terms off under a fixed filter); tuning_warnings() says so.
    if (c.accelerometer.sample != SampleKind::kInstantaneous)
      r.fail(p, "the augmented filter needs instantaneous samples (/accelerometer/sample is " +
                    std::string(to_string(c.accelerometer.sample)) + ")");
    c.fine.augment.push_back(std::move(spec));
  }
}

TruthSpec parse_truth(const JsonReader& r) {
  TruthSpec tr;
  // Truth integrator.
  tr.integrator = choice(r, "/truth/integrator", {"factored", "direct"}) == "factored"
                      ? TruthIntegrator::kFactored
                      : TruthIntegrator::kDirect;
  tr.rtol = ranged_number(r, "/truth/rtol");
  tr.atol_rad = ranged_number(r, "/truth/atol_rad");
  tr.max_steps = ranged_integer(r, "/truth/max_steps");
  return tr;
}

MonteCarloSpec parse_monte_carlo(const JsonReader& r) {
  MonteCarloSpec mc;
  // Monte Carlo.
  mc.seed = r.uint64("/monte_carlo/seed");
  mc.runs = static_cast<int>(ranged_integer(r, "/monte_carlo/runs"));
  mc.failed_run_allowance = ranged_number(r, "/monte_carlo/failed_run_allowance");
  return mc;
}

/// The end of a claim's phase (s): the coarse window's end, or the end of the run. The
/// time a claim is judged at when it gives none.
double phase_end_s(const std::string& phase, const TimingSpec& t) {
  return phase == "coarse" ? t.coarse_duration_s : t.total_duration_s;
}

/// Why a claim cannot be judged at its time, or "" when it can. A claim is judged at the
/// last epoch of its phase at or before by_time_s: one must exist, inside its phase.
std::string claim_time_problem(const Claim& cl, const TimingSpec& t, const Timeline& tl) {
  if (cl.phase == "coarse" && cl.by_time_s > t.coarse_duration_s + 1e-9)
    return "a coarse claim must fall inside the coarse window (" + fmt(t.coarse_duration_s) +
           " s), got " + fmt(cl.by_time_s) + " s";
  const double first = cl.phase == "coarse" ? tl.t(tl.history_step) : tl.fine_epoch_time(1);
  if (cl.by_time_s < first - 1e-9 &&
      !(cl.phase == "coarse" && cl.by_time_s >= t.coarse_duration_s - 1e-9))
    return "before the first " + cl.phase + " epoch (" + fmt(first) +
           " s): there is nothing to judge the claim on";
  if (cl.by_time_s > t.total_duration_s + 1e-9)
    return "beyond the end of the run (" + fmt(t.total_duration_s) + " s), got " +
           fmt(cl.by_time_s) + " s";
  return "";
}

/// One entry of a claims list at `p` (the case's /claims, or the paper's data file); a
/// by_time_s absent or null is the end of the phase.
Claim parse_claim_entry(const JsonReader& r, const std::string& p, const TimingSpec& t) {
  namespace u = units;
  check_keys(r, r.at(p), p, {"id", "phase", "quantity", "bound_arcsec", "by_time_s", "source"});
  Claim cl;
  cl.id = text(r, p + "/id");
  cl.phase = choice(r, p + "/phase", {"coarse", "fine"});
  cl.quantity = choice(r, p + "/quantity", {"level", "azimuth"});
  cl.bound_rad = ranged_number(r, p + "/bound_arcsec", "/claims/*/bound_arcsec") * u::arcsec;
  const bool timed = r.has(p + "/by_time_s") && !r.at(p + "/by_time_s").is_null();
  cl.by_time_s =
      timed ? ranged_number(r, p + "/by_time_s", "/claims/*/by_time_s") : phase_end_s(cl.phase, t);
  if (r.has(p + "/source")) cl.source = text(r, p + "/source");
  return cl;
}

/// The case's explicit /claims list (the expert form).
std::vector<Claim> parse_claim_list(const JsonReader& r, const TimingSpec& t, const Timeline& tl) {
  std::vector<Claim> out;
  const json& claims = r.at("/claims");
  if (!claims.is_array()) r.fail("/claims", "expected a list");
  for (std::size_t i = 0; i < claims.size(); ++i) {
    const std::string p = "/claims/" + std::to_string(i);
    Claim cl = parse_claim_entry(r, p, t);
    const std::string problem = claim_time_problem(cl, t, tl);
    if (!problem.empty()) r.fail(p + "/by_time_s", problem);
    out.push_back(std::move(cl));
  }
  return out;
}

/// The user's requirement block: one claim per non-null bound (ids <phase>_<quantity>,
/// source "requirements"), judged at the phase's by_time_s or, when it is null, at the end
/// of the phase. `given` names the first bound given ("" when none).
std::vector<Claim> parse_requirements(const JsonReader& r, const TimingSpec& t, const Timeline& tl,
                                      RequirementsSpec* spec, std::string* given) {
  namespace u = units;
  std::vector<Claim> out;
  for (const std::string phase : {"coarse", "fine"}) {
    const std::string base = "/requirements/" + phase;
    auto is_set = [&](const std::string& key) {
      return r.has(base + "/" + key) && !r.at(base + "/" + key).is_null();
    };
    std::vector<std::pair<std::string, double>> bounds;
    for (const std::string quantity : {"level", "azimuth"}) {
      const std::string key = base + "/" + quantity + "_arcsec";
      if (!is_set(quantity + "_arcsec")) continue;
      bounds.push_back({quantity, ranged_number(r, key) * u::arcsec});
      if (given->empty()) *given = key;
    }
    double by = phase_end_s(phase, t);
    if (is_set("by_time_s")) {
      by = ranged_number(r, base + "/by_time_s");
      if (bounds.empty())
        r.fail(base + "/by_time_s", "a time without a bound: give " + base + "/level_arcsec or " +
                                        base + "/azimuth_arcsec, or leave the time null");
    }
    for (const auto& [quantity, bound] : bounds) {
      Claim cl;
      cl.id = phase + "_" + quantity;
      cl.phase = phase;
      cl.quantity = quantity;
      cl.bound_rad = bound;
      cl.by_time_s = by;
      cl.source = "requirements";
      const std::string problem = claim_time_problem(cl, t, tl);
      if (!problem.empty()) r.fail(base + "/by_time_s", problem);
      out.push_back(std::move(cl));
    }
  }
  spec->accept_inconsistent_filter = boolean(r, "/requirements/accept_inconsistent_filter");
  return out;
}

/// The paper's four claims (src/data/paper_claims.json, compiled in), for a case with
/// "reference": "paper" that states none of its own. Their times are the paper's (10 s,
/// 480 s): a case too short for them is bad input naming /reference.
std::vector<Claim> paper_claims(const JsonReader& r, const TimingSpec& t, const Timeline& tl) {
  static const json doc = json::parse(kPaperClaimsJson);
  const JsonReader paper(doc, "src/data/paper_claims.json");
  std::vector<Claim> out;
  for (std::size_t i = 0; i < paper.size("/claims"); ++i) {
    Claim cl = parse_claim_entry(paper, json_child("/claims", i), t);
    const std::string problem = claim_time_problem(cl, t, tl);
    if (!problem.empty())
      r.fail("/reference", "the paper's claim " + cl.id + " is judged at " + fmt(cl.by_time_s) +
                               " s: " + problem +
                               "; a case of another length states its own /requirements");
    out.push_back(std::move(cl));
  }
  return out;
}

/// The claims of the case: /requirements, or an explicit /claims list (never both), or
/// for "reference": "paper" with neither the paper's claims; else none.
void parse_claims(const JsonReader& r, Case& c) {
  const Timeline tl = c.timeline();
  c.reference =
      choice(r, "/reference", {"none", "paper"}) == "paper" ? Reference::kPaper : Reference::kNone;
  std::string given;
  std::vector<Claim> required = parse_requirements(r, c.timing, tl, &c.requirements, &given);
  if (!r.at("/claims").is_null()) {
    if (!given.empty())
      r.fail("/claims", "an explicit claims list and the requirement " + given +
                            " cannot both be given: state the bounds in /requirements, or "
                            "every claim in /claims");
    c.claims = parse_claim_list(r, c.timing, tl);
    c.claims_from = ClaimsFrom::kClaims;
  } else if (!required.empty()) {
    c.claims = std::move(required);
    c.claims_from = ClaimsFrom::kRequirements;
  } else if (c.reference == Reference::kPaper) {
    c.claims = paper_claims(r, c.timing, tl);
    c.claims_from = ClaimsFrom::kPaper;
  } else {
    c.claims_from = ClaimsFrom::kNone;
  }
}

json parse_ledger(const JsonReader& r) {
  // Ledger.
  const json& ledger = r.at("/assumptions");
  if (!ledger.is_array()) r.fail("/assumptions", "expected a list");
  for (std::size_t i = 0; i < ledger.size(); ++i) {
    const std::string p = "/assumptions/" + std::to_string(i);
    check_keys(r, ledger[i], p, {"parameter", "value", "reason"});
    for (const char* k : {"/parameter", "/reason"}) (void)text(r, p + k);
    if (!ledger[i].contains("value")) r.fail(p + "/value", "missing required field");
  }
  return ledger;
}

}  // namespace

Case parse_case(const json& doc, const std::string& origin) {
  json merged = case_defaults();
  // A grade preset first (its sensor sections), then the file, term by term.
  if (doc.is_object() && doc.contains("grade") && !doc.at("grade").is_null()) {
    const json& g = doc.at("grade");
    if (!g.is_string()) fail(origin, "/grade", "expected a grade name (a string) or null");
    const std::string name = g.get<std::string>();
    const json& grade = grade_document(name, origin);
    merge_into(merged, {{"accelerometer", grade.at("accelerometer")}, {"gyro", grade.at("gyro")}},
               "", "grade " + name + " (cases/grades/" + name + ".json)");
  }
  merge_into(merged, doc, "", origin);
  const JsonReader r(merged, origin);
  Case c;
  c.echo = merged;

  if (text(r, "/schema") != "platalign-case/1")
    r.fail("/schema",
           "unsupported schema \"" + text(r, "/schema") + "\" (expected platalign-case/1)");
  c.name = text(r, "/name");
  if (!is_safe_name(c.name))
    r.fail("/name",
           "must be one safe path component (it names the output folder): 1 to 100 "
           "characters of A-Z a-z 0-9 . _ -, not starting with '-', not \".\" or \"..\"");
  c.description = text(r, "/description");
  if (!r.at("/grade").is_null()) c.grade = r.text("/grade");
  parse_site(r, c);
  c.timing = parse_timing(r);
  c.initial_attitude = parse_initial_attitude(r);
  c.accelerometer = parse_accelerometer(r, c.timing);
  c.gyro = parse_gyro(r, c.timing);
  c.coarse_schedule = parse_schedule(r, "/schedule/coarse", c.timing.torque_period_s);
  c.fine_schedule = parse_schedule(r, "/schedule/fine", c.timing.torque_period_s);
  c.coarse = parse_coarse(r, c.timing, c.site);
  c.fine = parse_fine(r);
  resolve_tuning(r, c);
  parse_augment(r, c);
  c.truth = parse_truth(r);
  c.monte_carlo = parse_monte_carlo(r);
  parse_claims(r, c);
  c.assumptions = parse_ledger(r);
  c.commands.resize(c.torque_periods());
  for (int k = 1; k <= c.torque_periods(); ++k) c.commands[k - 1] = c.command_for_period(k);
  return c;
}

Case load_case(const std::string& path) {
  const JsonReader file = load_json_file(path, "case file");
  return parse_case(file.doc(), path);
}

}  // namespace platalign
