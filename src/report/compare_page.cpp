// The comparison page: several reports in one table and one envelope plot.
#include <algorithm>
#include <cmath>
#include <set>

#include "io/format.hpp"
#include "report/cells.hpp"
#include "report/figures.hpp"
#include "report/layout.hpp"
#include "report/pages.hpp"

namespace platalign::report {

Page compare_page(const std::vector<JsonReader>& docs, const std::vector<std::string>& labels,
                  ReportOutcome& outcome) {
  Page page;
  page.title = "platalign comparison: " + std::to_string(docs.size()) + " cases";

  page.heading("cases", "Cases");
  Table c;
  c.head = {"#",    "case",        "report", "reference", "runs (succeeded / requested)",
            "seed", "tool version"};
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const JsonReader& d = docs[i];
    const int r = static_cast<int>(i);
    c.rows.push_back({cell(std::to_string(i)), cell({str_span(d, "/case/name", r)}),
                      cell(d.origin()),
                      d.has("/reference") ? cell({str_span(d, "/reference", r)}) : cell("none"),
                      cell({int_span(d, "/runs/succeeded", r), text_span(" / "),
                            int_span(d, "/runs/requested", r)}),
                      cell({int_span(d, "/seed", r)}), cell({str_span(d, "/tool/version", r)})});
  }
  page.table(std::move(c));
  page.para(
      "Each case is judged on its own requirements; none is compared with the paper's Table 2 "
      "here (a case with \"reference\": \"paper\" shows it on its own page).",
      "note");

  page.heading("three-sigma", "3\u03C3 at the end of each phase");
  Table s;
  s.head = {"case"};
  for (const char* phase : {"coarse", "fine"})
    for (const Angle& a : kAngles)
      s.head.push_back(std::string(phase) + " " + a.symbol + " 3\u03C3 (\u2033)");
  for (std::size_t i = 0; i < docs.size(); ++i) {
    std::vector<Cell> row{cell(labels[i])};
    for (const char* phase : {"coarse", "fine"})
      for (const Angle& a : kAngles)
        row.push_back(cell({num_span(
            docs[i], std::string("/phases/") + phase + "/" + a.key + "_arcsec/three_sigma", 4,
            static_cast<int>(i))}));
    s.rows.push_back(std::move(row));
  }
  page.table(std::move(s));

  page.heading("verdicts", "Verdicts");
  std::vector<std::string> claim_ids;
  for (const JsonReader& d : docs)
    for (std::size_t k = 0; k < d.size("/verdicts"); ++k) {
      const std::string id = d.text(json_child("/verdicts", k) + "/id");
      if (std::find(claim_ids.begin(), claim_ids.end(), id) == claim_ids.end())
        claim_ids.push_back(id);
    }
  Table v;
  v.head = {"case"};
  for (const auto& id : claim_ids) v.head.push_back(id + " (3\u03C3 / bound, \u2033)");
  if (claim_ids.empty()) v.head.push_back("verdicts");
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const JsonReader& d = docs[i];
    const int r = static_cast<int>(i);
    std::vector<Cell> row{cell(labels[i])};
    if (d.size("/verdicts") == 0) {
      row.push_back(cell({text_span("no requirements given")}, "v-absent"));
      for (std::size_t k = 1; k < claim_ids.size(); ++k)
        row.push_back(cell({text_span("\u2014")}, "v-absent"));
      v.rows.push_back(std::move(row));
      continue;
    }
    for (const auto& id : claim_ids) {
      std::string vptr;
      for (std::size_t k = 0; k < d.size("/verdicts"); ++k)
        if (d.text(json_child("/verdicts", k) + "/id") == id) vptr = json_child("/verdicts", k);
      if (vptr.empty()) {
        row.push_back(cell({text_span("\u2014")}, "v-absent"));
        continue;
      }
      Cell vc = verdict_cell(d, vptr, r);
      vc.spans.push_back(text_span(" "));
      vc.spans.push_back(num_span(d, vptr + "/three_sigma_arcsec", 4, r));
      vc.spans.push_back(text_span(" / "));
      vc.spans.push_back(num_span(d, vptr + "/bound_arcsec", 4, r));
      const std::string verdict = d.text(vptr + "/verdict");
      ++outcome.claims;
      if (verdict == "fail") ++outcome.failed;
      if (verdict == "indeterminate") ++outcome.indeterminate;
      row.push_back(std::move(vc));
    }
    v.rows.push_back(std::move(row));
  }
  page.table(std::move(v));

  page.heading("envelopes", "Fine 3\u03C3 envelopes");
  page.figures({{"compare_fine_envelopes",
                 "Fine azimuth \u03B2 3\u03C3 (solid) and level max(\u03B1, \u03B3) 3\u03C3 "
                 "(dashed) vs time, one colour "
                 "per case; claim bounds in grey"}});
  return page;
}

plots::Plot compare_plot(const std::vector<JsonReader>& docs,
                         const std::vector<std::string>& labels) {
  static constexpr const char* palette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                            "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  plots::Plot p;
  p.name = "compare_fine_envelopes";
  p.title = "Fine alignment: Monte Carlo 3\u03C3 vs time (solid \u03B2 azimuth, dashed level)";
  p.x_label = kTimeLabel;
  p.y_label = "3\u03C3 (arcsec)";
  p.log_y = true;
  p.width_px = 980;
  p.height_px = 480;
  p.key_position = "outside right top";
  std::set<std::pair<std::string, double>> bounds;
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const JsonReader& d = docs[i];
    const std::string color = palette[i % std::size(palette)];
    auto [t, beta] = xy(d, "/envelopes/fine/t_s", "/envelopes/fine/beta_arcsec/three_sigma");
    const auto alpha =
        xy(d, "/envelopes/fine/t_s", "/envelopes/fine/alpha_arcsec/three_sigma").second;
    const auto gamma =
        xy(d, "/envelopes/fine/t_s", "/envelopes/fine/gamma_arcsec/three_sigma").second;
    std::vector<double> level(t.size());
    for (std::size_t k = 0; k < t.size(); ++k)
      level[k] =
          std::isfinite(alpha[k]) && std::isfinite(gamma[k]) ? std::max(alpha[k], gamma[k]) : NAN;
    p.series.push_back(line(labels[i] + ": \u03B2", t, beta, color));
    p.series.push_back(line(labels[i] + ": level", t, level, color, plots::Style::kDashed));
    for (std::size_t k = 0; k < d.size("/verdicts"); ++k) {
      const std::string v = json_child("/verdicts", k);
      if (d.text(v + "/phase") == "fine")
        bounds.insert({d.text(v + "/quantity"), d.number_or_nan(v + "/bound_arcsec")});
    }
  }
  for (const auto& [quantity, bound] : bounds) {
    plots::HLine h;
    h.y = bound;
    h.title = quantity + " bound " + format_number(bound) + "\u2033";
    h.color = kFloorColor;
    h.style = quantity == "azimuth" ? plots::Style::kLine : plots::Style::kDashed;
    p.hlines.push_back(h);
  }
  return p;
}

}  // namespace platalign::report
