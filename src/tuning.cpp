#include "tuning.hpp"

#include <algorithm>
#include <cmath>

#include "case_ranges.hpp"
#include "io/format.hpp"
#include "predictions.hpp"
#include "units.hpp"

namespace platalign {

namespace {

std::string fmt(double v) { return format_number(v, 4); }

/// One tuning value: read the file's number, or take the derived one; compare.
class Resolver {
 public:
  Resolver(const JsonReader& r, Case& c) : r_(r), c_(c) {}

  /// `key` (a scalar) or component `i` of the vector `key`; `derived_si` what the sensor
  /// model gives; `unit_si` one file unit in SI. Returns the value used, SI.
  double value(const std::string& key, int i, const char* unit, double unit_si, double derived_si,
               const std::string& basis, bool comparable = true) {
    const std::string path = i < 0 ? key : json_child(key, static_cast<std::size_t>(i));
    const nlohmann::json& j = r_.at(key);
    const nlohmann::json& v = i < 0 || !j.is_array() ? j : j.at(static_cast<std::size_t>(i));
    TuningEntry e;
    e.key = path;
    e.unit = unit;
    e.truth_model = derived_si / unit_si;
    e.basis = basis;
    if (v.is_string()) {
      if (v.get<std::string>() != kFromSensors)
        r_.fail(path, "expected a number or \"from_sensors\"");
      e.from_sensors = true;
      e.used = e.truth_model;
      const FieldRange& range = case_range(key);
      if (range.lo_open && !(derived_si > 0.0))
        r_.fail(path, "from_sensors gives 0 here (" + basis +
                          " is zero in this case's sensor model): give a value");
      if (derived_si > 0.0 && !(derived_si / unit_si <= range.hi))
        r_.fail(path, "from_sensors gives " + fmt(derived_si / unit_si) + " " + unit + " (" +
                          basis + "), above the range of the key (" + fmt(range.hi) + " " + unit +
                          ": " + range.reason + "); give a value to run anyway");
    } else {
      e.used = i < 0 ? ranged_number(r_, path) : ranged_number(r_, path, key);
      if (comparable) e.warning = disagreement(e);
    }
    c_.tuning.push_back(e);
    return e.used * unit_si;
  }

 private:
  static std::string disagreement(const TuningEntry& e) {
    const std::string used = fmt(e.used) + " " + e.unit;
    const std::string model = fmt(e.truth_model) + " " + e.unit;
    if (e.truth_model == 0.0 && e.used == 0.0) return "";
    if (e.truth_model == 0.0)
      return e.key + " = " + used + " where the truth model has none (" + e.basis +
             "): the filter is pessimistic";
    if (e.used == 0.0)
      return e.key + " = 0 where the truth model has " + model + " (" + e.basis +
             "): the filter is over-confident";
    const double ratio = e.used / e.truth_model;
    if (ratio > kTuningWarningFactor)
      return e.key + " = " + used + " is " + fmt(ratio) + " x the truth model's " + model + " (" +
             e.basis + "): the filter is pessimistic";
    if (ratio < 1.0 / kTuningWarningFactor)
      return e.key + " = " + used + " is 1/" + fmt(1.0 / ratio) + " of the truth model's " + model +
             " (" + e.basis + "): the filter is over-confident";
    return "";
  }

  const JsonReader& r_;
  Case& c_;
};

/// rms of a per-run random constant: sqrt(mean^2 + sigma^2), 0 when switched off.
template <int N>
double rms(const RandomTerm<N>& t, int i) {
  return t.enabled ? std::hypot(t.mean(i), t.sigma(i)) : 0.0;
}

}  // namespace

void resolve_tuning(const JsonReader& r, Case& c) {
  namespace u = units;
  const CoarsePredictions p = predict_coarse(c);
  const std::string at = " at " + fmt(c.site.latitude_rad / u::deg) + " deg latitude";
  Resolver res(r, c);
  FineSpec& f = c.fine;
  // The paper solver's nearest rotation of N M^-1 adds a level error about N that the
  // first-order prediction does not contain (68" against 10.3" 3-sigma in the baseline,
  // where TRIAD and optimal give 10.4"): its level is not compared.
  const bool level_predicted = c.coarse.solver != "paper";
  f.P0_level_sigma_rad = res.value(
      "/fine/P0/level_sigma_arcsec", -1, "arcsec", u::arcsec, p.level_sigma_rad,
      "the " + c.coarse.solver + " coarse solution's level 1-sigma" + at +
          ": horizontal bias / g and the samples' noise" +
          (level_predicted ? ""
                           : " (first order only: the paper solver's nearest rotation adds a "
                             "level error about N that this does not contain; not compared)"),
      level_predicted);
  f.P0_azimuth_sigma_rad = res.value(
      "/fine/P0/azimuth_sigma_arcsec", -1, "arcsec", u::arcsec, p.azimuth_sigma_rad,
      "the " + c.coarse.solver + " coarse solution's azimuth 1-sigma" + at +
          ": east drift / (Omega_ie cos L), the samples' noise and the gyro's random walk across "
          "the arc");
  for (int i = 0; i < 3; ++i)
    f.P0_drift_sigma_rad_per_s(i) =
        res.value("/fine/P0/drift_sigma_deg_per_h", i, "deg/h", u::deg_per_h,
                  rms(c.gyro.drift_bias, i), "the gyro drift bias, rms of mean and sigma");
  for (int i = 0; i < 3; ++i)
    f.P0_acc_bias_sigma_mps2(i) =
        res.value("/fine/P0/acc_bias_sigma_ug", i, "ug", u::micro_g, rms(c.accelerometer.bias, i),
                  "the accelerometer bias, rms of mean and sigma");
  f.Q_gyro_noise_sigma_rad_per_s =
      res.value("/fine/Q/gyro_noise_sigma_deg_per_h", -1, "deg/h", u::deg_per_h,
                c.gyro.noise_enabled ? c.gyro.noise_sigma_rad_per_s : 0.0,
                "the gyro rate noise held over each torque period, ARW / sqrt(torque period)");
  f.Q_drift_rw_psd = res.value("/fine/Q/drift_rw_psd_deg2_per_h2_per_s", -1, "(deg/h)^2/s",
                               u::deg_per_h * u::deg_per_h, 0.0,
                               "a drift random walk; the truth's drift is constant in a run");
  f.Q_acc_bias_rw_psd =
      res.value("/fine/Q/acc_bias_rw_psd_ug2_per_s", -1, "ug^2/s", u::micro_g * u::micro_g, 0.0,
                "a bias random walk; the truth's bias is constant in a run");
  f.R_sigma_mps2 = res.value("/fine/R/sigma_ug", -1, "ug", u::micro_g,
                             c.accelerometer.noise_enabled ? c.accelerometer.noise_sigma_mps2 : 0.0,
                             "the accelerometer noise per sample");
}

std::vector<std::string> unmodelled_terms(const Case& c) {
  std::vector<std::string> out;
  const auto& a = c.accelerometer;
  const auto& g = c.gyro;
  auto add = [&](bool on, const char* key) {
    for (const AugmentSpec& aug : c.fine.augment)
      if (aug.source == key) return;  // estimated by the augmented filter
    if (on) out.emplace_back(key);
  };
  add(a.scale_factor.enabled, "/accelerometer/scale_factor_ppm");
  add(a.asymmetry.enabled, "/accelerometer/asymmetry_ppm");
  add(a.misalignment.enabled, "/accelerometer/misalignment_arcsec");
  add(g.g_sensitive.enabled, "/gyro/g_sensitive_deg_per_h_per_g");
  add(g.cross_terms.enabled, "/gyro/cross_terms_deg_per_h_per_g2");
  add(g.torquer_misalignment.enabled, "/gyro/torquer_misalignment_arcsec");
  add(g.torquer_scale_factor.enabled, "/gyro/torquer_scale_factor_ppm");
  return out;
}

std::vector<std::string> tuning_warnings(const Case& c) {
  std::vector<std::string> out;
  for (const TuningEntry& e : c.tuning)
    if (!e.warning.empty()) out.push_back(e.warning);
  for (const std::string& key : unmodelled_terms(c))
    out.push_back(key +
                  " is enabled in the truth model and not in the filter's state: the filter "
                  "cannot be consistent with it (see the NEES)");
  // The augmented filter's first-order model (docs/algorithm.md §11) drops the products of
  // phi with a sensor error and of two sensor errors. Measured on full_error_model_augmented
  // (|mean| + 3 sigma of a block times the largest command, over a filter period): its own
  // torquer misalignment, 1.6", keeps the NEES in band at the end; a 100 ppm torquer scale
  // mean, 2.8", does not (NEES 55 against [45.3, 50.8] at 50 runs); so a warning above 2",
  // and when two accelerometer blocks' product with g exceeds a tenth of the sample noise.
  double max_rate = 0.0;
  for (const Vec3& w : c.commands) max_rate = std::max(max_rate, w.cwiseAbs().maxCoeff());
  const double g = c.gravity.magnitude(c.site);
  std::vector<double> acc_extent;
  for (const AugmentSpec& aug : c.fine.augment) {
    double extent = 0.0;
    for (std::size_t i = 0; i < aug.sigma.size(); ++i)
      extent = std::max(extent, std::abs(aug.x0[i]) + 3.0 * aug.sigma[i]);
    const bool torquer = aug.kind == AugmentKind::kTorquerScaleFactor ||
                         aug.kind == AugmentKind::kTorquerMisalignment;
    const bool g_terms =
        aug.kind == AugmentKind::kGSensitiveDrift || aug.kind == AugmentKind::kDriftCrossTerms;
    const double rate = torquer   ? extent * max_rate
                        : g_terms ? extent * (aug.kind == AugmentKind::kGSensitiveDrift ? g : g * g)
                                  : 0.0;
    if (rate * c.timing.filter_period_s > 2.0 * units::arcsec)
      out.push_back(aug.source + ": |mean| + 3 sigma turns the computed frame by " +
                    format_number(rate * c.timing.filter_period_s / units::arcsec, 3) +
                    "\" per filter period, beyond the augmented filter's first-order model "
                    "(~2\"; its estimates are not fed back into the frame): expect the NEES "
                    "out of its band");
    if (!torquer && !g_terms) acc_extent.push_back(extent);
  }
  std::sort(acc_extent.rbegin(), acc_extent.rend());
  if (acc_extent.size() >= 2 && acc_extent[0] * acc_extent[1] * g > 0.1 * c.fine.R_sigma_mps2)
    out.push_back(
        "/fine/augment: the two largest accelerometer blocks' |mean| + 3 sigma times g "
        "is " +
        format_number(acc_extent[0] * acc_extent[1] * g / units::micro_g, 3) +
        " ug, above a tenth of R (products of two sensor errors are not in the "
        "augmented filter's first-order model): expect the NEES out of its band");
  for (const AugmentSpec& aug : c.fine.augment)
    if (!aug.truth_enabled)
      out.push_back(aug.source +
                    " is off in the truth model and estimated by the filter (/fine/augment, prior "
                    "from its mean and sigma): the filter is told of an error that is not there");
  return out;
}

}  // namespace platalign
