// The error budget's page (budget.json -> index.html, budget.md, plots/*.svg).
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "io/files.hpp"
#include "io/format.hpp"
#include "io/report_schema.hpp"
#include "report/budget_report.hpp"
#include "report/cells.hpp"
#include "report/layout.hpp"
#include "report/page.hpp"
#include "report/pages.hpp"
#include "report/plots.hpp"

namespace platalign {

namespace fs = std::filesystem;

namespace {

using report::Cell;
using report::cell;
using report::num_span;
using report::Page;
using report::Span;
using report::str_span;
using report::Table;
using report::text_span;

/// One colour per source, in the order of /sources.
const char* const kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
                                "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#393b79", "#637939"};
const char* colour(std::size_t i) { return kPalette[i % (sizeof kPalette / sizeof *kPalette)]; }

/// A share at ptr printed in percent (data-scale 100).
Span pct_span(const JsonReader& d, const std::string& ptr) {
  Span s = num_span(d, ptr, 3);
  const double v = d.number_or_nan(ptr);
  s.text = format_number(100.0 * v, 3);
  s.scale = 100.0;
  return s;
}

std::string eval_ptr(std::size_t e) { return json_child("/evaluations", e); }

std::string eval_title(const JsonReader& d, std::size_t e) {
  const std::string p = eval_ptr(e);
  std::string t = d.text(p + "/phase") + " at " + format_number(d.number(p + "/t_s"), 6) + " s";
  const std::size_t nc = d.size(p + "/claims");
  if (nc == 0) return t + " (end of the phase)";
  t += " (claim";
  t += nc > 1 ? "s " : " ";
  for (std::size_t k = 0; k < nc; ++k) t += (k ? ", " : "") + d.text(json_child(p + "/claims", k));
  return t + ")";
}

std::string plot_name(std::size_t e) { return "budget_shares_" + std::to_string(e); }

/// The source titles by id, from /sources.
std::string source_title(const JsonReader& d, const std::string& id) {
  for (std::size_t i = 0; i < d.size("/sources"); ++i)
    if (d.text(json_child("/sources", i) + "/id") == id)
      return d.text(json_child("/sources", i) + "/title");
  d.fail("/sources", "has no source \"" + id + "\"");
}

/// Stacked bars of the variance shares of the sources alone, one bar per axis: each
/// source's box reaches its cumulative share (sources in /sources order), drawn from the
/// top down so that every box shows its own share.
plots::Plot share_plot(const JsonReader& d, std::size_t e) {
  plots::Plot p;
  p.name = plot_name(e);
  p.title = "shares of the alone variances, " + eval_title(d, e);
  p.x_label = "axis";
  p.y_label = "share of the sum of the alone variances (%)";
  p.y_min = 0.0;
  p.y_max = 100.0;
  p.x_min = 0.4;
  p.x_max = 3.6;
  p.box_width = 0.6;
  p.key_position = "outside right top";
  p.width_px = 900;
  for (int k = 0; k < 3; ++k)
    p.x_tics.emplace_back(
        k + 1.0, std::string(report::kAngles[k].symbol) + (k == 1 ? " (azimuth)" : " (level)"));
  const std::size_t n = d.size("/sources");
  // cum[i][k]: the share of sources 0..i on axis k, in percent.
  std::vector<std::array<double, 3>> cum(n);
  for (int k = 0; k < 3; ++k) {
    const std::string ax = eval_ptr(e) + "/axes/" + report::kAngles[k].key + "/terms";
    double run = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double s = d.number_or_nan(json_child(ax, i) + "/share");
      run += std::isfinite(s) ? 100.0 * s : 0.0;
      cum[i][k] = run;
    }
  }
  for (std::size_t i = n; i-- > 0;) {
    plots::Series s;
    s.title = d.text(json_child("/sources", i) + "/title");
    s.style = plots::Style::kBoxes;
    s.color = colour(i);
    for (int k = 0; k < 3; ++k) {
      s.x.push_back(k + 1.0);
      s.y.push_back(cum[i][k]);
    }
    p.series.push_back(std::move(s));
  }
  return p;
}

/// The sources of one axis, sorted by their share (largest first; no share last).
std::vector<std::size_t> by_share(const JsonReader& d, const std::string& terms) {
  std::vector<std::size_t> idx(d.size(terms));
  std::iota(idx.begin(), idx.end(), std::size_t{0});
  auto share = [&](std::size_t i) {
    const double s = d.number_or_nan(json_child(terms, i) + "/share");
    return std::isfinite(s) ? s : -1.0;
  };
  std::stable_sort(idx.begin(), idx.end(),
                   [&](std::size_t a, std::size_t b) { return share(a) > share(b); });
  return idx;
}

Cell three_sigma_ci(const JsonReader& d, const std::string& p, const std::string& stem) {
  return cell({num_span(d, p + "/" + stem + "_three_sigma_arcsec"), text_span(" ["),
               num_span(d, p + "/" + stem + "_three_sigma_ci95_arcsec/0"), text_span(", "),
               num_span(d, p + "/" + stem + "_three_sigma_ci95_arcsec/1"), text_span("]")});
}

void summary_section(Page& page, const JsonReader& d) {
  page.heading("summary", "Summary");
  page.para({text_span("Case "), str_span(d, "/case/name"), text_span(" ("),
             str_span(d, "/case/file"), text_span("): "), report::int_span(d, "/runs"),
             text_span(" runs per Monte Carlo, seed "), report::int_span(d, "/seed"),
             text_span(", "), Span(std::to_string(d.size("/monte_carlos"))),
             text_span(" Monte Carlos (the full case, each source alone, all but each), "),
             report::int_span(d, "/failed_runs_total"), text_span(" failed runs in all; "),
             num_span(d, "/performance/wall_s", 3), text_span(" s wall on "),
             report::int_span(d, "/performance/threads"), text_span(" threads.")});
  if (d.has("/kept_sources") && d.size("/kept_sources") > 0) {
    std::vector<Span> kept{
        text_span("Kept on in every run (conditions of the budget, not "
                  "budgeted): ")};
    for (std::size_t i = 0; i < d.size("/kept_sources"); ++i) {
      if (i) kept.push_back(text_span(", "));
      kept.push_back(str_span(d, json_child("/kept_sources", i) + "/title"));
    }
    kept.push_back(text_span("."));
    page.para(std::move(kept), "note");
  }
  for (const char* k : {"tuning", "random_numbers", "statistic", "linearity"})
    page.para({text_span(std::string(k) == "random_numbers" ? "Random numbers: "
                         : std::string(k) == "tuning"       ? "Filter tuning: "
                         : std::string(k) == "statistic"    ? "Statistic: "
                                                            : "Linearity: "),
               str_span(d, std::string("/conventions/") + k)},
              "note");
}

void sources_section(Page& page, const JsonReader& d) {
  page.heading("sources", "Error sources");
  Table t;
  t.head = {"id", "source", "case key", "in the filter's model"};
  for (std::size_t i = 0; i < d.size("/sources"); ++i) {
    const std::string s = json_child("/sources", i);
    t.rows.push_back({cell({str_span(d, s + "/id")}), cell({str_span(d, s + "/title")}),
                      cell({str_span(d, s + "/key")}),
                      cell(d.boolean(s + "/modelled_by_filter") ? "yes" : "no (unmodelled)")});
  }
  page.table(std::move(t));
}

void linearity_section(Page& page, const JsonReader& d) {
  page.heading("linearity", "Root-sum-square check");
  page.para(
      "RSS of the sources' alone 3\u03C3 against the full run's 3\u03C3 and its 95 % interval: "
      "inside it, the budget adds up (linear within sampling error).",
      "note");
  Table t;
  t.head = {"epoch",      "axis",   "full 3\u03C3 [95 % CI] (\u2033)", "RSS alone (\u2033)",
            "RSS / full", "verdict"};
  for (std::size_t e = 0; e < d.size("/evaluations"); ++e)
    for (const report::Angle& a : report::kAngles) {
      const std::string p = eval_ptr(e) + "/axes/" + a.key;
      t.rows.push_back({cell(eval_title(d, e)), cell(a.symbol),
                        cell({num_span(d, p + "/full/three_sigma_arcsec"), text_span(" ["),
                              num_span(d, p + "/full/three_sigma_ci95_arcsec/0"), text_span(", "),
                              num_span(d, p + "/full/three_sigma_ci95_arcsec/1"), text_span("]")}),
                        cell({num_span(d, p + "/rss_alone_three_sigma_arcsec")}),
                        cell({num_span(d, p + "/rss_ratio", 4)}),
                        cell({str_span(d, p + "/verdict")})});
    }
  page.table(std::move(t));
}

void evaluation_section(Page& page, const JsonReader& d, std::size_t e) {
  page.heading("epoch-" + std::to_string(e), eval_title(d, e));
  page.figures({{plot_name(e),
                 "Variance shares of the sources alone per axis (stacked): " + eval_title(d, e)}});
  for (const report::Angle& a : report::kAngles) {
    const std::string p = eval_ptr(e) + "/axes/" + a.key;
    const std::string terms = p + "/terms";
    page.para({text_span(std::string(a.symbol) + " (" + a.about + "): full 3\u03C3 "),
               num_span(d, p + "/full/three_sigma_arcsec"), text_span("\u2033, RSS of the alone "),
               num_span(d, p + "/rss_alone_three_sigma_arcsec"), text_span("\u2033: "),
               str_span(d, p + "/verdict")});
    Table t;
    t.head = {"source",
              "alone 3\u03C3 [95 % CI] (\u2033)",
              "share (%)",
              "all but it: 3\u03C3 (\u2033)",
              "drop \u03C3\u00B2_full \u2212 \u03C3\u00B2_all-but (\u2033\u00B2)",
              "drop (% of \u03C3\u00B2_full)",
              "alone mean (\u2033)"};
    for (const std::size_t i : by_share(d, terms)) {
      const std::string r = json_child(terms, i);
      t.rows.push_back({cell(source_title(d, d.text(r + "/source"))), three_sigma_ci(d, r, "alone"),
                        cell({pct_span(d, r + "/share")}),
                        cell({num_span(d, r + "/all_but_three_sigma_arcsec")}),
                        cell({num_span(d, r + "/drop_sigma2_arcsec2")}),
                        cell({pct_span(d, r + "/drop_share")}),
                        cell({num_span(d, r + "/alone_mean_arcsec")})});
    }
    page.table(std::move(t));
  }
}

/// The title of an enabled source, budgeted (/sources) or kept on (/kept_sources).
std::string any_source_title(const JsonReader& d, const std::string& id) {
  if (d.has("/kept_sources"))
    for (std::size_t i = 0; i < d.size("/kept_sources"); ++i)
      if (d.text(json_child("/kept_sources", i) + "/id") == id)
        return d.text(json_child("/kept_sources", i) + "/title") + " (kept on)";
  return source_title(d, id);
}

/// A boolean at ptr as yes / no, n/a for null.
Cell yes_no(const JsonReader& d, const std::string& ptr) {
  if (!d.has(ptr) || !d.at(ptr).is_boolean()) return cell("n/a");
  return cell(d.boolean(ptr) ? "yes" : "no");
}

/// A 3-sigma at ptr with its interval at ci (a [lo, hi] array).
Cell with_ci(const JsonReader& d, const std::string& ptr, const std::string& ci) {
  return cell({num_span(d, ptr), text_span(" ["), num_span(d, ci + "/0"), text_span(", "),
               num_span(d, ci + "/1"), text_span("]")});
}

/// The three budgets side by side per source (/covariance_budget/comparison): what the
/// errors are (the Monte Carlo alone runs, the linear covariance analysis) and what the
/// filter believes (its P terms for the source).
void comparison_section(Page& page, const JsonReader& d) {
  const std::string cb = "/covariance_budget";
  const std::string lc = cb + "/linear_covariance";
  if (!d.has(cb + "/comparison") || !d.has(lc)) return;
  page.heading("covariance-comparison",
               "Monte Carlo, linear covariance analysis and the filter's belief");
  if (!d.boolean(lc + "/available")) {
    page.para({text_span("The linear covariance analysis is not available: "),
               str_span(d, lc + "/reason")},
              "note");
  } else {
    page.para(
        {text_span("Linear covariance analysis: "), str_span(d, lc + "/method"), text_span(" ("),
         report::int_span(d, lc + "/attitude_samples"), text_span(" nominal runs).")},
        "note");
    page.para(d.text(lc + "/alone_attitudes") == "centre"
                  ? "A source alone is analysed at the centre attitude, as the Monte Carlo's alone "
                    "runs have it (the initial attitude is a budgeted source, off in them); the "
                    "shares are of the full case's total over its attitudes."
                  : "A source alone is analysed over the same attitudes as the full case, as the "
                    "Monte Carlo's alone runs have them.",
              "note");
    page.para({str_span(d, lc + "/note")}, "note");
  }
  page.para(
      "The filter's belief about a source is the variance of its P terms for it (its P0 block "
      "and random walk; R for the accelerometer noise, Q for the gyro noise); a source the "
      "9-state model does not have has none, and the coarse phase has no filter.",
      "note");
  for (std::size_t e = 0; e < d.size(cb + "/comparison"); ++e) {
    const std::string ce = json_child(cb + "/comparison", e);
    const bool coarse = d.text(ce + "/phase") == "coarse";
    page.para(d.text(ce + "/phase") + " at " + format_number(d.number(ce + "/t_s"), 6) + " s");
    Table t;
    t.head = {"axis",
              "source",
              "Monte Carlo alone 3\u03C3 [95 % CI] (\u2033)",
              "LinCov alone 3\u03C3 (\u2033)",
              "LinCov in the CI",
              "LinCov share (%)",
              "filter's belief 3\u03C3 (\u2033)"};
    for (const report::Angle& a : report::kAngles) {
      const std::string ax = ce + "/axes/" + a.key;
      for (std::size_t i = 0; i < d.size(ax + "/sources"); ++i) {
        const std::string r = json_child(ax + "/sources", i);
        const bool kept = d.boolean(r + "/kept");
        const bool modelled = d.size(r + "/filter_terms") > 0;
        t.rows.push_back({cell(a.symbol), cell(any_source_title(d, d.text(r + "/source"))),
                          kept ? cell("kept on in every run")
                               : with_ci(d, r + "/monte_carlo_alone_three_sigma_arcsec",
                                         r + "/monte_carlo_alone_three_sigma_ci95_arcsec"),
                          cell({num_span(d, r + "/lincov_alone_three_sigma_arcsec")}),
                          d.has(r + "/negligible") && d.boolean(r + "/negligible")
                              ? cell("negligible (both < 1e-6 of the total)")
                              : yes_no(d, r + "/lincov_within_ci95"),
                          cell({pct_span(d, r + "/lincov_share")}),
                          coarse     ? cell("no filter (coarse)")
                          : modelled ? cell({num_span(d, r + "/filter_three_sigma_arcsec")})
                                     : cell("not in the filter's model")});
      }
      t.rows.push_back(
          {cell(a.symbol), cell("all sources (full case)"),
           with_ci(d, ax + "/monte_carlo_three_sigma_arcsec",
                   ax + "/monte_carlo_three_sigma_ci95_arcsec"),
           cell({num_span(d, ax + "/lincov_three_sigma_arcsec")}),
           yes_no(d, ax + "/lincov_within_ci95"), cell(""),
           coarse ? cell("no filter (coarse)")
                  : cell({num_span(d, ax + "/filter_three_sigma_arcsec"),
                          text_span(" (filter / Monte Carlo "),
                          num_span(d, ax + "/filter_over_monte_carlo", 3), text_span(")")})});
    }
    page.table(std::move(t));
  }
}

/// The covariance budget (the filter's P split by P0, Q, R), when the document has one,
/// then the comparison with the Monte Carlo and the linear covariance analysis.
void covariance_section(Page& page, const JsonReader& d) {
  page.heading("covariance-budget", "Covariance budget: the filter's P by P0, Q and R");
  if (!d.has("/covariance_budget") || d.at("/covariance_budget").is_null()) {
    page.para("This budget has no covariance budget (/covariance_budget is null).", "note");
    return;
  }
  const std::string cb = "/covariance_budget";
  if (d.has(cb + "/available") && !d.boolean(cb + "/available")) {
    page.para({text_span("The filter's covariance budget is not available: "),
               str_span(d, cb + "/reason")},
              "note");
  } else {
    page.para({text_span("Method: "), str_span(d, cb + "/method")});
    if (d.has(cb + "/note")) page.para({str_span(d, cb + "/note")}, "note");
  }
  for (std::size_t e = 0; e < d.size(cb + "/evaluations"); ++e) {
    const std::string ce = json_child(cb + "/evaluations", e);
    const std::string phase = d.text(ce + "/phase");
    const double t_s = d.number(ce + "/t_s");
    // The Monte Carlo evaluation at the same epoch, for the comparison of the totals.
    std::string mc;
    for (std::size_t m = 0; m < d.size("/evaluations"); ++m)
      if (d.text(eval_ptr(m) + "/phase") == phase &&
          std::abs(d.number(eval_ptr(m) + "/t_s") - t_s) < 1e-9)
        mc = eval_ptr(m);
    Table t;
    t.head = {"axis", "term", "3\u03C3 (\u2033)", "share (%)", "stands for"};
    for (const report::Angle& a : report::kAngles) {
      const std::string ax = ce + "/axes/" + a.key;
      if (!d.has(ax)) continue;
      for (std::size_t i = 0; i < d.size(ax + "/terms"); ++i) {
        const std::string r = json_child(ax + "/terms", i);
        t.rows.push_back(
            {cell(a.symbol), cell({str_span(d, r + "/title")}),
             cell({num_span(d, r + "/three_sigma_arcsec")}), cell({pct_span(d, r + "/share")}),
             d.has(r + "/represents") ? cell({str_span(d, r + "/represents")}) : cell("")});
      }
      std::vector<Span> total{text_span("filter total "),
                              num_span(d, ax + "/total_three_sigma_arcsec")};
      if (!mc.empty()) {
        const std::string f = mc + "/axes/" + a.key + "/full";
        total.insert(total.end(), {text_span("; Monte Carlo full "),
                                   num_span(d, f + "/three_sigma_arcsec"), text_span(" ["),
                                   num_span(d, f + "/three_sigma_ci95_arcsec/0"), text_span(", "),
                                   num_span(d, f + "/three_sigma_ci95_arcsec/1"), text_span("]")});
      }
      t.rows.push_back({cell(a.symbol), cell("total"), cell(total), cell(""), cell("")});
    }
    page.para(phase + " at " + format_number(t_s, 6) + " s");
    page.table(std::move(t));
  }
  comparison_section(page, d);
}

void tuning_section(Page& page, const JsonReader& d) {
  page.heading("tuning", "Filter tuning (pinned: the full case's, in every budget run)");
  Table t;
  t.head = {"key", "value", "unit", "source"};
  for (std::size_t i = 0; i < d.size("/tuning/entries"); ++i) {
    const std::string r = json_child("/tuning/entries", i);
    t.rows.push_back({cell({str_span(d, r + "/key")}), cell({num_span(d, r + "/used", 6)}),
                      cell({str_span(d, r + "/unit")}), cell({str_span(d, r + "/source")})});
  }
  page.table(std::move(t));
}

Page budget_page(const JsonReader& d) {
  Page page;
  page.title = "platalign error budget: " + d.text("/case/name");
  summary_section(page, d);
  sources_section(page, d);
  linearity_section(page, d);
  for (std::size_t e = 0; e < d.size("/evaluations"); ++e) evaluation_section(page, d, e);
  covariance_section(page, d);
  tuning_section(page, d);
  return page;
}

}  // namespace

std::vector<fs::path> budget_page_outputs() { return {"index.html", "budget.md", "plots"}; }

ReportOutcome build_budget_pages(const fs::path& dir, const ReportOptions& opt) {
  const JsonReader d = load_budget_json(dir / "budget.json");
  const Page page = budget_page(d);
  std::vector<plots::Plot> figures;
  for (std::size_t e = 0; e < d.size("/evaluations"); ++e) figures.push_back(share_plot(d, e));
  ReportOutcome outcome;
  report::write_page(dir, page, figures, "budget.md", "index.html", opt, outcome);
  return outcome;
}

}  // namespace platalign
