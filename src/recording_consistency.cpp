#include "recording_consistency.hpp"

#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>

#include "fine_augmented.hpp"
#include "io/format.hpp"
#include "units.hpp"

namespace platalign {

using nlohmann::json;

void chi2_mean_band(int dof, int n, double probability, double* lo, double* hi) {
  const boost::math::chi_squared chi(static_cast<double>(dof) * n);
  *lo = boost::math::quantile(chi, 0.5 * (1.0 - probability)) / n;
  *hi = boost::math::quantile(chi, 0.5 * (1.0 + probability)) / n;
}

namespace {

constexpr int kMeasurementDof = 3;

std::string num(double v) { return format_number(v, 4); }

/// (a): the window means of the epochs' NIS against their band.
void nis_test(const FineResult& fine, RecordingConsistency& out) {
  const int E = static_cast<int>(fine.epochs.size());
  const int K = kNisWindowEpochs;
  out.windows = std::max(1, E / K);  // the last window takes the remainder (K ... 2K - 1)
  const double p = 1.0 - kNisFalseAlarm / out.windows;
  out.nis_min_window_mean = INFINITY;
  out.nis_max_window_mean = -INFINITY;
  for (int w = 0; w < out.windows; ++w) {
    const int first = w * K, last = w + 1 == out.windows ? E - 1 : first + K - 1;
    const int n = last - first + 1;
    double sum = 0.0;
    for (int j = first; j <= last; ++j) sum += fine.epochs[j].nis;
    const double mean = sum / n;
    out.nis_min_window_mean = std::min(out.nis_min_window_mean, mean);
    out.nis_max_window_mean = std::max(out.nis_max_window_mean, mean);
    double lo = 0.0, hi = 0.0;
    chi2_mean_band(kMeasurementDof, n, p, &lo, &hi);
    if (mean >= lo && mean <= hi) continue;  // NaN fails too
    if (!out.failures.empty() && out.failures.back().test == "nis") continue;
    ConsistencyFailure f;
    f.test = "nis";
    f.epoch = last + 1;
    f.t_s = fine.epochs[last].t_s;
    f.window_first = first + 1;
    f.window_t0_s = fine.epochs[first].t_s;
    f.quantity = "nis_window_mean";
    f.value = mean;
    f.lo = lo;
    f.hi = hi;
    f.message = "mean normalised innovation squared " + num(mean) + " of epochs " +
                std::to_string(first + 1) + "-" + std::to_string(last + 1) +
                " (t = " + num(f.window_t0_s) + "-" + num(f.t_s) + " s) outside its band [" +
                num(lo) + ", " + num(hi) + "] (chi2(" + std::to_string(kMeasurementDof * n) +
                ") / " + std::to_string(n) + ", two-sided probability 1 - " + num(kNisFalseAlarm) +
                " / " + std::to_string(out.windows) + " windows)";
    out.failures.push_back(f);
  }
}

/// (b): each epoch's attitude correction within the small-angle model.
void correction_test(const FineResult& fine, RecordingConsistency& out) {
  for (std::size_t j = 0; j < fine.epochs.size(); ++j) {
    const FineEpoch& ep = fine.epochs[j];
    const double c = ep.x.segment<3>(kPhi).norm();
    out.max_correction_rad = std::max(out.max_correction_rad, c);
    if (c <= kMaxCorrection_rad) continue;  // NaN fails
    if (!out.failures.empty() && out.failures.back().test == "correction") continue;
    ConsistencyFailure f;
    f.test = "correction";
    f.epoch = static_cast<int>(j) + 1;
    f.t_s = ep.t_s;
    f.quantity = "attitude_correction_arcsec";
    f.value = c / units::arcsec;
    f.lo = 0.0;
    f.hi = kMaxCorrection_rad / units::arcsec;
    f.unit = "arcsec";
    f.message = "attitude correction " + num(f.value) + "\u2033 at epoch " +
                std::to_string(f.epoch) + " (t = " + num(ep.t_s) + " s) beyond the small-angle " +
                "model's " + num(f.hi) + "\u2033 (0.01 rad: the neglected second order is 0.5 %)";
    out.failures.push_back(f);
  }
}

/// One state tested against its prior: value and sigma0 in SI.
struct PriorCheck {
  std::string quantity;  ///< e.g. drift_hat_y
  double value, mean, sigma;
  double unit_si;
  const char* unit;
};

/// The epoch's estimates beside their priors (sigma grown by the states' random walks). The
/// attitude is judged at the first epoch only: its correction there is the estimate of the
/// coarse solution's error (prior P0); later corrections carry the attitude the gyro terms
/// turn (drift, scale factors) as the filter predicts it, which P0 alone does not bound.
std::vector<PriorCheck> prior_checks(const FineSpec& f, const FilterLayout& layout,
                                     const FineEpoch& ep, bool first) {
  std::vector<PriorCheck> out;
  const double t = ep.t_s;
  const char* axes[3] = {"N", "U", "E"};
  const Vec3 att_n = ep.C_c_n * ep.x.segment<3>(kPhi);
  for (int i = 0; i < 3 && first; ++i)
    out.push_back({std::string("attitude_first_correction_") + axes[i], att_n(i), 0.0,
                   i == 1 ? f.P0_azimuth_sigma_rad : f.P0_level_sigma_rad, units::arcsec,
                   "arcsec"});
  for (int i = 0; i < 3; ++i) {
    const double sd = f.P0_drift_sigma_rad_per_s(i), sb = f.P0_acc_bias_sigma_mps2(i);
    out.push_back({std::string("drift_hat_") + component_name(3, i), ep.x(kDrift + i), 0.0,
                   std::sqrt(sd * sd + f.Q_drift_rw_psd * t), units::deg_per_h, "deg_per_h"});
    out.push_back({std::string("bias_hat_") + component_name(3, i), ep.x(kAccBias + i), 0.0,
                   std::sqrt(sb * sb + f.Q_acc_bias_rw_psd * t), units::micro_g, "ug"});
  }
  for (std::size_t b = 0; b < f.augment.size(); ++b) {
    const AugmentSpec& a = f.augment[b];
    const StateBlock& blk = layout.blocks[kStateLayout.size() + b];
    for (int i = 0; i < blk.size; ++i)
      out.push_back({std::string(blk.id) + "_hat_" + component_name(blk.size, i),
                     ep.x_aug(blk.offset - kStates + i), a.x0[i], a.sigma[i], blk.unit_si,
                     blk.unit});
  }
  return out;
}

/// (c): every estimate within kPriorSigmas of its prior.
void prior_test(const FineSpec& tuning, const FineResult& fine, RecordingConsistency& out) {
  const FilterLayout layout = FilterLayout::of(tuning);
  bool failed = false;
  for (std::size_t j = 0; j < fine.epochs.size() && !failed; ++j) {
    const FineEpoch& ep = fine.epochs[j];
    for (const PriorCheck& c : prior_checks(tuning, layout, ep, j == 0)) {
      if (!(c.sigma > 0.0)) continue;  // a state with no prior sigma is never updated
      const double ratio = std::abs(c.value - c.mean) / c.sigma;
      out.max_prior_ratio = std::max(out.max_prior_ratio, ratio);
      if (ratio <= kPriorSigmas) continue;  // NaN fails
      ConsistencyFailure f;
      f.test = "prior";
      f.epoch = static_cast<int>(j) + 1;
      f.t_s = ep.t_s;
      f.quantity = c.quantity + "_" + c.unit;
      f.value = c.value / c.unit_si;
      f.lo = (c.mean - kPriorSigmas * c.sigma) / c.unit_si;
      f.hi = (c.mean + kPriorSigmas * c.sigma) / c.unit_si;
      f.unit = c.unit;
      f.message = c.quantity + " " + num(f.value) + " " + c.unit + " at epoch " +
                  std::to_string(f.epoch) + " (t = " + num(ep.t_s) + " s) is " + num(ratio) +
                  " prior sigmas from its prior mean " + num(c.mean / c.unit_si) + " (beyond " +
                  num(kPriorSigmas) + ": [" + num(f.lo) + ", " + num(f.hi) + "])";
      out.failures.push_back(f);
      failed = true;
      break;
    }
  }
}

}  // namespace

std::string RecordingConsistency::reason() const {
  if (failures.empty()) return "";
  return "filter inconsistent with the data: " + failures.front().message;
}

json RecordingConsistency::to_json() const {
  json fails = json::array();
  for (const ConsistencyFailure& f : failures) {
    json j = {{"test", f.test},         {"epoch", f.epoch}, {"t_s", f.t_s},
              {"quantity", f.quantity}, {"value", f.value}, {"band", {f.lo, f.hi}},
              {"message", f.message}};
    if (!f.unit.empty()) j["unit"] = f.unit;
    if (f.test == "nis") j["window"] = {{"first_epoch", f.window_first}, {"t0_s", f.window_t0_s}};
    fails.push_back(std::move(j));
  }
  auto finite_or_null = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  return {{"consistent", consistent()},
          {"checked", checked},
          {"failures", fails},
          {"nis",
           {{"dof_per_epoch", kMeasurementDof},
            {"window_epochs", kNisWindowEpochs},
            {"windows", windows},
            {"false_alarm", kNisFalseAlarm},
            {"min_window_mean", finite_or_null(nis_min_window_mean)},
            {"max_window_mean", finite_or_null(nis_max_window_mean)}}},
          {"correction",
           {{"threshold_arcsec", kMaxCorrection_rad / units::arcsec},
            {"max_arcsec", finite_or_null(max_correction_rad / units::arcsec)}}},
          {"prior", {{"sigmas", kPriorSigmas}, {"max_sigmas", finite_or_null(max_prior_ratio)}}}};
}

RecordingConsistency check_recording_consistency(const FineSpec& tuning, const FineResult& fine) {
  RecordingConsistency out;
  if (fine.epochs.empty()) return out;
  out.checked = true;
  nis_test(fine, out);
  correction_test(fine, out);
  prior_test(tuning, fine, out);
  return out;
}

RecordingConsistency judge_consistency(const FineSpec& tuning, const FineResult& fine, bool& ok,
                                       std::string& failure) {
  RecordingConsistency out = check_recording_consistency(tuning, fine);
  if (ok && !out.consistent()) {
    ok = false;
    failure = out.reason();
  }
  return out;
}

}  // namespace platalign
