#include "report.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "claims.hpp"
#include "covariance_analysis.hpp"
#include "paper_table2.hpp"
#include "predictions.hpp"
#include "tuning.hpp"
#include "units.hpp"
#include "version.hpp"

namespace platalign {

using nlohmann::json;

namespace {

/// JSON number or null for NaN/inf (JSON has no NaN).
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json summary_json(const Summary& s, double unit) {
  return {{"n", s.n},
          {"mean", num(s.mean / unit)},
          {"std", num(s.std / unit)},
          {"three_sigma", num(s.three_sigma / unit)},
          {"three_sigma_ci95", {num(s.three_sigma_ci_lo / unit), num(s.three_sigma_ci_hi / unit)}},
          {"max_abs", num(s.max_abs / unit)},
          {"p50_abs", num(s.p50_abs / unit)},
          {"p95_abs", num(s.p95_abs / unit)},
          {"p99_abs", num(s.p99_abs / unit)}};
}

/// Column-wise envelope: {mean: [...], three_sigma: [...], ...} in `unit`.
json envelope_json(const Envelope& e, double unit) {
  using Field = double Summary::*;
  static const std::pair<const char*, Field> kFields[] = {
      {"mean", &Summary::mean},
      {"std", &Summary::std},
      {"three_sigma", &Summary::three_sigma},
      {"three_sigma_ci95_lo", &Summary::three_sigma_ci_lo},
      {"three_sigma_ci95_hi", &Summary::three_sigma_ci_hi},
      {"max_abs", &Summary::max_abs},
      {"p50_abs", &Summary::p50_abs},
      {"p95_abs", &Summary::p95_abs},
      {"p99_abs", &Summary::p99_abs}};
  json j;
  for (const auto& [key, field] : kFields) {
    json a = json::array();
    for (const auto& s : e.stats) a.push_back(num(s.*field / unit));
    j[key] = a;
  }
  return j;
}

json scaled(const std::vector<double>& v, double unit) {
  json a = json::array();
  for (double x : v) a.push_back(num(x / unit));
  return a;
}

const char* const kAbg[3] = {"alpha", "beta", "gamma"};

/// "<block>_error_<axis>_<unit>", the report key of one state component's error.
std::string error_key(const StateBlock& b, int i) {
  return std::string(b.id) + "_error_" + component_name(b.size, i) + "_" + b.unit;
}
/// "filter_sigma_<block>_<axis>_<unit>", the stem of its filter 1-sigma keys.
std::string sigma_key(const StateBlock& b, int i) {
  return std::string("filter_sigma_") + b.id + "_" + component_name(b.size, i) + "_" + b.unit;
}

json state_layout_json(const FilterLayout& layout) {
  json a = json::array();
  for (const StateBlock& b : layout.blocks) {
    json comps = json::array();
    for (int i = 0; i < b.size; ++i) comps.push_back(component_name(b.size, i));
    a.push_back({{"id", b.id},
                 {"symbol", b.symbol},
                 {"title", b.title},
                 {"size", b.size},
                 {"unit", b.unit},
                 {"unit_label", b.unit_label},
                 {"components", comps},
                 {"attitude", b.attitude}});
  }
  return a;
}

json solvers_json() {
  json a = json::array();
  for (const CoarseSolverDef& s : coarse_solvers())
    a.push_back({{"id", s.id}, {"title", s.title}, {"two_epoch", s.two_epoch}});
  return a;
}

json performance_json(const Case& c, const McData& d, const ReportContext& ctx) {
  return {
      {"wall_s", d.wall_s},
      {"runs_per_s", d.wall_s > 0 ? d.runs / d.wall_s : 0.0},
      {"threads", d.threads},
      {"shards", d.shards},
      {"mpi_ranks", d.mpi_ranks},
      {"mpi_reduction_s", d.reduction_s},
      {"mpi_reduction_bytes", d.reduction_bytes},
      {"engine", engine_name(d.engine)},
      {"cpu_s",
       {{"draws", d.phase_times.draw_s},
        {"truth", d.phase_times.truth_s},
        {"coarse", d.phase_times.coarse_s},
        {"fine", d.phase_times.fine_s},
        {"scoring", d.phase_times.scoring_s},
        {"statistics", d.statistics_s}}},
      {"peak_rss_mb", ctx.peak_rss_mb},
      // How many blocks wait in the merge tree depends on the order they finish in.
      {"statistics_memory_mb", static_cast<double>(d.stats_peak_bytes) / 1e6},
      {"cvode",
       {{"steps", d.cvode.steps},
        {"rhs_evals", d.cvode.rhs_evals},
        {"error_test_failures", d.cvode.error_test_failures},
        {"nonlinear_conv_failures", d.cvode.nonlinear_conv_failures},
        {"solves", d.cvode.solves},
        {"integrator", c.truth.integrator == TruthIntegrator::kFactored ? "factored" : "direct"}}}};
}

/// End-of-phase statistics: alpha, beta, gamma of both phases, every state block's
/// estimation error with the filter's sigma, the NEES.
json phases_json(const Case& c, const McData& d) {
  namespace u = units;
  json coarse = {{"t_s", c.timing.coarse_duration_s}};
  json fine = {{"t_s", c.timing.total_duration_s}};
  for (int k = 0; k < 3; ++k) {
    const std::string a = kAbg[k];
    coarse[a + "_arcsec"] = summary_json(d.coarse_final(k), u::arcsec);
    fine[a + "_arcsec"] = summary_json(d.final_fine(FineSeries::kAbg + k), u::arcsec);
    const Summary& sig = d.final_fine(FineSeries::kAbgSigma + k);
    fine["filter_sigma_" + a + "_arcsec_mean"] = num(sig.mean / u::arcsec);
    fine["filter_sigma_" + a + "_arcsec_rms"] = num(sig.rms / u::arcsec);
  }
  for (const StateBlock& b : d.filter_layout.blocks) {
    if (b.attitude) continue;
    for (int i = 0; i < b.size; ++i) {
      fine[error_key(b, i)] = summary_json(d.final_fine(FineSeries::error(b) + i), b.unit_si);
      const Summary& sig = d.final_fine(FineSeries::sigma(b) + i);
      fine[sigma_key(b, i) + "_mean"] = num(sig.mean / b.unit_si);
      fine[sigma_key(b, i) + "_rms"] = num(sig.rms / b.unit_si);
    }
  }
  const Summary& ns = d.final_fine(FineSeries::kNees);
  double lo = 0, hi = 0;
  chi2_mean_band95(d.filter_states, std::max(1, ns.n), &lo, &hi);
  // No run with a NEES: no mean and no band of it (null, not the band of one run).
  fine["nees"] = {{"mean", num(ns.mean)},
                  {"dof", d.filter_states},
                  {"band95", ns.n > 0 ? json{lo, hi} : json{nullptr, nullptr}},
                  {"consistent", ns.mean >= lo && ns.mean <= hi}};
  return {{"coarse", coarse}, {"fine", fine}};
}

/// Every coarse solver on the same samples of every run.
json solver_comparison_json(const Case& c, const McData& d) {
  json cmp = {{"t_s", c.timing.coarse_duration_s}, {"case_solver", c.coarse.solver}};
  const auto solvers = coarse_solvers();
  for (std::size_t s = 0; s < solvers.size(); ++s) {
    json js;
    for (int k = 0; k < 3; ++k)
      js[std::string(kAbg[k]) + "_arcsec"] =
          summary_json(d.solver(static_cast<int>(s), k), units::arcsec);
    cmp[solvers[s].id] = js;
  }
  return cmp;
}

/// Per-run final errors (arcsec), for histograms; null for failed runs. Only when the
/// Monte Carlo kept them (McOptions::keep_per_run).
json per_run_json(const McData& d) {
  json pr = {{"run", json::array()}};
  for (int r = 0; r < d.runs; ++r) pr["run"].push_back(r);
  for (int k = 0; k < 3; ++k) {
    json c = json::array(), f = json::array();
    for (int r = 0; r < d.runs; ++r) {
      c.push_back(num(d.per_run_value(r, k) / units::arcsec));
      f.push_back(num(d.per_run_value(r, 3 + k) / units::arcsec));
    }
    pr["coarse_" + std::string(kAbg[k]) + "_arcsec"] = std::move(c);
    pr["fine_" + std::string(kAbg[k]) + "_arcsec"] = std::move(f);
  }
  return pr;
}

/// How the statistics were kept (mc_stats.hpp): exact or sketched percentiles, the per-run
/// output.
json statistics_json(const McData& d) {
  return {{"moments", "two passes within blocks of " + std::to_string(kStatsBlockRuns) +
                          " runs, Chan's merge over a fixed binary tree of blocks"},
          {"block_runs", kStatsBlockRuns},
          {"percentiles", d.percentiles_exact ? "exact" : "sketch"},
          {"percentile_exact_capacity", d.percentile_capacity},
          {"sketch_relative_accuracy", kSketchRelativeAccuracy},
          {"sketch_max_buckets", kSketchMaxBuckets},
          {"per_run_kept", d.per_run_kept},
          {"listed_failures_max", kMaxListedFailures}};
}

/// Per-epoch envelopes of both phases.
json envelopes_json(const McData& d) {
  const double arcsec = units::arcsec;
  const PhaseEnvelopes ce = coarse_envelopes(d);
  const PhaseEnvelopes fe = fine_envelopes(d);
  json env_c = {{"t_s", d.coarse_t_s}};
  env_c["alpha_arcsec"] = envelope_json(ce.alpha, arcsec);
  env_c["beta_arcsec"] = envelope_json(ce.beta, arcsec);
  env_c["gamma_arcsec"] = envelope_json(ce.gamma, arcsec);
  json env_f = {{"t_s", d.fine_t_s}};
  const Envelope* fa[3] = {&fe.alpha, &fe.beta, &fe.gamma};
  for (int k = 0; k < 3; ++k) {
    json e = envelope_json(*fa[k], arcsec);
    e["filter_sigma_mean"] = scaled(fine_series_mean(d, FineSeries::kAbgSigma + k), arcsec);
    env_f[std::string(kAbg[k]) + "_arcsec"] = e;
  }
  for (const StateBlock& b : d.filter_layout.blocks) {
    if (b.attitude) continue;
    for (int i = 0; i < b.size; ++i) {
      json e = envelope_json(fine_series_envelope(d, FineSeries::error(b) + i), b.unit_si);
      e["filter_sigma_mean"] = scaled(fine_series_mean(d, FineSeries::sigma(b) + i), b.unit_si);
      env_f[error_key(b, i)] = e;
    }
  }
  double lo = 0, hi = 0;
  chi2_mean_band95(d.filter_states, std::max(1, d.runs - d.failed()), &lo, &hi);
  env_f["nees"] = {{"mean", scaled(fine_series_mean(d, FineSeries::kNees), 1.0)},
                   {"band95", d.runs > d.failed() ? json{lo, hi} : json{nullptr, nullptr}}};
  return {{"coarse", env_c}, {"fine", env_f}};
}

/// The filter consistency a fine verdict rests on; null for a coarse one.
json consistency_json(const ClaimResult& v) {
  if (!v.consistency) return nullptr;
  const FilterConsistency& f = *v.consistency;
  return {{"at_s", f.at_s},
          {"nees_mean", num(f.nees_mean)},
          {"nees_runs", f.runs},
          {"nees_dof", f.dof},
          {"nees_band95", {f.band_lo, f.band_hi}},
          {"consistent", f.consistent()},
          {"accept_inconsistent_filter", v.accept_inconsistent}};
}

json verdicts_json(const Case& c, const McData& d) {
  const double arcsec = units::arcsec;
  json verdicts = json::array();
  for (const auto& v : evaluate_claims(c, d)) {
    verdicts.push_back(
        {{"id", v.claim.id},
         {"phase", v.claim.phase},
         {"quantity", v.claim.quantity},
         {"source", v.claim.source},
         {"bound_arcsec", v.claim.bound_rad / arcsec},
         {"by_time_s", v.claim.by_time_s},
         {"evaluated_at_s", v.evaluated_at_s},
         {"decisive_component", v.component},
         {"three_sigma_arcsec", num(v.three_sigma_rad / arcsec)},
         {"three_sigma_ci95_arcsec", {num(v.ci_lo_rad / arcsec), num(v.ci_hi_rad / arcsec)}},
         {"margin_arcsec", num(v.margin_rad / arcsec)},
         {"verdict", to_string(v.verdict)},
         {"statistical_verdict", to_string(v.statistical_verdict)},
         {"reason", v.reason},
         {"failed_runs", v.failures.failed},
         {"failed_fraction", v.failures.fraction()},
         {"failed_run_allowance", v.failures.allowance},
         {"consistency", consistency_json(v)},
         {"time_to_bound_s", v.time_to_bound_s ? json(*v.time_to_bound_s) : json(nullptr)}});
  }
  return verdicts;
}

json predictions_json(const Case& c) {
  const CoarsePredictions p = predict_coarse(c);
  const double arcsec = units::arcsec;
  return {
      {"coarse_level_three_sigma_bias_floor_arcsec", p.level_bias_floor_rad / arcsec},
      {"coarse_azimuth_three_sigma_drift_floor_arcsec", p.azimuth_drift_floor_rad / arcsec},
      {"coarse_azimuth_three_sigma_two_epoch_noise_arcsec", p.azimuth_two_epoch_noise_rad / arcsec},
      {"coarse_azimuth_three_sigma_two_epoch_arcsec", p.azimuth_two_epoch_rad / arcsec},
      {"coarse_azimuth_three_sigma_optimal_noise_arcsec", p.azimuth_optimal_noise_rad / arcsec},
      {"coarse_azimuth_three_sigma_optimal_arcsec", p.azimuth_optimal_rad / arcsec},
      {"coarse_azimuth_three_sigma_arw_two_epoch_arcsec", p.azimuth_arw_two_epoch_rad / arcsec},
      {"coarse_azimuth_three_sigma_arw_optimal_arcsec", p.azimuth_arw_optimal_rad / arcsec},
      {"coarse_level_three_sigma_noise_arcsec", p.level_noise_rad / arcsec},
      {"solver", c.coarse.solver},
      {"coarse_level_sigma_arcsec", p.level_sigma_rad / arcsec},
      {"coarse_azimuth_sigma_arcsec", p.azimuth_sigma_rad / arcsec},
      {"explanation", kCoarsePredictionsExplanation}};
}

/// The kept run (the first successful one), for Figs 3-8; when no run succeeded, `run`
/// is null and `failure` says so.
json sample_run_json(const McData& d) {
  const RunResult& k = d.kept;
  if (d.kept_run < 0 || !k.ok)
    return {
        {"run", nullptr},
        {"ok", false},
        {"failure", "none of the " + std::to_string(d.runs) + " runs succeeded" +
                        (d.failures.empty() ? std::string()
                                            : " (run " + std::to_string(d.failures.begin()->first) +
                                                  ": " + d.failures.begin()->second + ")")}};
  json s = {{"run", d.kept_run}, {"ok", true}};
  json ch = {{"t_s", k.coarse.history_t_s}};
  json fh = json::object();
  std::vector<double> ft;
  for (const auto& ep : k.score.fine) ft.push_back(ep.t_s);
  fh["t_s"] = ft;
  for (int q = 0; q < 3; ++q) {
    std::vector<double> cv, fv, fsig;
    for (const auto& a : k.score.coarse_history_abg) cv.push_back(a(q));
    for (const auto& ep : k.score.fine) {
      fv.push_back(ep.abg(q));
      fsig.push_back(ep.abg_sigma(q));
    }
    ch[std::string(kAbg[q]) + "_arcsec"] = scaled(cv, units::arcsec);
    fh[std::string(kAbg[q]) + "_arcsec"] = scaled(fv, units::arcsec);
    fh[std::string(kAbg[q]) + "_sigma_arcsec"] = scaled(fsig, units::arcsec);
  }
  s["coarse"] = ch;
  s["fine"] = fh;
  return s;
}

/// One dispersion in data-sheet units: mean, 1 sigma and 3 sigma in the key's unit.
template <int N>
json dispersion_json(const char* key, const char* name, const char* unit, double unit_si,
                     const RandomTerm<N>& t) {
  std::vector<double> mean, sigma, three;
  for (int i = 0; i < N; ++i) {
    mean.push_back(t.mean(i) / unit_si);
    sigma.push_back(t.sigma(i) / unit_si);
    three.push_back(3.0 * t.sigma(i) / unit_si);
  }
  return {{"key", key},           {"name", name},
          {"enabled", t.enabled}, {"unit", unit},
          {"mean", mean},         {"sigma", sigma},
          {"three_sigma", three}, {"given_as", t.given_as_three_sigma ? "three_sigma" : "sigma"}};
}

/// Every sensor term of the case in data-sheet units (docs/conventions.md, "Sensor noise
/// in data-sheet units"): the dispersions, and each noise both as a density and as the
/// sigma the truth model draws.
json sensors_json(const Case& c) {
  namespace u = units;
  const AccelerometerSpec& a = c.accelerometer;
  const GyroSpec& g = c.gyro;
  json terms = json::array({
      dispersion_json("/accelerometer/bias_ug", "accelerometer bias K_a0", "ug", u::micro_g,
                      a.bias),
      dispersion_json("/accelerometer/scale_factor_ppm", "accelerometer scale factor K_a1", "ppm",
                      u::ppm, a.scale_factor),
      dispersion_json("/accelerometer/asymmetry_ppm", "accelerometer scale asymmetry K_a1*", "ppm",
                      u::ppm, a.asymmetry),
      dispersion_json("/accelerometer/misalignment_arcsec", "accelerometer misalignment C_p_sa",
                      "arcsec", u::arcsec, a.misalignment),
      dispersion_json("/gyro/drift_bias_deg_per_h", "gyro drift bias k_g0", "deg/h", u::deg_per_h,
                      g.drift_bias),
      dispersion_json("/gyro/g_sensitive_deg_per_h_per_g", "gyro g-sensitive drift k_g1", "deg/h/g",
                      u::deg_per_h_per_g, g.g_sensitive),
      dispersion_json("/gyro/cross_terms_deg_per_h_per_g2", "gyro g^2 cross terms k_g3",
                      "deg/h/g^2", u::deg_per_h_per_g2, g.cross_terms),
      dispersion_json("/gyro/torquer_misalignment_arcsec", "torquer misalignment C_sg_p", "arcsec",
                      u::arcsec, g.torquer_misalignment),
      dispersion_json("/gyro/torquer_scale_factor_ppm", "torquer scale factor Delta K_G", "ppm",
                      u::ppm, g.torquer_scale_factor),
  });
  const double T = c.timing.torque_period_s;
  json gyro_noise = {{"enabled", g.noise_enabled},
                     {"given_as", g.noise_form == NoiseForm::kDensity ? "arw" : "sigma_bandwidth"},
                     {"arw_deg_per_sqrt_h", g.noise_arw / u::deg_per_sqrt_h},
                     {"density_deg_per_h_per_sqrt_hz", g.noise_arw / u::deg_per_h_per_sqrt_hz},
                     {"bandwidth_hz", g.noise_bandwidth_hz},
                     {"sigma_in_bandwidth_deg_per_h",
                      g.noise_arw * std::sqrt(g.noise_bandwidth_hz) / u::deg_per_h},
                     {"held_sigma_deg_per_h", g.noise_sigma_rad_per_s / u::deg_per_h},
                     {"torque_period_s", T}};
  json acc_noise = {{"enabled", a.noise_enabled},
                    {"given_as", a.noise_form == NoiseForm::kDensity ? "vrw" : "sigma_bandwidth"},
                    {"vrw_ug_per_sqrt_hz", a.noise_vrw / u::micro_g_per_sqrt_hz},
                    {"bandwidth_hz", a.noise_bandwidth_hz},
                    {"sample_sigma_ug", a.noise_sigma_mps2 / u::micro_g},
                    {"sample", to_string(a.sample)},
                    {"sample_period_s", T}};
  json grade = nullptr, sources = json::array();
  if (!c.grade.empty()) {
    grade = c.grade;
    sources = grade_document(c.grade, c.name).value("sources", json::array());
  }
  return {{"grade", grade},
          {"grade_sources", sources},
          {"terms", terms},
          {"gyro_noise", gyro_noise},
          {"accelerometer_noise", acc_noise}};
}

/// The filter tuning: every P0, Q, R value used, its source and the truth model's value,
/// and the warnings (tuning.hpp).
json tuning_json(const Case& c) {
  json entries = json::array();
  for (const TuningEntry& e : c.tuning)
    entries.push_back({{"key", e.key},
                       {"unit", e.unit},
                       {"used", e.used},
                       {"truth_model", e.truth_model},
                       {"source", e.from_sensors ? "from_sensors" : "explicit"},
                       {"basis", e.basis},
                       {"warning", e.warning}});
  return {{"warning_factor", kTuningWarningFactor},
          {"entries", entries},
          {"unmodelled_terms", unmodelled_terms(c)},
          {"warnings", tuning_warnings(c)}};
}

}  // namespace

/// The linear covariance analysis beside the Monte Carlo (docs/report-schema.md
/// "covariance_analysis"): per-epoch 3 sigma of the true errors and the filter's own, the
/// true-error budget at the end of each phase, its verdicts, and at every claim of
/// `verdicts` (the Monte Carlo's, when given) the ratio of the two 3 sigma. `given`: an
/// analysis already made, else it is made here (and a failure is reported, not thrown).
json covariance_analysis_json(const Case& c, const CovarianceResult* given, const json& verdicts,
                              int threads) {
  CovarianceResult computed;
  if (!given) {
    try {
      computed = covariance_analysis(c, covariance_options_for(c, threads));
    } catch (const std::exception& e) {
      return {{"available", false}, {"reason", e.what()}};
    }
  }
  const CovarianceResult& r = given ? *given : computed;
  const double arcsec = units::arcsec;
  auto three = [](double var, double unit) { return num(3.0 * std::sqrt(var) / unit); };
  auto series = [&](const std::vector<Mat3>& m, const std::vector<Vec3>* se, int a, double unit) {
    json j = {{"three_sigma", json::array()}};
    if (se) j["three_sigma_lo"] = j["three_sigma_hi"] = json::array();
    for (std::size_t k = 0; k < m.size(); ++k) {
      j["three_sigma"].push_back(three(m[k](a, a), unit));
      if (!se) continue;
      const double v = m[k](a, a), e = (*se)[k](a);
      j["three_sigma_lo"].push_back(three(std::max(0.0, v - 1.96 * e), unit));
      j["three_sigma_hi"].push_back(three(v + 1.96 * e, unit));
    }
    return j;
  };
  json sources = json::array();
  for (const auto& s : r.sources)
    sources.push_back({{"id", s.id}, {"title", s.title}, {"kind", s.noise ? "noise" : "constant"}});
  json coarse = {{"t_s", r.coarse.t_s}};
  json fine = {{"t_s", r.fine.t_s}};
  for (int a = 0; a < 3; ++a) {
    coarse[std::string(kAbg[a]) + "_arcsec"] = series(r.coarse.abg, &r.coarse.abg_se, a, arcsec);
    json f = series(r.fine.abg, &r.fine.abg_se, a, arcsec);
    f["filter_three_sigma"] = series(r.fine.filter_abg, nullptr, a, arcsec)["three_sigma"];
    fine[std::string(kAbg[a]) + "_arcsec"] = f;
  }
  for (const StateBlock& b : kStateLayout) {
    if (b.attitude) continue;
    for (int i = 0; i < b.size; ++i) {
      json t = json::array(), f = json::array();
      for (std::size_t k = 0; k < r.fine.t_s.size(); ++k) {
        t.push_back(three(r.fine.error[k](b.offset + i, b.offset + i), b.unit_si));
        f.push_back(three(r.fine.filter_P[k](b.offset + i, b.offset + i), b.unit_si));
      }
      fine[error_key(b, i)] = {{"three_sigma", t}, {"filter_three_sigma", f}};
    }
  }
  fine["expected_nees"] = r.fine.expected_nees;
  auto budget = [&](double t, const Mat3& total, const std::vector<Vec3>& parts) {
    json src = json::array();
    for (std::size_t s = 0; s < r.sources.size(); ++s) {
      json share = json::array(), ts = json::array();
      for (int a = 0; a < 3; ++a) {
        ts.push_back(three(parts[s](a), arcsec));
        share.push_back(num(parts[s](a) / total(a, a)));
      }
      src.push_back(
          {{"id", r.sources[s].id}, {"three_sigma_arcsec", ts}, {"variance_share", share}});
    }
    json tot = json::array();
    for (int a = 0; a < 3; ++a) tot.push_back(three(total(a, a), arcsec));
    return json{{"t_s", t}, {"total_three_sigma_arcsec", tot}, {"sources", src}};
  };
  std::vector<Vec3> fine_end;
  for (const auto& s : r.fine.abg_by_source)
    fine_end.push_back(s.empty() ? Vec3::Zero() : s.back());
  json own = json::array();
  for (const ClaimResult& v : covariance_claims(c, r))
    own.push_back(
        {{"id", v.claim.id},
         {"evaluated_at_s", v.evaluated_at_s},
         {"decisive_component", v.component},
         {"three_sigma_arcsec", num(v.three_sigma_rad / arcsec)},
         {"three_sigma_interval_arcsec", {num(v.ci_lo_rad / arcsec), num(v.ci_hi_rad / arcsec)}},
         {"margin_arcsec", num(v.margin_rad / arcsec)},
         {"verdict", to_string(v.verdict)},
         {"reason", v.reason},
         {"time_to_bound_s", v.time_to_bound_s ? json(*v.time_to_bound_s) : json(nullptr)}});
  // Beside the Monte Carlo: the two 3 sigma at each claim's epoch, for its component.
  json comparison = json::array();
  for (const json& lc : own) {
    const json* found = nullptr;
    if (verdicts.is_array())
      for (const json& v : verdicts)
        if (v.value("id", std::string()) == lc["id"].get<std::string>()) found = &v;
    if (!found) continue;
    const json& mc = *found;
    const double m = mc.contains("three_sigma_arcsec") && mc["three_sigma_arcsec"].is_number()
                         ? mc["three_sigma_arcsec"].get<double>()
                         : std::nan("");
    const double l = lc["three_sigma_arcsec"].is_number() ? lc["three_sigma_arcsec"].get<double>()
                                                          : std::nan("");
    comparison.push_back({{"id", lc["id"]},
                          {"evaluated_at_s", lc["evaluated_at_s"]},
                          {"component", lc["decisive_component"]},
                          {"lincov_three_sigma_arcsec", num(l)},
                          {"monte_carlo_three_sigma_arcsec", num(m)},
                          {"monte_carlo_three_sigma_ci95_arcsec",
                           mc.value("three_sigma_ci95_arcsec", json(nullptr))},
                          {"ratio_monte_carlo_over_lincov", num(m / l)}});
  }
  return {{"available", true},
          {"method", "linear covariance analysis (docs/algorithm.md section 9)"},
          {"wall_s", r.wall_s},  // moved to /performance by the callers
          {"attitude_samples", r.attitude_nodes},
          {"assumptions", r.assumptions},
          {"excluded", json::array({"accelerometer period_mean samples (the case is refused)"})},
          {"sources", sources},
          {"coarse", coarse},
          {"coarse_end",
           {{"t_s", r.coarse_end_s},
            {"alpha_three_sigma_arcsec", three(r.coarse_end_abg(0, 0), arcsec)},
            {"beta_three_sigma_arcsec", three(r.coarse_end_abg(1, 1), arcsec)},
            {"gamma_three_sigma_arcsec", three(r.coarse_end_abg(2, 2), arcsec)}}},
          {"fine", fine},
          {"budget",
           {{"coarse_end", budget(r.coarse_end_s, r.coarse_end_abg, r.coarse_end_by_source)},
            {"fine_end", budget(r.fine.t_s.empty() ? 0.0 : r.fine.t_s.back(),
                                r.fine.abg.empty() ? Mat3::Zero() : r.fine.abg.back(), fine_end)}}},
          {"verdicts", own},
          {"comparison", comparison}};
}

json paper_table2() {
  static const json table = json::parse(kPaperTable2Json);
  return table;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

json tool_json() {
  return {{"name", "platalign"},
          {"version", kVersion},
          {"semantic_version", kProjectVersion},
          {"git_revision", kGitRevision}};
}

json build_report(const Case& c, const McData& d, const McOptions& opt, const ReportContext& ctx) {
  json j;
  j["schema"] = kReportSchema;
  j["tool"] = tool_json();
  j["generated_utc"] = utc_now();
  j["units"] = {{"angles", "arcsec"},
                {"drift", "deg/h"},
                {"accelerometer_bias", "ug"},
                {"time", "s"},
                {"nees", "dimensionless"}};
  j["case"] = {
      {"name", c.name}, {"file", ctx.case_file}, {"description", c.description}, {"echo", c.echo}};
  j["reference"] = to_string(c.reference);
  j["requirements"] = {{"claims_from", to_string(c.claims_from)},
                       {"accept_inconsistent_filter", c.requirements.accept_inconsistent_filter}};
  j["assumptions"] = c.assumptions;
  j["seed"] = opt.seed;
  j["runs"] = {{"requested", d.runs},
               {"succeeded", d.runs - d.failed()},
               {"failed", d.failed()},
               {"failed_fraction", d.runs > 0 ? static_cast<double>(d.failed()) / d.runs : 0.0},
               {"failed_run_allowance", c.monte_carlo.failed_run_allowance}};
  json failed = json::array();
  for (const auto& [run, reason] : d.failures) failed.push_back({{"run", run}, {"reason", reason}});
  j["failed_runs"] = failed;  // the lowest kMaxListedFailures; /runs/failed counts them all
  j["performance"] = performance_json(c, d, ctx);
  j["state_layout"] = state_layout_json(d.filter_layout);
  j["coarse_solvers"] = solvers_json();
  j["phases"] = phases_json(c, d);
  j["coarse_solver_comparison"] = solver_comparison_json(c, d);
  if (d.per_run_kept) j["per_run"] = per_run_json(d);
  j["statistics"] = statistics_json(d);
  j["envelopes"] = envelopes_json(d);
  j["verdicts"] = verdicts_json(c, d);
  // The paper's numbers only beside a case that says it is the paper's experiment.
  if (c.reference == Reference::kPaper) j["paper_table2"] = paper_table2();
  j["predictions"] = predictions_json(c);
  j["sensors"] = sensors_json(c);
  j["tuning"] = tuning_json(c);
  j["sample_run"] = sample_run_json(d);
  j["covariance_analysis"] =
      ctx.covariance_analysis
          ? covariance_analysis_json(c, nullptr, j["verdicts"], opt.threads)
          : json{{"available", false},
                 {"reason", "not requested (a report read only for its Monte Carlo statistics)"}};
  // Its time is a property of the machine, like the Monte Carlo's: in /performance.
  if (j["covariance_analysis"].contains("wall_s")) {
    j["performance"]["covariance_analysis_wall_s"] = j["covariance_analysis"]["wall_s"];
    j["covariance_analysis"].erase("wall_s");
  }
  return j;
}

}  // namespace platalign
