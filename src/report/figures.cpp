#include "report/figures.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>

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

plots::Plot small_plot() {
  plots::Plot p;
  p.width_px = kSmallWidth;
  p.height_px = kSmallHeight;
  p.title_on_canvas = false;
  p.key_position = "below horizontal";  // never over a curve or a labelled bound
  return p;
}

/// The 95 % interval of the Monte Carlo 3σ of the envelope at `env` (a summary with
/// three_sigma_ci95_lo/hi over t_ptr) as a shaded band.
plots::Series band_series(const JsonReader& d, const std::string& t_ptr, const std::string& env,
                          const std::string& color, std::string title = "") {
  plots::Series band;
  band.title = std::move(title);
  band.style = plots::Style::kBand;
  band.color = color;
  band.x = d.numbers_or_nan(t_ptr);
  band.y = xy(d, t_ptr, env + "/three_sigma_ci95_lo").second;
  band.y_hi = xy(d, t_ptr, env + "/three_sigma_ci95_hi").second;
  return band;
}

plots::Plot large_plot() {
  plots::Plot p;
  p.width_px = kLargeWidth;
  p.height_px = kLargeHeight;
  p.title_on_canvas = false;
  return p;
}

/// The claim bounds that apply to one angle of one phase, as horizontal lines.
std::vector<plots::HLine> claim_lines(const JsonReader& d, const std::string& phase,
                                      const std::string& angle, bool single_run = false) {
  std::vector<plots::HLine> out;
  for (std::size_t i = 0; i < d.size("/verdicts"); ++i) {
    const std::string v = json_child("/verdicts", i);
    if (d.text(v + "/phase") != phase) continue;
    const std::string q = d.text(v + "/quantity");
    const bool applies = (q == "azimuth" && angle == "beta") || (q == "level" && angle != "beta");
    if (!applies) continue;
    plots::HLine h;
    h.y = d.number_or_nan(v + "/bound_arcsec");
    // On one run's error the bound is a scale, not a test: the claim is on the 3σ over
    // the runs.
    h.label = (single_run ? "3\u03C3 over the runs < " : "claim " + d.text(v + "/id") + ": ") +
              format_number(h.y) + "\u2033 by " + format_number(d.number_or_nan(v + "/by_time_s")) +
              " s" + (single_run ? " (claim " + d.text(v + "/id") + ")" : "");
    h.color = kBoundColor;
    out.push_back(h);
  }
  return out;
}

/// Figs 3-8: the sample run's |error angle| vs time (log), with the claim bounds; fine
/// with the filter's 3σ.
plots::Plot sample_run_plot(const JsonReader& d, const std::string& phase, const Angle& a,
                            int fig) {
  const std::string base = "/sample_run/" + phase;
  plots::Plot p = small_plot();
  const bool kept = sample_run_kept(d);
  p.title = "Fig " + std::to_string(fig) + ": " + phase + " |" + a.symbol + "| (" + a.about +
            "), " + (kept ? "run " + int_span(d, "/sample_run/run").text : "no run succeeded");
  p.x_label = kTimeLabel;
  p.y_label = "|" + std::string(a.symbol) + " error| (arcsec)";
  p.log_y = true;
  if (!kept) return p;  // drawn as "no data"
  auto [t, y] = xy(d, base + "/t_s", base + "/" + a.key + "_arcsec");
  double max_abs = 0.0, min_abs = INFINITY;
  for (double& v : y) {
    v = std::abs(v);
    if (std::isfinite(v) && v > 0.0) {
      max_abs = std::max(max_abs, v);
      min_abs = std::min(min_abs, v);
    }
  }
  // A signed error passes through zero: on a log axis |error| dips without limit there;
  // four decades below its largest value is what the eye can use.
  if (max_abs > 0.0 && min_abs < 1e-4 * max_abs) p.y_min = 1e-4 * max_abs;
  p.series.push_back(line("|" + std::string(a.symbol) + "|", t, y, a.color));
  p.hlines = claim_lines(d, phase, a.key, true);
  if (!is_fine(phase)) return p;
  const std::string sig_ptr = base + "/" + a.key + "_sigma_arcsec";
  if (d.has(sig_ptr)) {
    auto [t2, sigma] = xy(d, base + "/t_s", sig_ptr);
    p.series.push_back(
        line("filter 3\u03C3", t2, scaled(sigma, 3.0), kFilterColor, plots::Style::kDashed));
  }
  return p;
}

/// Monte Carlo 3σ envelope of one angle (log y) with its 95 % band, the claim bounds,
/// the analytic floor (coarse) and the filter's 3σ (fine).
plots::Plot envelope_plot(const JsonReader& d, const std::string& phase, const Angle& a) {
  const bool fine = is_fine(phase);
  const std::string env = "/envelopes/" + phase + "/" + a.key + "_arcsec";
  const std::string t_ptr = "/envelopes/" + phase + "/t_s";
  plots::Plot p = small_plot();
  p.title = std::string(fine ? "Fine" : "Coarse") + " " + a.symbol + " (" + a.about +
            "): Monte Carlo 3\u03C3 over " + int_span(d, "/runs/succeeded").text + " runs";
  p.x_label = kTimeLabel;
  p.y_label = std::string(a.symbol) + " 3\u03C3 (arcsec)";
  p.log_y = true;
  auto [t, three_sigma] = xy(d, t_ptr, env + "/three_sigma");
  p.series.push_back(band_series(d, t_ptr, env, a.color, "95 % interval"));
  p.series.push_back(line("Monte Carlo 3\u03C3", t, three_sigma, a.color));
  if (fine && d.has(env + "/filter_sigma_mean"))
    p.series.push_back(line("filter 3\u03C3", t,
                            scaled(xy(d, t_ptr, env + "/filter_sigma_mean").second, 3.0),
                            kFilterColor, plots::Style::kDashed));
  p.hlines = claim_lines(d, phase, a.key);
  if (!fine) {
    const std::string floor_key = a.key == std::string("beta")
                                      ? "/predictions/coarse_azimuth_three_sigma_drift_floor_arcsec"
                                      : "/predictions/coarse_level_three_sigma_bias_floor_arcsec";
    plots::HLine h;
    h.y = d.number_or_nan(floor_key);
    h.label = "analytic 3\u03C3 floor " + format_number(h.y) + "\u2033";
    h.label_side = plots::LabelSide::kBelowRight;
    h.color = kFloorColor;
    h.style = plots::Style::kDotted;
    p.hlines.push_back(h);
  }
  // Framed on what is judged: from below the lowest of the interval, the bounds, the
  // floors and the filter's 3σ up to ten times the final interval (or three times the
  // highest bound or floor), so
  // the 95 % interval is a visible ribbon; the first seconds' descent from the prior runs
  // off the top (the summary's figure and Figs 3-8 show it whole).
  {
    double lo = INFINITY, hi = 0.0, final_hi = NAN;
    const auto take = [&](const std::vector<double>& v) {
      for (double x : v)
        if (std::isfinite(x) && x > 0.0) lo = std::min(lo, x);
    };
    take(p.series[0].y);
    if (p.series.size() > 2) take(p.series[2].y);
    for (const plots::HLine& h : p.hlines) {
      if (std::isfinite(h.y) && h.y > 0.0) {
        lo = std::min(lo, h.y);
        hi = std::max(hi, 3.0 * h.y);
      }
    }
    for (auto it = p.series[0].y_hi.rbegin(); it != p.series[0].y_hi.rend(); ++it)
      if (std::isfinite(*it)) {
        final_hi = *it;
        break;
      }
    if (std::isfinite(final_hi)) hi = std::max(hi, 10.0 * final_hi);
    if (std::isfinite(lo) && hi > lo) {
      p.y_min = 0.6 * lo;
      p.y_max = hi;
    }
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
  plots::Plot p = small_plot();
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
    plots::Series g = line("normal(mean, std)", {}, {}, kFilterColor);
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
  plots::Plot p = large_plot();
  p.title = "Fine: " + b.title + " " + b.symbol +
            " estimation error (truth \u2212 estimate): Monte Carlo 3\u03C3 (solid, 95 % "
            "interval shaded) and the filter's 3\u03C3 (dashed)";
  // Three entries sit in a corner; a 3 x 3 block's nine go below, off the curves.
  p.key_position = b.components.size() <= 3 ? "top right opaque" : "below horizontal";
  p.x_label = kTimeLabel;
  p.y_label = b.symbol + " error 3\u03C3 (" + b.unit_label + ")";
  p.log_y = true;
  for (std::size_t k = 0; k < b.components.size(); ++k) {
    const std::string& c = b.components[k];
    const std::string color = kComponentColors[k % std::size(kComponentColors)];
    const std::string env = "/envelopes/fine/" + b.summary_key(c);
    const std::string t_ptr = "/envelopes/fine/t_s";
    auto [t, three_sigma] = xy(d, t_ptr, env + "/three_sigma");
    if (d.has(env + "/three_sigma_ci95_lo")) p.series.push_back(band_series(d, t_ptr, env, color));
    if (d.has(env + "/filter_sigma_mean"))
      p.series.push_back(line("", t, scaled(xy(d, t_ptr, env + "/filter_sigma_mean").second, 3.0),
                              color, plots::Style::kDashed));
    // One legend entry per component; the styles are in the caption.
    p.series.push_back(line(b.symbol + "," + c, std::move(t), std::move(three_sigma), color));
  }
  return p;
}

/// The mean NEES over the runs against its 95 % band and the dof (the state count).
plots::Plot nees_plot(const JsonReader& d) {
  const std::string dof = int_span(d, "/phases/fine/nees/dof").text;
  plots::Plot p = large_plot();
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
  plots::Plot p = large_plot();
  const bool have =
      d.has("/covariance_analysis/available") && d.boolean("/covariance_analysis/available");
  p.title = std::string(fine ? "Fine" : "Coarse") +
            ": linear covariance analysis 3\u03C3 (dashed) on the Monte Carlo 3\u03C3 and its "
            "95 % band" +
            (have ? "" : " (no covariance analysis: the Monte Carlo alone)");
  p.x_label = kTimeLabel;
  p.y_label = "3\u03C3 (arcsec)";
  p.log_y = true;
  p.key_position = "top right opaque";
  const std::string t_ptr = "/envelopes/" + phase + "/t_s";
  for (const Angle& a : kAngles) {
    const std::string env = "/envelopes/" + phase + "/" + a.key + "_arcsec";
    auto [t, three_sigma] = xy(d, t_ptr, env + "/three_sigma");
    // No legend entry: one per angle, on its line; the styles are in the title.
    p.series.push_back(band_series(d, t_ptr, env, a.color));
    p.series.push_back(line(std::string(a.symbol) + " (" + a.about + ")", t, three_sigma, a.color));
    if (have) {
      const std::string lc = "/covariance_analysis/" + phase;
      auto [tl, yl] = xy(d, lc + "/t_s", lc + "/" + a.key + "_arcsec/three_sigma");
      p.series.push_back(line("", tl, yl, a.color, plots::Style::kDashed));
    }
  }
  return p;
}

/// The summary's figure: level (max of α, γ) and azimuth (β) Monte Carlo 3σ over the
/// whole alignment, coarse then fine, on log axes, each with its 95 % interval; every
/// claim's bound over its phase and its time to bound (or "never") marked.
plots::Plot headline_plot(const JsonReader& d) {
  plots::Plot p = large_plot();
  p.title = "Level and azimuth Monte Carlo 3\u03C3 over the whole alignment (" +
            int_span(d, "/runs/succeeded").text +
            " runs), against every claim's bound; dots: time to bound";
  p.x_label = "time since start of alignment (s, log scale)";
  p.y_label = "3\u03C3 (arcsec)";
  p.log_x = true;
  p.log_y = true;
  // Bottom left: before the first second and below the finest 3σ there is nothing to hide.
  p.key_position = "bottom left";
  struct Quantity {
    const char* id;
    const char* legend;
    const char* color;
  };
  constexpr Quantity kLevel{"level", "level 3\u03C3 = max(\u03B1, \u03B3)", "#1f77b4"};
  constexpr Quantity kAzimuth{"azimuth", "azimuth 3\u03C3 = \u03B2", "#ff7f0e"};
  std::map<std::string, std::pair<double, double>> phase_span;  // first and last epoch
  plots::Series level = line(kLevel.legend, {}, {}, kLevel.color);
  plots::Series azimuth = line(kAzimuth.legend, {}, {}, kAzimuth.color);
  plots::Series level_band, azimuth_band;
  for (plots::Series* b : {&level_band, &azimuth_band}) b->style = plots::Style::kBand;
  level_band.color = kLevel.color;
  azimuth_band.color = kAzimuth.color;
  level_band.title = "95 % intervals";
  for (const std::string phase : {"coarse", "fine"}) {
    const std::string e = "/envelopes/" + phase;
    const std::vector<double> t = d.numbers_or_nan(e + "/t_s");
    const auto get = [&](const char* angle, const char* stat) {
      return xy(d, e + "/t_s", e + "/" + angle + "_arcsec/" + stat).second;
    };
    const auto a3 = get("alpha", "three_sigma"), a_lo = get("alpha", "three_sigma_ci95_lo"),
               a_hi = get("alpha", "three_sigma_ci95_hi");
    const auto b3 = get("beta", "three_sigma"), b_lo = get("beta", "three_sigma_ci95_lo"),
               b_hi = get("beta", "three_sigma_ci95_hi");
    const auto g3 = get("gamma", "three_sigma"), g_lo = get("gamma", "three_sigma_ci95_lo"),
               g_hi = get("gamma", "three_sigma_ci95_hi");
    if (!t.empty()) phase_span[phase] = {t.front(), t.back()};
    for (std::size_t k = 0; k < t.size(); ++k) {
      // The level is the larger angle, its interval that angle's (the verdicts' rule).
      const bool alpha_decides = !(g3[k] > a3[k]);
      level.x.push_back(t[k]);
      level.y.push_back(alpha_decides ? a3[k] : g3[k]);
      level_band.x.push_back(t[k]);
      level_band.y.push_back(alpha_decides ? a_lo[k] : g_lo[k]);
      level_band.y_hi.push_back(alpha_decides ? a_hi[k] : g_hi[k]);
      azimuth.x.push_back(t[k]);
      azimuth.y.push_back(b3[k]);
      azimuth_band.x.push_back(t[k]);
      azimuth_band.y.push_back(b_lo[k]);
      azimuth_band.y_hi.push_back(b_hi[k]);
    }
    // A gap between the phases: the coarse and the fine estimates are different solutions.
    for (plots::Series* s : {&level, &azimuth, &level_band, &azimuth_band}) {
      s->x.push_back(NAN);
      s->y.push_back(NAN);
      if (s->style == plots::Style::kBand) s->y_hi.push_back(NAN);
    }
  }
  p.series = {level_band, azimuth_band, level, azimuth};
  // The time axis (log): a marker's text goes to the left of its point in the right part
  // of the plot, so it stays on the canvas.
  double t_first = INFINITY, t_last = 0.0;
  for (const auto& [phase, span] : phase_span) {
    if (span.first > 0.0) t_first = std::min(t_first, span.first);
    t_last = std::max(t_last, span.second);
  }
  const auto text_left = [&](double x) {
    if (!(x > 0.0) || !(t_last > t_first)) return false;
    return std::log(x / t_first) > 0.8 * std::log(t_last / t_first);
  };
  std::set<std::string> legend_done;
  for (std::size_t i = 0; i < d.size("/verdicts"); ++i) {
    const std::string v = json_child("/verdicts", i);
    const std::string phase = d.text(v + "/phase");
    const bool is_level = d.text(v + "/quantity") == "level";
    const Quantity& q = is_level ? kLevel : kAzimuth;
    const double bound = d.number_or_nan(v + "/bound_arcsec");
    const double by = d.number_or_nan(v + "/by_time_s");
    const auto span = phase_span.find(phase);
    if (span == phase_span.end() || !std::isfinite(bound)) continue;
    const bool first_of_quantity = legend_done.insert(q.id).second;
    plots::Series seg =
        line(first_of_quantity ? std::string(q.id) + " bounds (over their phase)" : "",
             {span->second.first, std::max(span->second.first, by)}, {bound, bound}, q.color,
             plots::Style::kDashed);
    seg.width = 2.0;
    p.series.push_back(seg);
    plots::Marker m;
    const std::string id = d.text(v + "/id");
    if (d.at(v + "/time_to_bound_s").is_null()) {
      m.x = by;
      m.y = bound;
      m.point_type = 2;
      m.color = kBoundColor;
      m.text = id + " < " + format_number(bound) + "\u2033: never";
    } else {
      m.x = d.number_or_nan(v + "/time_to_bound_s");
      m.y = bound;
      m.color = q.color;
      m.text = id + " < " + format_number(bound) + "\u2033 at " + format_number(m.x) + " s";
    }
    // Coarse text to the left: the coarse window's end is where the fine phase begins.
    m.text_left = !is_fine(phase) || text_left(m.x);
    p.markers.push_back(m);
  }
  if (const auto c = phase_span.find("coarse"); c != phase_span.end())
    p.vlines.push_back({c->second.second, "coarse | fine", kFloorColor});
  return p;
}

}  // namespace

bool is_small(const plots::Plot& p) { return p.width_px <= kSmallWidth; }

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
  t.push_back({"headline", fb::kHeadline, [](const JsonReader& d) { return headline_plot(d); }});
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
    t.push_back({"lincov_" + phase, fb::kCovariance,
                 [phase](const JsonReader& d) { return covariance_plot(d, phase); }});
  t.push_back({"nees_fine", fb::kNees, [](const JsonReader& d) { return nees_plot(d); }});
  return t;
}

std::vector<FigureRef> CaseFigures::in(const std::string& block) const {
  std::vector<FigureRef> out;
  for (std::size_t i = 0; i < specs.size(); ++i)
    if (specs[i].block == block) out.push_back({plots[i].name, plots[i].title, is_small(plots[i])});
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
