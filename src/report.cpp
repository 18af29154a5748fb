#include "report.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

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
  json j;
  for (const char* k : {"mean", "std", "three_sigma", "three_sigma_ci95_lo", "three_sigma_ci95_hi",
                        "max_abs", "p50_abs", "p95_abs", "p99_abs"})
    j[k] = json::array();
  for (const auto& s : e.stats) {
    j["mean"].push_back(num(s.mean / unit));
    j["std"].push_back(num(s.std / unit));
    j["three_sigma"].push_back(num(s.three_sigma / unit));
    j["three_sigma_ci95_lo"].push_back(num(s.three_sigma_ci_lo / unit));
    j["three_sigma_ci95_hi"].push_back(num(s.three_sigma_ci_hi / unit));
    j["max_abs"].push_back(num(s.max_abs / unit));
    j["p50_abs"].push_back(num(s.p50_abs / unit));
    j["p95_abs"].push_back(num(s.p95_abs / unit));
    j["p99_abs"].push_back(num(s.p99_abs / unit));
  }
  return j;
}

/// Envelope of fine series component k (McData::Series offset + axis).
Envelope fine_series_envelope(const McData& d, int k) {
  Envelope env;
  env.t_s = d.fine_t_s;
  std::vector<double> col(d.runs);
  for (int e = 0; e < d.fine_epochs; ++e) {
    for (int r = 0; r < d.runs; ++r) col[r] = d.fine(r, e, k);
    env.stats.push_back(summarize(col));
  }
  return env;
}

/// Mean over successful runs of fine series component k at each epoch.
std::vector<double> fine_series_mean(const McData& d, int k) {
  std::vector<double> m(d.fine_epochs, 0.0);
  for (int e = 0; e < d.fine_epochs; ++e) {
    double s = 0.0;
    int n = 0;
    for (int r = 0; r < d.runs; ++r) {
      const double v = d.fine(r, e, k);
      if (std::isfinite(v)) {
        s += v;
        ++n;
      }
    }
    m[e] = n ? s / n : std::nan("");
  }
  return m;
}

/// Root mean square over the finite values: the filter's average predicted variance, to
/// compare with the Monte Carlo variance.
double rms(const std::vector<double>& v) {
  double s = 0.0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      s += x * x;
      ++n;
    }
  return n ? std::sqrt(s / n) : std::nan("");
}

std::vector<double> column(const std::vector<Vec3>& v, int k) {
  std::vector<double> c(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) c[i] = v[i](k);
  return c;
}

json scaled(const std::vector<double>& v, double unit) {
  json a = json::array();
  for (double x : v) a.push_back(num(x / unit));
  return a;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

const char* const kAbg[3] = {"alpha", "beta", "gamma"};
const char* const kXyz[3] = {"x", "y", "z"};

}  // namespace

PhaseEnvelopes coarse_envelopes(const McData& d) {
  PhaseEnvelopes p;
  Envelope* e[3] = {&p.alpha, &p.beta, &p.gamma};
  std::vector<double> col(d.runs);
  for (int k = 0; k < 3; ++k) {
    e[k]->t_s = d.coarse_t_s;
    for (int j = 0; j < d.coarse_epochs; ++j) {
      for (int r = 0; r < d.runs; ++r) col[r] = d.ok[r] ? d.coarse(r, j, k) : std::nan("");
      e[k]->stats.push_back(summarize(col));
    }
  }
  return p;
}

PhaseEnvelopes fine_envelopes(const McData& d) {
  PhaseEnvelopes p;
  p.alpha = fine_series_envelope(d, McData::kAbg + 0);
  p.beta = fine_series_envelope(d, McData::kAbg + 1);
  p.gamma = fine_series_envelope(d, McData::kAbg + 2);
  return p;
}

std::vector<ClaimResult> evaluate_claims(const Case& c, const McData& d) {
  // Coarse claims are judged on the final coarse solution (double precision, the window
  // end) when by_time_s reaches it, on the history otherwise.
  const PhaseEnvelopes coarse = coarse_envelopes(d);
  const PhaseEnvelopes fine = fine_envelopes(d);
  std::vector<ClaimResult> out;
  for (const auto& cl : c.claims) {
    if (cl.phase == "coarse") {
      PhaseEnvelopes ce = coarse;
      if (cl.by_time_s >= c.timing.coarse_duration_s - 1e-9) {
        std::vector<double> col[3];
        for (int k = 0; k < 3; ++k) {
          for (int r = 0; r < d.runs; ++r) col[k].push_back(d.ok[r] ? d.coarse_abg[r](k) : std::nan(""));
        }
        Envelope* e[3] = {&ce.alpha, &ce.beta, &ce.gamma};
        for (int k = 0; k < 3; ++k) {
          if (!e[k]->t_s.empty() && std::abs(e[k]->t_s.back() - c.timing.coarse_duration_s) < 1e-9) {
            e[k]->stats.back() = summarize(col[k]);
          } else {
            e[k]->t_s.push_back(c.timing.coarse_duration_s);
            e[k]->stats.push_back(summarize(col[k]));
          }
        }
      }
      out.push_back(evaluate_claim(cl, ce.alpha, ce.beta, ce.gamma));
    } else {
      out.push_back(evaluate_claim(cl, fine.alpha, fine.beta, fine.gamma));
    }
  }
  return out;
}

json paper_table2() {
  return {{"source", "Table 2 of the paper (arcsec); 'standard deviation (3 sigma)' = 3 x sample std"},
          {"coarse", {{"alpha", {{"mean", -0.0013}, {"three_sigma", 3.9384}}},
                      {"beta", {{"mean", -1.1155}, {"three_sigma", 149.0133}}},
                      {"gamma", {{"mean", -0.0501}, {"three_sigma", 4.2030}}}}},
          {"fine", {{"alpha", {{"mean", -0.0242}, {"three_sigma", 1.6406}}},
                    {"beta", {{"mean", 0.0833}, {"three_sigma", 12.8112}}},
                    {"gamma", {{"mean", -0.0327}, {"three_sigma", 1.3791}}}}}};
}

json build_report(const Case& c, const McData& d, const McOptions& opt, const ReportContext& ctx) {
  namespace u = units;
  json j;
  j["schema"] = kReportSchema;
  j["tool"] = {{"name", "platalign"}, {"version", kVersion}};
  j["generated_utc"] = utc_now();
  j["units"] = {{"angles", "arcsec"}, {"drift", "deg/h"}, {"accelerometer_bias", "ug"},
                {"time", "s"}, {"nees", "dimensionless"}};
  j["case"] = {{"name", c.name}, {"file", ctx.case_file}, {"description", c.description},
               {"echo", c.echo}};
  j["assumptions"] = c.assumptions;
  j["seed"] = opt.seed;
  j["runs"] = {{"requested", d.runs}, {"succeeded", d.runs - d.failed()}, {"failed", d.failed()}};
  json failed = json::array();
  for (int r = 0; r < d.runs; ++r)
    if (!d.ok[r]) failed.push_back({{"run", r}, {"reason", d.failure[r]}});
  j["failed_runs"] = failed;
  const double rss = ctx.peak_rss_mb;
  j["performance"] = {
      {"wall_s", d.wall_s},
      {"runs_per_s", d.wall_s > 0 ? d.runs / d.wall_s : 0.0},
      {"threads", d.threads},
      {"peak_rss_mb", rss},
      {"cvode", {{"steps", d.cvode.steps}, {"rhs_evals", d.cvode.rhs_evals},
                 {"error_test_failures", d.cvode.error_test_failures},
                 {"nonlinear_conv_failures", d.cvode.nonlinear_conv_failures},
                 {"solves", d.cvode.solves},
                 {"integrator", c.truth.integrator == TruthIntegrator::kFactored ? "factored" : "direct"}}}};

  // End-of-phase statistics.
  auto masked = [&](const std::vector<Vec3>& v, int k) {
    std::vector<double> col = column(v, k);
    for (int r = 0; r < d.runs; ++r)
      if (!d.ok[r]) col[r] = std::nan("");
    return col;
  };
  json coarse = {{"t_s", c.timing.coarse_duration_s}};
  json fine = {{"t_s", c.timing.total_duration_s}};
  for (int k = 0; k < 3; ++k) {
    coarse[std::string(kAbg[k]) + "_arcsec"] = summary_json(summarize(masked(d.coarse_abg, k)), u::arcsec);
    fine[std::string(kAbg[k]) + "_arcsec"] = summary_json(summarize(masked(d.fine_abg, k)), u::arcsec);
    fine["filter_sigma_" + std::string(kAbg[k]) + "_arcsec_mean"] =
        num(summarize(masked(d.fine_abg_sigma, k)).mean / u::arcsec);
    fine["filter_sigma_" + std::string(kAbg[k]) + "_arcsec_rms"] = num(rms(masked(d.fine_abg_sigma, k)) / u::arcsec);
  }
  for (int k = 0; k < 3; ++k) {
    fine["drift_error_" + std::string(kXyz[k]) + "_deg_per_h"] =
        summary_json(summarize(masked(d.drift_error, k)), u::deg_per_h);
    fine["bias_error_" + std::string(kXyz[k]) + "_ug"] =
        summary_json(summarize(masked(d.bias_error, k)), u::micro_g);
    fine["filter_sigma_drift_" + std::string(kXyz[k]) + "_deg_per_h_mean"] =
        num(summarize(masked(d.drift_sigma, k)).mean / u::deg_per_h);
    fine["filter_sigma_drift_" + std::string(kXyz[k]) + "_deg_per_h_rms"] = num(rms(masked(d.drift_sigma, k)) / u::deg_per_h);
    fine["filter_sigma_bias_" + std::string(kXyz[k]) + "_ug_mean"] =
        num(summarize(masked(d.bias_sigma, k)).mean / u::micro_g);
    fine["filter_sigma_bias_" + std::string(kXyz[k]) + "_ug_rms"] = num(rms(masked(d.bias_sigma, k)) / u::micro_g);
  }
  {
    const Summary ns = summarize(d.fine_nees);
    double lo = 0, hi = 0;
    chi2_mean_band95(kStates, std::max(1, ns.n), &lo, &hi);
    fine["nees"] = {{"mean", num(ns.mean)}, {"dof", kStates}, {"band95", {lo, hi}},
                    {"consistent", ns.mean >= lo && ns.mean <= hi}};
  }
  j["phases"] = {{"coarse", coarse}, {"fine", fine}};

  // The three coarse solvers on the same samples of every run.
  {
    json cmp = {{"t_s", c.timing.coarse_duration_s}, {"case_solver", to_string(c.coarse.solver)}};
    const CoarseSolver solvers[3] = {CoarseSolver::kPaper, CoarseSolver::kTriad, CoarseSolver::kOptimal};
    for (int s = 0; s < 3; ++s) {
      json js;
      for (int k = 0; k < 3; ++k)
        js[std::string(kAbg[k]) + "_arcsec"] = summary_json(summarize(masked(d.coarse_abg_by_solver[s], k)), u::arcsec);
      cmp[to_string(solvers[s])] = js;
    }
    j["coarse_solver_comparison"] = cmp;
  }

  // Per-run final errors (arcsec), for histograms; null for failed runs.
  {
    json pr = {{"run", json::array()}};
    for (int r = 0; r < d.runs; ++r) pr["run"].push_back(r);
    for (int k = 0; k < 3; ++k) {
      pr["coarse_" + std::string(kAbg[k]) + "_arcsec"] = scaled(masked(d.coarse_abg, k), u::arcsec);
      pr["fine_" + std::string(kAbg[k]) + "_arcsec"] = scaled(masked(d.fine_abg, k), u::arcsec);
    }
    j["per_run"] = pr;
  }

  // Per-epoch envelopes.
  const PhaseEnvelopes ce = coarse_envelopes(d);
  const PhaseEnvelopes fe = fine_envelopes(d);
  json env_c = {{"t_s", d.coarse_t_s}};
  env_c["alpha_arcsec"] = envelope_json(ce.alpha, u::arcsec);
  env_c["beta_arcsec"] = envelope_json(ce.beta, u::arcsec);
  env_c["gamma_arcsec"] = envelope_json(ce.gamma, u::arcsec);
  json env_f = {{"t_s", d.fine_t_s}};
  const Envelope* fa[3] = {&fe.alpha, &fe.beta, &fe.gamma};
  for (int k = 0; k < 3; ++k) {
    json e = envelope_json(*fa[k], u::arcsec);
    e["filter_sigma_mean"] = scaled(fine_series_mean(d, McData::kAbgSigma + k), u::arcsec);
    env_f[std::string(kAbg[k]) + "_arcsec"] = e;
  }
  for (int k = 0; k < 3; ++k) {
    json de = envelope_json(fine_series_envelope(d, McData::kDriftErr + k), u::deg_per_h);
    de["filter_sigma_mean"] = scaled(fine_series_mean(d, McData::kDriftSigma + k), u::deg_per_h);
    env_f["drift_error_" + std::string(kXyz[k]) + "_deg_per_h"] = de;
    json be = envelope_json(fine_series_envelope(d, McData::kBiasErr + k), u::micro_g);
    be["filter_sigma_mean"] = scaled(fine_series_mean(d, McData::kBiasSigma + k), u::micro_g);
    env_f["bias_error_" + std::string(kXyz[k]) + "_ug"] = be;
  }
  {
    const std::vector<double> nees = fine_series_mean(d, McData::kNees);
    double lo = 0, hi = 0;
    chi2_mean_band95(kStates, std::max(1, d.runs - d.failed()), &lo, &hi);
    env_f["nees"] = {{"mean", scaled(nees, 1.0)}, {"band95", {lo, hi}}};
  }
  j["envelopes"] = {{"coarse", env_c}, {"fine", env_f}};

  // Verdicts.
  json verdicts = json::array();
  for (const auto& v : evaluate_claims(c, d)) {
    verdicts.push_back({{"id", v.claim.id},
                        {"phase", v.claim.phase},
                        {"quantity", v.claim.quantity},
                        {"source", v.claim.source},
                        {"bound_arcsec", v.claim.bound_rad / u::arcsec},
                        {"by_time_s", v.claim.by_time_s},
                        {"evaluated_at_s", v.evaluated_at_s},
                        {"decisive_component", v.component},
                        {"three_sigma_arcsec", num(v.three_sigma_rad / u::arcsec)},
                        {"three_sigma_ci95_arcsec", {num(v.ci_lo_rad / u::arcsec), num(v.ci_hi_rad / u::arcsec)}},
                        {"margin_arcsec", num(v.margin_rad / u::arcsec)},
                        {"verdict", to_string(v.verdict)},
                        {"time_to_bound_s", v.time_to_bound_s ? json(*v.time_to_bound_s) : json(nullptr)}});
  }
  j["verdicts"] = verdicts;
  j["paper_table2"] = paper_table2();

  // Analytic static-base limits next to the measurements (NOTES.md, README "Findings").
  {
    const double g = c.gravity.magnitude(c.site);
    const auto& ab = c.accelerometer.bias;
    const auto& db = c.gyro.drift_bias;
    // Horizontal bias 1-sigma: with a uniform azimuth, any n-axis component of an
    // isotropic p-axis bias has the per-axis sigma (mean over axes if not isotropic).
    const double sb = ab.enabled ? ab.sigma.mean() : 0.0;
    const double sd = db.enabled ? db.sigma.mean() : 0.0;
    const double coslat = std::cos(c.site.latitude_rad);
    // Two-epoch solvers (paper, TRIAD): the arc between the epochs, along E, has length
    // g Omega cos L dt; the noise across it (N) of the two samples turns the azimuth.
    const double T = c.timing.torque_period_s;
    const double ta = c.coarse.epoch_a_s > 0 ? c.coarse.epoch_a_s : T;
    const double tb = c.coarse.epoch_b_s > 0 ? c.coarse.epoch_b_s : c.timing.coarse_duration_s;
    const double sa = c.accelerometer.noise_enabled ? c.accelerometer.noise_sigma_mps2 : 0.0;
    const double drift3 = 3.0 * sd / (kOmegaIe * coslat);
    const double noise3 = 3.0 * std::sqrt(2.0) * sa / (g * kOmegaIe * coslat * (tb - ta));
    j["predictions"] = {
        {"coarse_level_three_sigma_bias_floor_arcsec", 3.0 * sb / g / u::arcsec},
        {"coarse_azimuth_three_sigma_drift_floor_arcsec", drift3 / u::arcsec},
        {"coarse_azimuth_three_sigma_two_epoch_noise_arcsec", noise3 / u::arcsec},
        {"coarse_azimuth_three_sigma_two_epoch_arcsec", std::hypot(drift3, noise3) / u::arcsec},
        {"explanation",
         "level = horizontal accelerometer bias / g; azimuth (still platform) = east drift / "
         "(Omega_ie cos L). With the inertial-frame TRIAD/optimal coarse solution the "
         "bias term nabla_E tan L / g of the textbook gyrocompass limit does not appear: "
         "an inertially fixed bias shifts both gravity samples alike (see README). Two-epoch "
         "solvers add the samples' noise across the arc: 3 sqrt(2) sigma_a / (g Omega_ie cos L dt), "
         "in quadrature with the drift term."}};
  }
  {
    // The kept run, for Figs 3-8.
    const RunResult& k = d.kept;
    json s = {{"run", opt.keep_run}, {"ok", k.ok}};
    if (k.ok) {
      json ch = {{"t_s", k.coarse.history_t_s}};
      json fh = json::object();
      std::vector<double> ft;
      for (const auto& ep : k.fine.epochs) ft.push_back(ep.t_s);
      fh["t_s"] = ft;
      for (int q = 0; q < 3; ++q) {
        std::vector<double> cv, fv, fsig;
        for (const auto& a : k.coarse_history_abg) cv.push_back(a(q));
        for (const auto& ep : k.fine.epochs) {
          fv.push_back(ep.abg(q));
          fsig.push_back(ep.abg_sigma(q));
        }
        ch[std::string(kAbg[q]) + "_arcsec"] = scaled(cv, u::arcsec);
        fh[std::string(kAbg[q]) + "_arcsec"] = scaled(fv, u::arcsec);
        fh[std::string(kAbg[q]) + "_sigma_arcsec"] = scaled(fsig, u::arcsec);
      }
      s["coarse"] = ch;
      s["fine"] = fh;
    } else {
      s["failure"] = k.failure;
    }
    j["sample_run"] = s;
  }
  return j;
}

}  // namespace platalign
