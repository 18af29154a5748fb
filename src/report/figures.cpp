#include "report/figures.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "io/format.hpp"
#include "report/cells.hpp"

namespace platalign::report {

namespace {

constexpr const char* kComponentColors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b",
                                            "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#d62728"};

std::vector<double> scaled(std::vector<double> v, double k) {
  for (double& x : v) x *= k;
  return v;
}

bool is_fine(const std::string& phase) { return phase == "fine"; }

/// The claim bounds that apply to one angle of one phase, as horizontal lines.
std::vector<plots::HLine> claim_lines(const JsonReader& d, const std::string& phase,
                                      const std::string& angle) {
  std::vector<plots::HLine> out;
  for (std::size_t i = 0; i < d.size("/verdicts"); ++i) {
    const std::string v = json_child("/verdicts", i);
    if (d.text(v + "/phase") != phase) continue;
    const std::string q = d.text(v + "/quantity");
    const bool applies = (q == "azimuth" && angle == "beta") || (q == "level" && angle != "beta");
    if (!applies) continue;
    plots::HLine h;
    h.y = d.number_or_nan(v + "/bound_arcsec");
    h.title = "claim " + d.text(v + "/id") + ": 3\u03C3 < " + format_number(h.y) + "\u2033 by " +
              format_number(d.number_or_nan(v + "/by_time_s")) + " s";
    h.color = kBoundColor;
    out.push_back(h);
  }
  return out;
}

/// Figs 3-8: the sample run's error angle vs time; fine with the filter's ±3σ.
plots::Plot sample_run_plot(const JsonReader& d, const std::string& phase, const Angle& a,
                            int fig) {
  const std::string base = "/sample_run/" + phase;
  plots::Plot p;
  const bool kept = sample_run_kept(d);
  p.title = "Fig " + std::to_string(fig) + ": " + phase + " alignment error " + a.symbol + " (" +
            a.about + "), " +
            (kept ? "run " + int_span(d, "/sample_run/run").text : "no run succeeded");
  p.x_label = kTimeLabel;
  p.y_label = std::string(a.symbol) + " error (arcsec)";
  if (!kept) return p;  // drawn as "no data"
  auto [t, y] = xy(d, base + "/t_s", base + "/" + a.key + "_arcsec");
  p.series.push_back(
      line(std::string(a.symbol) + " (estimate vs truth: log(C_est C_true\u1D40))", t, y, a.color));
  if (!is_fine(phase)) return p;
  // The filter's initial ±3σ is far wider than the error; frame the error.
  double max_abs = 0.0;
  for (double v : y)
    if (std::isfinite(v)) max_abs = std::max(max_abs, std::abs(v));
  if (max_abs > 0.0) {
    p.y_min = -1.25 * max_abs;
    p.y_max = 1.25 * max_abs;
  }
  const std::string sig_ptr = base + "/" + a.key + "_sigma_arcsec";
  if (d.has(sig_ptr)) {
    auto [t2, sigma] = xy(d, base + "/t_s", sig_ptr);
    p.series.push_back(
        line("filter +3\u03C3", t2, scaled(sigma, 3.0), kFilterColor, plots::Style::kDashed));
    p.series.push_back(
        line("filter \u22123\u03C3", t2, scaled(sigma, -3.0), kFilterColor, plots::Style::kDashed));
  }
  return p;
}

/// Monte Carlo 3σ envelope of one angle (log y) with its 95 % band, the claim bounds,
/// the analytic floor (coarse) and the filter's 3σ (fine).
plots::Plot envelope_plot(const JsonReader& d, const std::string& phase, const Angle& a) {
  const bool fine = is_fine(phase);
  const std::string env = "/envelopes/" + phase + "/" + a.key + "_arcsec";
  const std::string t_ptr = "/envelopes/" + phase + "/t_s";
  plots::Plot p;
  p.title = std::string(fine ? "Fine" : "Coarse") + " " + a.symbol + " (" + a.about +
            "): Monte Carlo 3\u03C3 over " + int_span(d, "/runs/succeeded").text + " runs";
  p.x_label = kTimeLabel;
  p.y_label = std::string(a.symbol) + " 3\u03C3 (arcsec)";
  p.log_y = true;
  auto [t, three_sigma] = xy(d, t_ptr, env + "/three_sigma");
  plots::Series band;
  band.title = "95 % interval of 3\u03C3";
  band.style = plots::Style::kBand;
  band.color = a.color;
  band.x = t;
  band.y = xy(d, t_ptr, env + "/three_sigma_ci95_lo").second;
  band.y_hi = xy(d, t_ptr, env + "/three_sigma_ci95_hi").second;
  p.series.push_back(band);
  p.series.push_back(line("Monte Carlo 3\u03C3", t, three_sigma, a.color));
  if (fine && d.has(env + "/filter_sigma_mean"))
    p.series.push_back(line("filter 3\u03C3 (3 \u00D7 mean of the filter's \u03C3)", t,
                            scaled(xy(d, t_ptr, env + "/filter_sigma_mean").second, 3.0),
                            kFilterColor, plots::Style::kDashed));
  p.hlines = claim_lines(d, phase, a.key);
  if (!fine) {
    const std::string floor_key = a.key == std::string("beta")
                                      ? "/predictions/coarse_azimuth_three_sigma_drift_floor_arcsec"
                                      : "/predictions/coarse_level_three_sigma_bias_floor_arcsec";
    plots::HLine h;
    h.y = d.number_or_nan(floor_key);
    h.title = "analytic 3\u03C3 floor " + format_number(h.y) + "\u2033";
    h.color = kFloorColor;
    h.style = plots::Style::kDotted;
    p.hlines.push_back(h);
  }
  return p;
}

/// The final errors of one angle over the runs, with the normal density of the same
/// mean and standard deviation.
plots::Plot histogram_plot(const JsonReader& d, const std::string& phase, const Angle& a) {
  const std::vector<double> v = d.numbers_or_nan("/per_run/" + phase + "_" + a.key + "_arcsec");
  std::size_t n = 0;
  for (double x : v) n += std::isfinite(x) ? 1 : 0;
  const int bins =
      std::clamp(static_cast<int>(std::ceil(2.0 * std::cbrt(static_cast<double>(n)))), 5, 60);
  double w = 0.0;
  plots::Series h = plots::histogram(v, bins, &w);
  h.title = "runs per bin";
  h.color = a.color;
  plots::Plot p;
  p.title = "Final " + phase + " " + a.symbol +
            " error at t = " + format_number(d.number_or_nan("/phases/" + phase + "/t_s")) +
            " s, " + std::to_string(n) + " runs";
  p.x_label = std::string(a.symbol) + " error (arcsec)";
  p.y_label = "runs per bin";
  p.box_width = w;
  p.series.push_back(std::move(h));
  const std::string summary = "/phases/" + phase + "/" + a.key + "_arcsec";
  const double mean = d.number_or_nan(summary + "/mean");
  const double sd = d.number_or_nan(summary + "/std");
  if (std::isfinite(mean) && std::isfinite(sd) && sd > 0.0 && w > 0.0 && !p.series[0].x.empty()) {
    plots::Series g = line("normal(mean, std) \u00D7 runs \u00D7 bin width", {}, {}, kFilterColor);
    const double lo = std::min(p.series[0].x.front() - w, mean - 4 * sd);
    const double hi = std::max(p.series[0].x.back() + w, mean + 4 * sd);
    for (int k = 0; k <= 200; ++k) {
      const double x = lo + (hi - lo) * k / 200.0;
      const double z = (x - mean) / sd;
      g.x.push_back(x);
      g.y.push_back(static_cast<double>(n) * w * std::exp(-0.5 * z * z) /
                    (sd * std::sqrt(2.0 * std::numbers::pi)));
    }
    p.series.push_back(std::move(g));
  }
  return p;
}

/// One estimated state block: estimation-error 3σ vs time per component, with the
/// filter's 3σ.
plots::Plot state_plot(const JsonReader& d, const StateBlock& b) {
  plots::Plot p;
  p.title =
      "Fine: " + b.title + " " + b.symbol + " estimation error (truth \u2212 estimate), 3\u03C3";
  p.x_label = kTimeLabel;
  p.y_label = b.symbol + " error 3\u03C3 (" + b.unit_label + ")";
  p.log_y = true;
  for (std::size_t k = 0; k < b.components.size(); ++k) {
    const std::string& c = b.components[k];
    const std::string color = kComponentColors[k % std::size(kComponentColors)];
    const std::string env = "/envelopes/fine/" + b.summary_key(c);
    auto [t, three_sigma] = xy(d, "/envelopes/fine/t_s", env + "/three_sigma");
    if (d.has(env + "/filter_sigma_mean"))
      p.series.push_back(
          line(c + ": filter 3\u03C3", t,
               scaled(xy(d, "/envelopes/fine/t_s", env + "/filter_sigma_mean").second, 3.0), color,
               plots::Style::kDashed));
    p.series.push_back(
        line(c + ": Monte Carlo 3\u03C3", std::move(t), std::move(three_sigma), color));
  }
  return p;
}

/// The mean NEES over the runs against its 95 % band and the dof (the state count).
plots::Plot nees_plot(const JsonReader& d) {
  const std::string dof = int_span(d, "/phases/fine/nees/dof").text;
  plots::Plot p;
  p.title = "Fine: mean NEES over the runs (" + dof + " states) and its 95 % band";
  p.x_label = kTimeLabel;
  p.y_label = "mean NEES (dimensionless)";
  p.key_position = "bottom right";
  auto [t, nees] = xy(d, "/envelopes/fine/t_s", "/envelopes/fine/nees/mean");
  p.series.push_back(line("mean NEES", t, nees, "#9467bd"));
  for (std::size_t k = 0; k < 2; ++k) {
    plots::HLine h;
    h.y = d.number_or_nan(json_child("/envelopes/fine/nees/band95", k));
    h.title = k == 0 ? "95 % band for the mean of N \u03C7\u00B2(" + dof + ")" : "";
    h.color = kFloorColor;
    p.hlines.push_back(h);
  }
  plots::HLine level;
  level.y = d.number_or_nan("/phases/fine/nees/dof");
  level.title = "dof";
  level.color = kFilterColor;
  level.style = plots::Style::kDotted;
  p.hlines.push_back(level);
  return p;
}

/// The linear covariance analysis's 3σ of α, β, γ (dashed) over the Monte Carlo's 3σ with
/// its 95 % band (solid, shaded), one phase; the Monte Carlo alone where the report has no
/// covariance analysis.
plots::Plot covariance_plot(const JsonReader& d, const std::string& phase) {
  const bool fine = is_fine(phase);
  plots::Plot p;
  const bool have =
      d.has("/covariance_analysis/available") && d.boolean("/covariance_analysis/available");
  p.title = std::string(fine ? "Fine" : "Coarse") +
            ": linear covariance analysis 3\u03C3 (dashed) on the Monte Carlo 3\u03C3 and its "
            "95 % band" +
            (have ? "" : " (this report has no covariance analysis)");
  p.x_label = kTimeLabel;
  p.y_label = "3\u03C3 (arcsec)";
  p.log_y = true;
  const std::string t_ptr = "/envelopes/" + phase + "/t_s";
  for (const Angle& a : kAngles) {
    const std::string env = "/envelopes/" + phase + "/" + a.key + "_arcsec";
    auto [t, three_sigma] = xy(d, t_ptr, env + "/three_sigma");
    plots::Series band;
    band.title = std::string(a.symbol) + ": Monte Carlo 95 % interval";
    band.style = plots::Style::kBand;
    band.color = a.color;
    band.x = t;
    band.y = xy(d, t_ptr, env + "/three_sigma_ci95_lo").second;
    band.y_hi = xy(d, t_ptr, env + "/three_sigma_ci95_hi").second;
    p.series.push_back(band);
    p.series.push_back(line(std::string(a.symbol) + ": Monte Carlo", t, three_sigma, a.color));
    if (have) {
      const std::string lc = "/covariance_analysis/" + phase;
      auto [tl, yl] = xy(d, lc + "/t_s", lc + "/" + a.key + "_arcsec/three_sigma");
      p.series.push_back(line(std::string(a.symbol) + ": covariance analysis", tl, yl, a.color,
                              plots::Style::kDashed));
    }
  }
  return p;
}

}  // namespace

bool sample_run_kept(const JsonReader& d) {
  // Reports before the first-successful-run rule kept run 0 even when it failed.
  return d.boolean("/sample_run/ok");
}

std::pair<std::vector<double>, std::vector<double>> xy(const JsonReader& d,
                                                       const std::string& x_ptr,
                                                       const std::string& y_ptr) {
  auto x = d.numbers_or_nan(x_ptr);
  auto y = d.numbers_or_nan(y_ptr);
  if (x.size() != y.size())
    d.fail(y_ptr, "has " + std::to_string(y.size()) + " entries, " + x_ptr + " has " +
                      std::to_string(x.size()));
  return {std::move(x), std::move(y)};
}

plots::Series line(std::string title, std::vector<double> x, std::vector<double> y,
                   const std::string& color, plots::Style style) {
  plots::Series s;
  s.title = std::move(title);
  s.x = std::move(x);
  s.y = std::move(y);
  s.color = color;
  s.style = style;
  return s;
}

std::vector<FigureSpec> case_figure_table(const std::vector<StateBlock>& layout, bool per_run) {
  namespace fb = figure_block;
  std::vector<FigureSpec> t;
  int fig = 3;  // the paper's Figs 3-5 (coarse) and 6-8 (fine)
  for (const std::string phase : {"coarse", "fine"})
    for (const Angle& a : kAngles) {
      const int n = fig++;
      t.push_back({"fig" + std::to_string(n) + "_" + phase + "_" + a.key, fb::kSampleRun,
                   [phase, a, n](const JsonReader& d) { return sample_run_plot(d, phase, a, n); }});
    }
  for (const std::string phase : {"coarse", "fine"})
    for (const Angle& a : kAngles)
      t.push_back({"envelope_" + phase + "_" + a.key,
                   is_fine(phase) ? fb::kEnvelopesFine : fb::kEnvelopesCoarse,
                   [phase, a](const JsonReader& d) { return envelope_plot(d, phase, a); }});
  for (const std::string phase : {"coarse", "fine"})
    for (const Angle& a : kAngles)
      if (per_run)
        t.push_back({"hist_" + phase + "_" + a.key, fb::kHistograms,
                     [phase, a](const JsonReader& d) { return histogram_plot(d, phase, a); }});
  for (const StateBlock& b : estimated_blocks(layout))
    t.push_back({"envelope_fine_" + b.id, fb::kStates,
                 [b](const JsonReader& d) { return state_plot(d, b); }});
  for (const std::string phase : {"coarse", "fine"})
    t.push_back({"lincov_" + phase, is_fine(phase) ? fb::kEnvelopesFine : fb::kEnvelopesCoarse,
                 [phase](const JsonReader& d) { return covariance_plot(d, phase); }});
  t.push_back({"nees_fine", fb::kNees, [](const JsonReader& d) { return nees_plot(d); }});
  return t;
}

std::vector<FigureRef> CaseFigures::in(const std::string& block) const {
  std::vector<FigureRef> out;
  for (std::size_t i = 0; i < specs.size(); ++i)
    if (specs[i].block == block) out.push_back({plots[i].name, plots[i].title});
  return out;
}

CaseFigures build_case_figures(const JsonReader& d) {
  CaseFigures f;
  f.specs = case_figure_table(state_layout(d), d.has("/per_run"));
  for (const FigureSpec& s : f.specs) {
    plots::Plot p = s.build(d);
    p.name = s.name;
    f.plots.push_back(std::move(p));
  }
  return f;
}

}  // namespace platalign::report
