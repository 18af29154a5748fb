// The pages of a design study (study.json of `platalign sweep`).
#include <algorithm>
#include <cmath>
#include <map>

#include "io/files.hpp"
#include "io/format.hpp"
#include "io/study_schema.hpp"
#include "report/cells.hpp"
#include "report/figures.hpp"
#include "report/layout.hpp"
#include "report/page.hpp"
#include "report/pages.hpp"
#include "report/plots.hpp"
#include "report/study_report.hpp"

namespace platalign {

namespace fs = std::filesystem;
using report::Cell;
using report::cell;
using report::num_span;
using report::Page;
using report::Span;
using report::str_span;
using report::Table;
using report::text_span;

namespace {

constexpr const char* kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                    "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
constexpr std::size_t kMaxGroups = 10;  ///< curves per figure before the rest are left out
constexpr std::size_t kMaxEnvelopes = 12;

struct Axis {
  std::string key, label, unit, spacing;
  bool numeric = true;
  std::vector<double> x;  ///< the value (numeric axis) or the value's index
  std::vector<std::string> labels;
  std::string title() const { return label + (unit.empty() ? "" : " (" + unit + ")"); }
};

struct ClaimInfo {
  std::string id, phase, quantity;
  double bound = NAN;
};

struct Point {
  std::string ptr;  ///< /points/i
  std::vector<std::size_t> vi;
  bool ok = false;
};

struct Study {
  const JsonReader& d;
  std::vector<Axis> axes;
  std::vector<ClaimInfo> claims;
  std::vector<Point> points;
  bool grid = true;
  bool lincov = false;  ///< /study/method "covariance": linear covariance analysis, no runs
};

Study read_study(const JsonReader& d) {
  Study s{d,
          {},
          {},
          {},
          d.text("/study/combine") == "grid",
          d.choice("/study/method", {"monte_carlo", "covariance"}) == "covariance"};
  for (std::size_t a = 0; a < d.size("/axes"); ++a) {
    const std::string p = json_child("/axes", a);
    Axis ax;
    ax.key = d.text(p + "/key");
    ax.label = d.text(p + "/label");
    ax.unit = d.text(p + "/unit");
    ax.spacing = d.text(p + "/spacing");
    ax.numeric = d.boolean(p + "/numeric");
    const std::size_t n = d.size(p + "/values");
    if (d.size(p + "/value_labels") != n)
      d.fail(p + "/value_labels", "has " + std::to_string(d.size(p + "/value_labels")) +
                                      " entries for " + std::to_string(n) + " values");
    for (std::size_t k = 0; k < n; ++k) {
      ax.x.push_back(ax.numeric ? d.number(json_child(p + "/values", k)) : static_cast<double>(k));
      ax.labels.push_back(d.text(json_child(p + "/value_labels", k)));
    }
    s.axes.push_back(std::move(ax));
  }
  for (std::size_t c = 0; c < d.size("/claims"); ++c) {
    const std::string p = json_child("/claims", c);
    s.claims.push_back({d.text(p + "/id"), d.text(p + "/phase"), d.text(p + "/quantity"),
                        d.number_or_nan(p + "/bound_arcsec")});
  }
  for (std::size_t i = 0; i < d.size("/points"); ++i) {
    const std::string p = json_child("/points", i);
    Point pt;
    pt.ptr = p;
    pt.ok = d.choice(p + "/status", {"ok", "failed"}) == "ok";
    if (d.size(p + "/value_index") != s.axes.size())
      d.fail(p + "/value_index", "expected one index per axis");
    for (std::size_t a = 0; a < s.axes.size(); ++a) {
      const long long k = d.integer(json_child(p + "/value_index", a));
      if (k < 0 || static_cast<std::size_t>(k) >= s.axes[a].x.size())
        d.fail(json_child(p + "/value_index", a), "out of the axis's values");
      pt.vi.push_back(static_cast<std::size_t>(k));
    }
    if (pt.ok) {
      (void)d.at(p + "/phases");
      (void)d.size(p + "/verdicts");
    } else {
      (void)d.text(p + "/reason");
    }
    s.points.push_back(std::move(pt));
  }
  return s;
}

/// The verdict of claim `id` at a point ("" if it has none).
std::string verdict_ptr(const Study& s, const Point& p, const std::string& id) {
  if (!p.ok) return "";
  for (std::size_t k = 0; k < s.d.size(p.ptr + "/verdicts"); ++k) {
    const std::string v = json_child(p.ptr + "/verdicts", k);
    if (s.d.text(v + "/id") == id) return v;
  }
  return "";
}

/// The points grouped by the values of every axis but `a` (zip: one group), each group
/// ordered along `a`; with the group's name.
std::vector<std::pair<std::string, std::vector<const Point*>>> groups_along(const Study& s,
                                                                            std::size_t a) {
  std::map<std::vector<std::size_t>, std::vector<const Point*>> g;
  for (const Point& p : s.points) {
    std::vector<std::size_t> k;
    if (s.grid)
      for (std::size_t b = 0; b < s.axes.size(); ++b)
        if (b != a) k.push_back(p.vi[b]);
    g[k].push_back(&p);
  }
  std::vector<std::pair<std::string, std::vector<const Point*>>> out;
  for (auto& [k, pts] : g) {
    std::sort(pts.begin(), pts.end(),
              [a](const Point* x, const Point* y) { return x->vi[a] < y->vi[a]; });
    std::string name;
    if (s.grid)
      for (std::size_t b = 0, j = 0; b < s.axes.size(); ++b)
        if (b != a) {
          name += (name.empty() ? "" : ", ") + s.axes[b].label + " " + s.axes[b].labels[k[j]];
          ++j;
        }
    out.push_back({name, pts});
    if (out.size() == kMaxGroups) break;
  }
  return out;
}

plots::Plot axis_plot(const Study& s, std::size_t a, const std::string& name) {
  plots::Plot p;
  p.name = name;
  p.x_label = s.axes[a].title();
  p.log_x = s.axes[a].spacing == "log";
  p.width_px = 640;  // two to a row (report/page.cpp): text at its drawn size
  p.height_px = 440;
  p.key_position = "below";
  if (!s.axes[a].numeric)
    for (std::size_t k = 0; k < s.axes[a].x.size(); ++k)
      p.x_tics.push_back({s.axes[a].x[k], s.axes[a].labels[k]});
  return p;
}

std::string file_stem(std::size_t a) { return "axis" + std::to_string(a); }

std::string safe_id(const std::string& id) {
  std::string out;
  for (char ch : id) out += std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' ? ch : '_';
  return out;
}

/// 3σ of α β γ of one phase vs axis a, with the 95 % band (one group: every angle's band;
/// several: one colour per group, α dotted, β solid, γ dashed, no bands).
plots::Plot three_sigma_plot(const Study& s, std::size_t a, const std::string& phase) {
  plots::Plot p = axis_plot(s, a, file_stem(a) + "_" + phase + "_three_sigma");
  p.title = std::string(phase == "coarse" ? "Coarse" : "Fine") + " 3\u03C3 vs " + s.axes[a].label +
            (s.lincov ? " (linear covariance, the attitude sample's 95 % interval shaded)"
                      : " (Monte Carlo, 95 % interval shaded)");
  p.y_label = "3\u03C3 at the end of the " + phase + " phase (arcsec)";
  p.log_y = true;
  const auto groups = groups_along(s, a);
  const bool one = groups.size() == 1;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    for (const report::Angle& ang : report::kAngles) {
      plots::Series line, band, dots;
      const std::string base = "/phases/" + phase + "/" + ang.key + "_arcsec";
      for (const Point* pt : groups[g].second) {
        const double x = s.axes[a].x[pt->vi[a]];
        const double y = pt->ok ? s.d.number_or_nan(pt->ptr + base + "/three_sigma") : NAN;
        line.x.push_back(x);
        line.y.push_back(y);
        band.x.push_back(x);
        band.y.push_back(pt->ok ? s.d.number_or_nan(pt->ptr + base + "/three_sigma_ci95/0") : NAN);
        band.y_hi.push_back(pt->ok ? s.d.number_or_nan(pt->ptr + base + "/three_sigma_ci95/1")
                                   : NAN);
      }
      const std::string color = one ? ang.color : kPalette[g % std::size(kPalette)];
      line.color = dots.color = band.color = color;
      line.title = ang.symbol + std::string(" ") + ang.about + (one ? "" : ", " + groups[g].first);
      line.style = !s.axes[a].numeric                      ? plots::Style::kPoints
                   : one || ang.key == std::string("beta") ? plots::Style::kLine
                   : ang.key == std::string("alpha")       ? plots::Style::kDotted
                                                           : plots::Style::kDashed;
      if (line.style == plots::Style::kPoints) line.point_size = 1.2;
      dots.x = line.x;
      dots.y = line.y;
      dots.style = plots::Style::kPoints;
      dots.point_size = 0.6;
      band.style = plots::Style::kBand;
      if (one) p.series.push_back(band);
      p.series.push_back(line);
      if (line.style != plots::Style::kPoints) p.series.push_back(dots);
    }
  }
  return p;
}

/// The claim's evaluation horizon at a point: its by_time_s (the end of the phase when the
/// case gives none), where "never reached" is drawn.
double horizon(const Study& s, const std::string& v) { return s.d.number_or_nan(v + "/by_time_s"); }

plots::Plot time_to_bound_plot(const Study& s, std::size_t a, const ClaimInfo& c) {
  plots::Plot p = axis_plot(s, a, file_stem(a) + "_time_to_bound_" + safe_id(c.id));
  p.title = "Time to " + c.phase + " " + c.quantity + " 3\u03C3 < " + format_number(c.bound) +
            "\u2033 (claim " + c.id + ") vs " + s.axes[a].label;
  p.y_label = "time to bound since start of alignment (s)";
  const auto groups = groups_along(s, a);
  plots::Series never;
  never.title = "never reached (drawn at the end of its evaluation window)";
  never.style = plots::Style::kPoints;
  never.point_type = 2;
  never.point_size = 1.6;
  never.color = report::kBoundColor;
  double max_h = NAN;
  plots::Series window;  // where each point's evaluation window ends (its claim's by_time_s)
  window.title = "end of the evaluation window";
  window.style = plots::Style::kDotted;
  window.color = report::kFloorColor;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    plots::Series line;
    line.color = kPalette[g % std::size(kPalette)];
    line.title = groups.size() == 1 ? "time to bound" : groups[g].first;
    for (const Point* pt : groups[g].second) {
      const std::string v = verdict_ptr(s, *pt, c.id);
      const double x = s.axes[a].x[pt->vi[a]];
      line.x.push_back(x);
      if (v.empty()) {
        line.y.push_back(NAN);
        continue;
      }
      const double t = s.d.number_or_nan(v + "/time_to_bound_s");
      line.y.push_back(t);
      const double h = horizon(s, v);
      if (std::isfinite(h)) max_h = std::isfinite(max_h) ? std::max(max_h, h) : h;
      if (g == 0) {
        window.x.push_back(x);
        window.y.push_back(h);
      }
      if (!std::isfinite(t)) {
        never.x.push_back(x);
        never.y.push_back(h);
      }
    }
    line.style = s.axes[a].numeric ? plots::Style::kLine : plots::Style::kPoints;
    line.point_size = 1.2;
    plots::Series dots = line;
    dots.title = "";
    dots.style = plots::Style::kPoints;
    dots.point_size = 0.7;
    p.series.push_back(line);
    if (line.style == plots::Style::kLine) p.series.push_back(dots);
  }
  p.series.push_back(never);
  if (s.axes[a].numeric) p.series.push_back(window);
  if (std::isfinite(max_h)) {
    p.y_min = 0.0;
    p.y_max = 1.08 * max_h;
  }
  return p;
}

/// Two-axis grid: the verdict of each point as a coloured square; failed points marked.
/// A map over the grid: each axis's values at equal spacing (their indices), labelled.
plots::Plot map_plot(const Study& s, const std::string& name) {
  plots::Plot p;
  p.name = name;
  p.x_label = s.axes[0].title();
  p.y_label = s.axes[1].title();
  p.width_px = 640;  // two to a row (report/page.cpp): text at its drawn size
  p.height_px = 440;
  p.key_position = "below";
  for (std::size_t k = 0; k < s.axes[0].x.size(); ++k)
    p.x_tics.push_back({static_cast<double>(k), s.axes[0].labels[k]});
  for (std::size_t k = 0; k < s.axes[1].x.size(); ++k)
    p.y_tics.push_back({static_cast<double>(k), s.axes[1].labels[k]});
  return p;
}

plots::Plot verdict_map(const Study& s, const ClaimInfo& c) {
  plots::Plot p = map_plot(s, "map_verdict_" + safe_id(c.id));
  p.title = "Verdict of claim " + c.id + " (" + c.phase + " " + c.quantity + " 3\u03C3 < " +
            format_number(c.bound) + "\u2033)";
  struct Kind {
    const char* verdict;
    const char* color;
  };
  for (const Kind k : {Kind{"pass", "#2ca02c"}, Kind{"indeterminate", "#f0b400"},
                       Kind{"fail", "#d62728"}, Kind{"", "#404040"}}) {
    plots::Series m;
    m.title = *k.verdict ? k.verdict : "failed point (no verdict)";
    m.style = plots::Style::kPoints;
    m.point_type = *k.verdict ? 5 : 2;
    m.point_size = 2.6;
    m.color = k.color;
    for (const Point& pt : s.points) {
      const std::string v = verdict_ptr(s, pt, c.id);
      const std::string verdict = v.empty() ? "" : s.d.text(v + "/verdict");
      if (verdict != k.verdict) continue;
      m.x.push_back(static_cast<double>(pt.vi[0]));
      m.y.push_back(static_cast<double>(pt.vi[1]));
    }
    p.series.push_back(m);
  }
  return p;
}

plots::Plot time_to_bound_map(const Study& s, const ClaimInfo& c) {
  plots::Plot p = verdict_map(s, c);
  p.name = "map_time_to_bound_" + safe_id(c.id);
  p.title = "Time to bound of claim " + c.id + " (" + c.phase + " " + c.quantity + " 3\u03C3 < " +
            format_number(c.bound) + "\u2033)";
  p.series.clear();
  p.cb_label = "time to bound (s)";
  plots::Series heat, never, failed;
  heat.style = plots::Style::kPalette;
  heat.point_size = 2.6;
  never.title = "never reached in its evaluation window";
  never.style = plots::Style::kPoints;
  never.point_type = 2;
  never.point_size = 2.2;
  never.color = report::kBoundColor;
  failed.title = "failed point";
  failed.style = plots::Style::kPoints;
  failed.point_type = 6;
  failed.point_size = 2.2;
  failed.color = "#404040";
  for (const Point& pt : s.points) {
    const double x = static_cast<double>(pt.vi[0]), y = static_cast<double>(pt.vi[1]);
    const std::string v = verdict_ptr(s, pt, c.id);
    if (v.empty()) {
      failed.x.push_back(x);
      failed.y.push_back(y);
      continue;
    }
    const double t = s.d.number_or_nan(v + "/time_to_bound_s");
    if (std::isfinite(t)) {
      heat.x.push_back(x);
      heat.y.push_back(y);
      heat.z.push_back(t);
    } else {
      never.x.push_back(x);
      never.y.push_back(y);
    }
  }
  p.series = {heat, never, failed};
  return p;
}

/// Fine azimuth 3σ over time at every point (the curves behind time-to-bound).
plots::Plot envelope_plot(const Study& s) {
  plots::Plot p;
  p.name = "fine_beta_envelopes";
  p.title = "Fine azimuth \u03B2 3\u03C3 vs time at each point";
  p.x_label = report::kTimeLabel;
  p.y_label = "\u03B2 3\u03C3 (arcsec)";
  p.log_y = true;
  p.width_px = 980;
  p.height_px = 480;
  p.key_position = "outside right top";
  const std::size_t n = s.points.size();
  const std::size_t step = std::max<std::size_t>(1, (n + kMaxEnvelopes - 1) / kMaxEnvelopes);
  for (std::size_t i = 0, k = 0; i < n; i += step, ++k) {
    const Point& pt = s.points[i];
    if (!pt.ok) continue;
    auto [t, y] =
        report::xy(s.d, pt.ptr + "/envelope_fine/t_s", pt.ptr + "/envelope_fine/beta_arcsec");
    std::string label = "#" + std::to_string(i);
    for (std::size_t a = 0; a < s.axes.size(); ++a) label += " " + s.axes[a].labels[pt.vi[a]];
    p.series.push_back(report::line(label, t, y, kPalette[k % std::size(kPalette)]));
  }
  for (const ClaimInfo& c : s.claims)
    if (c.phase == "fine" && c.quantity == "azimuth") {
      plots::HLine h;
      h.y = c.bound;
      h.title = "claim " + c.id + ": " + format_number(c.bound) + "\u2033";
      h.color = report::kBoundColor;
      p.hlines.push_back(h);
    }
  return p;
}

std::string values_text(const Axis& a) {
  std::string t;
  for (const auto& l : a.labels) t += (t.empty() ? "" : ", ") + l;
  return t;
}

Page study_page(const Study& s,
                const std::vector<std::pair<std::string, std::vector<report::FigureRef>>>& figs,
                ReportOutcome& outcome) {
  const JsonReader& d = s.d;
  Page page;
  page.title = "platalign study: " + d.text("/study/name");
  page.heading("study", "Study " + d.text("/study/name"));
  page.para({str_span(d, "/study/description")});
  Table t;
  t.head = {"item", "value"};
  t.rows.push_back({cell("study file"), cell({str_span(d, "/study/file")})});
  t.rows.push_back(
      {cell("base case"), cell({str_span(d, "/study/base_case"), text_span(" ("),
                                str_span(d, "/study/base_case_name"), text_span(")")})});
  t.rows.push_back({cell("overrides"), cell(d.at("/study/overrides").dump())});
  t.rows.push_back({cell("combine"), cell({str_span(d, "/study/combine")})});
  t.rows.push_back({cell("method"), cell({str_span(d, "/study/method_title")})});
  t.rows.push_back(
      {cell(s.lincov ? "runs (the attitude sample, at most 64, and the NEES band), seed"
                     : "runs per point, seed (every point)"),
       cell({report::int_span(d, "/study/runs"), text_span(", "),
             report::int_span(d, "/study/seed")})});
  t.rows.push_back(
      {cell("points (ok / failed)"), cell({report::int_span(d, "/summary/ok"), text_span(" / "),
                                           report::int_span(d, "/summary/failed")})});
  t.rows.push_back({cell("tool"), cell({str_span(d, "/tool/version")})});
  page.table(std::move(t));
  if (s.lincov)
    page.para(
        "Every point is a linear covariance analysis of its case (no Monte Carlo, no runs): the "
        "covariance of the true errors through the linearised closed loop on the nominal "
        "trajectories from the initial attitudes of the first runs of the seed (at most 64). "
        "3\u03C3 values are at the end of each phase; their interval is the attitude sample's "
        "(not a Monte Carlo's), the fine NEES is the expected NEES; time-to-bound is the first "
        "epoch after which the claim's 3\u03C3 stays below its bound.",
        "note");
  else
    page.para(
        "Every point is a full Monte Carlo with the same runs and seed: run r of every point "
        "draws the same random numbers (common random numbers), so differences between points "
        "are differences of the case, not sampling noise. 3\u03C3 values are at the end of each "
        "phase with their 95 % interval; time-to-bound is the first epoch after which the "
        "claim's 3\u03C3 stays below its bound.",
        "note");

  page.heading("axes", "Axes");
  Table ax;
  ax.head = {"#", "key", "label", "spacing", "values"};
  for (std::size_t a = 0; a < s.axes.size(); ++a) {
    const std::string p = json_child("/axes", a);
    ax.rows.push_back({cell(std::to_string(a)), cell({str_span(d, p + "/key")}),
                       cell(s.axes[a].title()), cell({str_span(d, p + "/spacing")}),
                       cell(values_text(s.axes[a]))});
  }
  page.table(std::move(ax));

  page.heading("points", "Points");
  Table pt;
  pt.head = {"#"};
  for (const Axis& a : s.axes) pt.head.push_back(a.title());
  pt.head.push_back("status");
  for (const char* phase : {"coarse", "fine"})
    for (const report::Angle& a : report::kAngles)
      pt.head.push_back(std::string(phase) + " " + a.symbol + " 3\u03C3 (\u2033)");
  pt.head.push_back("fine NEES");
  for (const ClaimInfo& c : s.claims) pt.head.push_back(c.id + " (time to bound)");
  std::vector<std::pair<std::size_t, std::string>> failures;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const Point& p = s.points[i];
    std::vector<Cell> row{cell({report::int_span(d, p.ptr + "/index")})};
    for (std::size_t a = 0; a < s.axes.size(); ++a) row.push_back(cell(s.axes[a].labels[p.vi[a]]));
    if (!p.ok) {
      row.push_back(cell({str_span(d, p.ptr + "/status")}, "verdict v-fail"));
      failures.push_back({i, p.ptr});
      pt.rows.push_back(std::move(row));
      continue;
    }
    row.push_back(cell({str_span(d, p.ptr + "/status")}));
    for (const char* phase : {"coarse", "fine"})
      for (const report::Angle& a : report::kAngles)
        row.push_back(
            report::three_sigma_cell(d, p.ptr + "/phases/" + phase + "/" + a.key + "_arcsec"));
    const std::string nees = p.ptr + "/phases/fine/nees";
    if (d.has(nees + "/mean"))
      row.push_back(
          cell({num_span(d, nees + "/mean"), text_span(" ["), num_span(d, nees + "/band95/0"),
                text_span(", "), num_span(d, nees + "/band95/1"), text_span("]")}));
    else
      row.push_back(cell("n/a"));
    for (const ClaimInfo& c : s.claims) {
      const std::string v = verdict_ptr(s, p, c.id);
      if (v.empty()) {
        row.push_back(cell({text_span("\u2014")}, "v-absent"));
        continue;
      }
      Cell vc = report::verdict_cell(d, v);
      vc.spans.push_back(text_span(" "));
      vc.spans.push_back(num_span(d, v + "/three_sigma_arcsec"));
      vc.spans.push_back(text_span("\u2033, "));
      if (std::isfinite(d.number_or_nan(v + "/time_to_bound_s"))) {
        vc.spans.push_back(num_span(d, v + "/time_to_bound_s"));
        vc.spans.push_back(text_span(" s"));
      } else {
        vc.spans.push_back(text_span("never by "));
        vc.spans.push_back(num_span(d, v + "/by_time_s"));
        vc.spans.push_back(text_span(" s"));
      }
      const std::string verdict = d.text(v + "/verdict");
      ++outcome.claims;
      if (verdict == "fail") ++outcome.failed;
      if (verdict == "indeterminate") ++outcome.indeterminate;
      row.push_back(std::move(vc));
    }
    pt.rows.push_back(std::move(row));
  }
  page.table(std::move(pt));
  if (!failures.empty()) {
    page.heading("failed-points", "Failed points");
    page.para(
        std::string("A failed point is a point whose case the loader refused at its value, or "
                    "whose ") +
        (s.lincov ? "covariance analysis could not be made" : "Monte Carlo could not run") +
        "; the other points stand.");
    Table f;
    f.head = {"#", "reason"};
    for (const auto& [i, ptr] : failures)
      f.rows.push_back({cell(std::to_string(i)), cell({str_span(d, ptr + "/reason")})});
    page.table(std::move(f));
  }
  for (const auto& [heading, refs] : figs) {
    page.heading(safe_id(heading), heading);
    page.figures(refs);
  }
  return page;
}

}  // namespace

std::vector<fs::path> study_page_outputs() { return {"index.html", "study.md", "plots"}; }

ReportOutcome build_study_pages(const fs::path& dir, const ReportOptions& opt) {
  const JsonReader d = load_study_report_json(dir / "study.json");
  const Study s = read_study(d);
  std::vector<plots::Plot> plots;
  std::vector<std::pair<std::string, std::vector<report::FigureRef>>> figs;
  for (std::size_t a = 0; a < s.axes.size(); ++a) {
    std::vector<report::FigureRef> refs;
    for (const char* phase : {"coarse", "fine"}) {
      plots.push_back(three_sigma_plot(s, a, phase));
      refs.push_back({plots.back().name, plots.back().title});
    }
    for (const ClaimInfo& c : s.claims) {
      plots.push_back(time_to_bound_plot(s, a, c));
      refs.push_back({plots.back().name, plots.back().title +
                                             "; never reached is marked \u00D7 at the end of the "
                                             "evaluation window, not drawn as 0"});
    }
    figs.push_back({"Versus " + s.axes[a].label, refs});
  }
  if (s.grid && s.axes.size() == 2 && !s.claims.empty()) {
    std::vector<report::FigureRef> refs;
    for (const ClaimInfo& c : s.claims) {
      plots.push_back(verdict_map(s, c));
      refs.push_back({plots.back().name, plots.back().title});
      plots.push_back(time_to_bound_map(s, c));
      refs.push_back({plots.back().name, plots.back().title});
    }
    figs.push_back({"Verdict maps", refs});
  }
  plots.push_back(envelope_plot(s));
  figs.push_back({"Fine azimuth over time", {{plots.back().name, plots.back().title}}});
  ReportOutcome outcome;
  const Page page = study_page(s, figs, outcome);
  report::write_page(dir, page, plots, "study.md", "index.html", opt, outcome);
  return outcome;
}

}  // namespace platalign
