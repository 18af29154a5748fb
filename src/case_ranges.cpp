#include "case_ranges.hpp"

#include <array>
#include <stdexcept>

#include "io/format.hpp"
#include "io/json_reader.hpp"

namespace platalign {

namespace {

constexpr bool kOpen = true;     // lo excluded
constexpr bool kClosed = false;  // lo included
constexpr bool kInt = true;
constexpr bool kReal = false;

// Bounds are generous for any real platform: a value outside is a typo or a unit
// mistake, never a sensor. Errors are bounded by the coarsest MEMS grade with margin;
// rates by what a torquer can command; times by one day of alignment.
const std::array kRanges = std::to_array<FieldRange>({
    {"/site/latitude_deg", -90, 90, kClosed, kReal, "deg", "geodetic latitude",
     "latitude within ±89.9: at a pole the coarse alignment (Eq 14-15) is singular"},
    {"/site/longitude_deg", -180, 360, kClosed, kReal, "deg", "either convention, east positive",
     ""},
    {"/site/height_m", -1000, 50000, kClosed, kReal, "m",
     "Dead Sea shore to balloon altitude; the gravity model is a near-surface one", ""},
    {"/gravity/constant_mps2", 9.7, 9.9, kClosed, kReal, "m/s^2",
     "surface gravity on the earth is 9.78 to 9.83 m/s^2; the constant model stands in for it", ""},
    {"/timing/torque_period_s", 1e-4, 10, kClosed, kReal, "s",
     "a 10 kHz torque loop is faster than any platform's; beyond 10 s the platform is not held",
     ""},
    {"/timing/filter_period_s", 1e-4, 600, kClosed, kReal, "s",
     "a Kalman update at least every 10 minutes", "a multiple of the torque period"},
    {"/timing/coarse_duration_s", 0, 86400, kOpen, kReal, "s",
     "an alignment takes minutes; one day bounds any plausible one",
     "a multiple of the torque period; long enough for /coarse/min_separation_arcsec"},
    {"/timing/total_duration_s", 0, 86400, kOpen, kReal, "s",
     "an alignment takes minutes; one day bounds any plausible one",
     "longer than the coarse window; the fine phase a multiple of the filter period; at "
     "most 1e7 torque periods"},
    {"/initial_attitude/roll_deg", -180, 180, kClosed, kReal, "deg", "an Euler angle", ""},
    {"/initial_attitude/pitch_deg", -90, 90, kClosed, kReal, "deg", "an Euler angle", ""},
    {"/initial_attitude/azimuth_deg", -180, 360, kClosed, kReal, "deg",
     "an Euler angle, either convention", ""},
    {"/initial_attitude/level_half_range_deg", 0, 90, kClosed, kReal, "deg",
     "a dispersion of roll and pitch", ""},
    {"/initial_attitude/azimuth_half_range_deg", 0, 180, kClosed, kReal, "deg",
     "180 deg: azimuth unknown", ""},
    {"/accelerometer/bias_ug/mean", -1e5, 1e5, kClosed, kReal, "ug",
     "0.1 g: the coarsest MEMS accelerometer has tens of mg", ""},
    {"/accelerometer/bias_ug/sigma", 0, 1e5, kClosed, kReal, "ug",
     "0.1 g: the coarsest MEMS accelerometer has tens of mg", ""},
    {"/accelerometer/bias_ug/three_sigma", 0, 3e5, kClosed, kReal, "ug", "3 x the range of sigma",
     "instead of sigma: exactly one of sigma, three_sigma"},
    {"/accelerometer/scale_factor_ppm/mean", -1e5, 1e5, kClosed, kReal, "ppm",
     "10 %: a worse scale factor is a broken sensor", ""},
    {"/accelerometer/scale_factor_ppm/sigma", 0, 1e5, kClosed, kReal, "ppm",
     "10 %: a worse scale factor is a broken sensor", ""},
    {"/accelerometer/scale_factor_ppm/three_sigma", 0, 3e5, kClosed, kReal, "ppm",
     "3 x the range of sigma", "instead of sigma: exactly one of sigma, three_sigma"},
    {"/accelerometer/asymmetry_ppm/mean", -1e5, 1e5, kClosed, kReal, "ppm",
     "10 %: a worse asymmetry is a broken sensor", ""},
    {"/accelerometer/asymmetry_ppm/sigma", 0, 1e5, kClosed, kReal, "ppm",
     "10 %: a worse asymmetry is a broken sensor", ""},
    {"/accelerometer/asymmetry_ppm/three_sigma", 0, 3e5, kClosed, kReal, "ppm",
     "3 x the range of sigma", "instead of sigma: exactly one of sigma, three_sigma"},
    {"/accelerometer/misalignment_arcsec/mean", -3600, 3600, kClosed, kReal, "arcsec",
     "1 deg: the model I + E is first order in small angles; mountings are arcsec to arcmin", ""},
    {"/accelerometer/misalignment_arcsec/sigma", 0, 3600, kClosed, kReal, "arcsec",
     "1 deg: the model I + E is first order in small angles; mountings are arcsec to arcmin", ""},
    {"/accelerometer/misalignment_arcsec/three_sigma", 0, 10800, kClosed, kReal, "arcsec",
     "3 x the range of sigma", "instead of sigma: exactly one of sigma, three_sigma"},
    {"/accelerometer/noise/sigma_ug", 0, 1e5, kClosed, kReal, "ug",
     "0.1 g per sample: above the noise of any accelerometer",
     "the per-sample sigma, with bandwidth_hz; or give vrw_ug_per_sqrt_hz instead"},
    {"/accelerometer/noise/bandwidth_hz", 0, 1e6, kOpen, kReal, "Hz",
     "the noise bandwidth the sigma is quoted in; 1 MHz is above any accelerometer's",
     "required with sigma_ug"},
    {"/accelerometer/noise/vrw_ug_per_sqrt_hz", 0, 1e5, kClosed, kReal, "ug/sqrt(Hz)",
     "0.1 g/sqrt(Hz): above the noise density of any accelerometer",
     "instead of sigma_ug with bandwidth_hz; per sample: VRW / sqrt(torque period)"},
    {"/gyro/drift_bias_deg_per_h/mean", -3600, 3600, kClosed, kReal, "deg/h",
     "1 deg/s: above the bias of consumer MEMS gyros (hundreds of deg/h)", ""},
    {"/gyro/drift_bias_deg_per_h/sigma", 0, 3600, kClosed, kReal, "deg/h",
     "1 deg/s: above the bias of consumer MEMS gyros (hundreds of deg/h)", ""},
    {"/gyro/drift_bias_deg_per_h/three_sigma", 0, 10800, kClosed, kReal, "deg/h",
     "3 x the range of sigma", "instead of sigma: exactly one of sigma, three_sigma"},
    {"/gyro/g_sensitive_deg_per_h_per_g/mean", -3600, 3600, kClosed, kReal, "deg/h/g",
     "1 deg/s per g: above the g-sensitivity of MEMS gyros (about 0.1 deg/s/g)", ""},
    {"/gyro/g_sensitive_deg_per_h_per_g/sigma", 0, 3600, kClosed, kReal, "deg/h/g",
     "1 deg/s per g: above the g-sensitivity of MEMS gyros (about 0.1 deg/s/g)", ""},
    {"/gyro/g_sensitive_deg_per_h_per_g/three_sigma", 0, 10800, kClosed, kReal, "deg/h/g",
     "3 x the range of sigma", "instead of sigma: exactly one of sigma, three_sigma"},
    {"/gyro/cross_terms_deg_per_h_per_g2/mean", -3600, 3600, kClosed, kReal, "deg/h/g^2",
     "1 deg/s per g^2: g^2-sensitivity is below the g-sensitivity of any gyro", ""},
    {"/gyro/cross_terms_deg_per_h_per_g2/sigma", 0, 3600, kClosed, kReal, "deg/h/g^2",
     "1 deg/s per g^2: g^2-sensitivity is below the g-sensitivity of any gyro", ""},
    {"/gyro/cross_terms_deg_per_h_per_g2/three_sigma", 0, 10800, kClosed, kReal, "deg/h/g^2",
     "3 x the range of sigma", "instead of sigma: exactly one of sigma, three_sigma"},
    {"/gyro/noise/sigma_deg_per_h", 0, 3600, kClosed, kReal, "deg/h",
     "1 deg/s rms: above the noise of any rate gyro",
     "the rate sigma, with bandwidth_hz; or give arw_deg_per_sqrt_h instead"},
    {"/gyro/noise/bandwidth_hz", 0, 1e6, kOpen, kReal, "Hz",
     "the noise bandwidth the sigma is quoted in; 1 MHz is above any gyro's",
     "required with sigma_deg_per_h; held per torque period T: sigma / sqrt(bandwidth T)"},
    {"/gyro/noise/arw_deg_per_sqrt_h", 0, 60, kClosed, kReal, "deg/sqrt(h)",
     "60 deg/sqrt(h) (1 deg/s/sqrt(Hz)): above the angle random walk of any gyro",
     "instead of sigma_deg_per_h with bandwidth_hz; held per torque period: ARW / sqrt(T)"},
    {"/gyro/torquer_misalignment_arcsec/mean", -3600, 3600, kClosed, kReal, "arcsec",
     "1 deg: the model I + E is first order in small angles", ""},
    {"/gyro/torquer_misalignment_arcsec/sigma", 0, 3600, kClosed, kReal, "arcsec",
     "1 deg: the model I + E is first order in small angles", ""},
    {"/gyro/torquer_misalignment_arcsec/three_sigma", 0, 10800, kClosed, kReal, "arcsec",
     "3 x the range of sigma", "instead of sigma: exactly one of sigma, three_sigma"},
    {"/gyro/torquer_scale_factor_ppm/mean", -1e5, 1e5, kClosed, kReal, "ppm",
     "10 %: a worse torquer scale factor is a broken loop", ""},
    {"/gyro/torquer_scale_factor_ppm/sigma", 0, 1e5, kClosed, kReal, "ppm",
     "10 %: a worse torquer scale factor is a broken loop", ""},
    {"/gyro/torquer_scale_factor_ppm/three_sigma", 0, 3e5, kClosed, kReal, "ppm",
     "3 x the range of sigma", "instead of sigma: exactly one of sigma, three_sigma"},
    {"/schedule/*/rate_deg_per_s", 0, 1000, kOpen, kReal, "deg/s",
     "well above any platform torquer (tens of deg/s); single_axis and multi_axis", ""},
    {"/schedule/*/segment_s", 0, 86400, kOpen, kReal, "s", "one day bounds any alignment",
     "a multiple of the torque period"},
    {"/schedule/*/segments/*/duration_s", 0, 86400, kOpen, kReal, "s",
     "one day bounds any alignment", "a multiple of the torque period"},
    {"/schedule/*/segments/*/rate_deg_per_s", -1000, 1000, kClosed, kReal, "deg/s",
     "well above any platform torquer (tens of deg/s); each component, or the rate along "
     "the axis",
     ""},
    {"/coarse/epoch_a_s", 0, 86400, kOpen, kReal, "s", "a time in the coarse window",
     "null, or a multiple of the torque period in [torque period, coarse duration]"},
    {"/coarse/epoch_b_s", 0, 86400, kOpen, kReal, "s", "a time in the coarse window",
     "null, or a multiple of the torque period in [torque period, coarse duration], "
     "later than epoch_a_s"},
    {"/coarse/stride", 1, 1e7, kClosed, kInt, "1", "a window has at most 1e7 samples", ""},
    {"/coarse/min_separation_arcsec", 0, 648000, kOpen, kReal, "arcsec",
     "180 deg, the largest angle between two directions", ""},
    {"/coarse/history_step_s", 0, 86400, kOpen, kReal, "s", "one day bounds any alignment",
     "a multiple of the torque period"},
    {"/fine/P0/level_sigma_arcsec", 0, 36000, kOpen, kReal, "arcsec",
     "10 deg: the filter's attitude error model is small-angle", ""},
    {"/fine/P0/azimuth_sigma_arcsec", 0, 36000, kOpen, kReal, "arcsec",
     "10 deg: the filter's attitude error model is small-angle", ""},
    {"/fine/P0/drift_sigma_deg_per_h", 0, 3600, kClosed, kReal, "deg/h",
     "as /gyro/drift_bias_deg_per_h", ""},
    {"/fine/P0/acc_bias_sigma_ug", 0, 1e5, kClosed, kReal, "ug", "as /accelerometer/bias_ug", ""},
    {"/fine/Q/gyro_noise_sigma_deg_per_h", 0, 3600, kClosed, kReal, "deg/h",
     "as /gyro/noise/sigma_deg_per_h", ""},
    {"/fine/Q/drift_rw_psd_deg2_per_h2_per_s", 0, 3600, kClosed, kReal, "(deg/h)^2/s",
     "the drift walks by 3600 deg/h in an hour", ""},
    {"/fine/Q/acc_bias_rw_psd_ug2_per_s", 0, 1e6, kClosed, kReal, "ug^2/s",
     "the bias walks by 6e4 ug in an hour", ""},
    {"/fine/R/sigma_ug", 0, 1e5, kOpen, kReal, "ug", "as /accelerometer/noise/sigma_ug", ""},
    {"/fine/feedback_sign", -1, 1, kClosed, kInt, "1", "a sign (diagnostic)", "1 or -1"},
    {"/truth/rtol", 1e-15, 1e-3, kClosed, kReal, "1",
     "below 1e-15 is below double precision; above 1e-3 the truth is no reference", ""},
    {"/truth/atol_rad", 1e-20, 1e-3, kClosed, kReal, "rad",
     "the error allowed on the attitude residual; 1e-3 rad is 200 arcsec", ""},
    {"/truth/max_steps", 1, 1e9, kClosed, kInt, "steps",
     "the total step budget of one run's truth integration, all solves together (about "
     "10 per torque period for the direct integrator); 1e9 steps are hours of CPU",
     ""},
    {"/monte_carlo/runs", 1, 1e7, kClosed, kInt, "runs", "a statistic needs no more",
     "the Monte Carlo's estimated memory must fit the limit (below)"},
    {"/monte_carlo/failed_run_allowance", 0, 1, kClosed, kReal, "fraction of runs",
     "a fraction; 0 = no failed run is tolerated", "more failed runs than this fail every claim"},
    {"/requirements/coarse/level_arcsec", 0, 648000, kOpen, kReal, "arcsec",
     "a 3-sigma bound; 180 deg, the largest attitude error", "null: no coarse level requirement"},
    {"/requirements/coarse/azimuth_arcsec", 0, 648000, kOpen, kReal, "arcsec",
     "a 3-sigma bound; 180 deg, the largest attitude error", "null: no coarse azimuth requirement"},
    {"/requirements/coarse/by_time_s", 0, 86400, kOpen, kReal, "s", "a time in the coarse window",
     "null: the end of the coarse window; not after it, not before the first coarse history "
     "epoch; only with a coarse bound"},
    {"/requirements/fine/level_arcsec", 0, 648000, kOpen, kReal, "arcsec",
     "a 3-sigma bound; 180 deg, the largest attitude error", "null: no fine level requirement"},
    {"/requirements/fine/azimuth_arcsec", 0, 648000, kOpen, kReal, "arcsec",
     "a 3-sigma bound; 180 deg, the largest attitude error", "null: no fine azimuth requirement"},
    {"/requirements/fine/by_time_s", 0, 86400, kOpen, kReal, "s", "a time in the run",
     "null: the end of the run; not before the first fine epoch nor after the run; only with "
     "a fine bound"},
    {"/claims/*/bound_arcsec", 0, 648000, kOpen, kReal, "arcsec",
     "180 deg, the largest attitude error", "/claims is the expert form: not with /requirements"},
    {"/claims/*/by_time_s", 0, 86400, kOpen, kReal, "s", "a time in the run",
     "absent or null: the end of the phase; at most the total duration; a coarse claim inside "
     "the coarse window"},
});

}  // namespace

std::string FieldRange::interval() const {
  return std::string(lo_open ? "(" : "[") + format_number(lo, 10) + ", " + format_number(hi, 10) +
         "]";
}

std::span<const FieldRange> case_ranges() { return kRanges; }

const FieldRange& case_range(std::string_view field) {
  for (const FieldRange& r : kRanges)
    if (field == r.field) return r;
  throw std::logic_error("no range for case field " + std::string(field) +
                         " (src/case_ranges.cpp)");
}

double check_range(const JsonReader& r, const std::string& path, double v, std::string_view field) {
  const FieldRange& row = case_range(field.empty() ? std::string_view(path) : field);
  if (!row.contains(v))
    r.fail(path, "must be in " + row.interval() + " " + row.unit + ", got " + format_number(v, 10) +
                     " (" + row.reason + ")");
  return v;
}

namespace {
void require(const JsonReader& r, const std::string& path) {
  if (!r.has(path) || r.at(path).is_null()) r.fail(path, "missing required field");
}
}  // namespace

double ranged_number(const JsonReader& r, const std::string& path, std::string_view field) {
  require(r, path);
  return check_range(r, path, r.finite_number(path), field);
}

long long ranged_integer(const JsonReader& r, const std::string& path, std::string_view field) {
  require(r, path);
  const long long v = r.integer(path);
  (void)check_range(r, path, static_cast<double>(v), field);
  return v;
}

}  // namespace platalign
