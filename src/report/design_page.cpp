// The schedule design's page (design.json -> index.html, design.md, plots/*.svg).
#include <cmath>
#include <string>

#include "io/files.hpp"
#include "io/format.hpp"
#include "io/report_schema.hpp"
#include "report/cells.hpp"
#include "report/design_report_page.hpp"
#include "report/page.hpp"
#include "report/pages.hpp"
#include "report/plots.hpp"

namespace platalign {

namespace fs = std::filesystem;

namespace {

using report::cell;
using report::num_span;
using report::Page;
using report::Span;
using report::str_span;
using report::Table;
using report::text_span;

/// One row per candidate at `ptr`: label, time-to-bound, each fine claim's 3 sigma,
/// margin and time-to-bound.
void candidate_rows(Table& t, const JsonReader& d, const std::string& ptr,
                    const std::string& role) {
  std::vector<report::Cell> row{cell(role), cell({str_span(d, ptr + "/label")}),
                                cell({num_span(d, ptr + "/time_to_bound_s", 5)})};
  std::vector<Span> per;
  for (std::size_t k = 0; k < d.size(ptr + "/claims"); ++k) {
    const std::string c = json_child(ptr + "/claims", k);
    if (k) per.push_back(text_span("; "));
    per.insert(per.end(), {str_span(d, c + "/id"), text_span(": 3σ "),
                           num_span(d, c + "/three_sigma_arcsec", 4), text_span("″, margin "),
                           num_span(d, c + "/margin_arcsec", 4), text_span("″, by "),
                           num_span(d, c + "/time_to_bound_s", 5), text_span(" s")});
  }
  row.push_back(cell(std::move(per)));
  row.push_back(cell({str_span(d, ptr + "/failure")}));
  t.rows.push_back(std::move(row));
}

void confirmation_table(Page& page, const JsonReader& d, const std::string& which,
                        const std::string& title) {
  const std::string p = "/confirmation/" + which;
  if (!d.has(p)) return;
  page.para({text_span(title + ": "), str_span(d, p + "/label"), text_span(", "),
             report::int_span(d, p + "/runs/requested"), text_span(" runs (seed "),
             report::int_span(d, p + "/seed"), text_span("), "),
             report::int_span(d, p + "/runs/failed"), text_span(" failed.")});
  Table t;
  t.head = {"claim",      "bound (″)",         "by (s)",  "3σ [95 %] (″)",
            "margin (″)", "time to bound (s)", "verdict", "reason"};
  for (std::size_t k = 0; k < d.size(p + "/verdicts"); ++k) {
    const std::string v = json_child(p + "/verdicts", k);
    t.rows.push_back(
        {cell({str_span(d, v + "/id")}), cell({num_span(d, v + "/bound_arcsec", 4)}),
         cell({num_span(d, v + "/by_time_s", 5)}),
         cell({num_span(d, v + "/three_sigma_arcsec", 4), text_span(" ["),
               num_span(d, json_child(v + "/three_sigma_ci95_arcsec", 0), 4), text_span(", "),
               num_span(d, json_child(v + "/three_sigma_ci95_arcsec", 1), 4), text_span("]")}),
         cell({num_span(d, v + "/margin_arcsec", 4)}),
         cell({num_span(d, v + "/time_to_bound_s", 5)}), report::verdict_cell(d, v),
         cell({str_span(d, v + "/reason")})});
  }
  page.table(std::move(t));
}

std::vector<double> numbers(const JsonReader& d, const std::string& ptr) {
  std::vector<double> v;
  for (std::size_t j = 0; j < d.size(ptr); ++j) v.push_back(d.number_or_nan(json_child(ptr, j)));
  return v;
}

plots::Plot envelope_plot(const JsonReader& d) {
  plots::Plot p;
  p.name = "design_envelopes";
  p.title = "fine 3σ of the true errors (covariance analysis): designed vs the case's own schedule";
  p.x_label = "time since the start of alignment (s)";
  p.y_label = "3σ (arcsec)";
  p.log_y = true;
  struct Line {
    const char* who;
    const char* what;
    const char* title;
    const char* colour;
    plots::Style style;
  };
  const Line lines[] = {
      {"best", "azimuth", "designed: azimuth", "#d62728", plots::Style::kLine},
      {"best", "level", "designed: level", "#1f77b4", plots::Style::kLine},
      {"own", "azimuth", "own schedule: azimuth", "#d62728", plots::Style::kDashed},
      {"own", "level", "own schedule: level", "#1f77b4", plots::Style::kDashed}};
  for (const Line& l : lines) {
    const std::string e = std::string("/") + l.who + "/envelope";
    if (!d.has(e) || d.doc().at(nlohmann::json::json_pointer(e)).is_null()) continue;
    plots::Series s;
    s.title = l.title;
    s.x = numbers(d, e + "/t_s");
    s.y = numbers(d, e + "/" + l.what + "_three_sigma_arcsec");
    s.color = l.colour;
    s.style = l.style;
    p.series.push_back(std::move(s));
  }
  for (std::size_t k = 0; k < d.size("/fine_claims"); ++k) {
    const std::string c = json_child("/fine_claims", k);
    p.hlines.push_back(
        {.y = d.number(c + "/bound_arcsec"),
         .title = "bound " + d.text(c + "/id") + " (" + d.text(c + "/quantity") + ")",
         .color = d.text(c + "/quantity") == "azimuth" ? "#d62728" : "#1f77b4",
         .style = plots::Style::kDotted,
         .label = "",
         .label_side = plots::LabelSide::kAboveLeft});
  }
  return p;
}

Page design_page(const JsonReader& d) {
  Page page;
  page.title = "platalign schedule design: " + d.text("/case/name");
  page.heading("summary", "Summary");
  page.para({text_span("Case "), str_span(d, "/case/name"), text_span(" ("),
             str_span(d, "/case/file"), text_span("): "), report::int_span(d, "/family/candidates"),
             text_span(" fine schedules within the platform's rate limit of "),
             num_span(d, "/family/max_rate_deg_per_s", 4), text_span(" deg/s ("),
             str_span(d, "/family/axes"), text_span("), "),
             report::int_span(d, "/failed_candidates"), text_span(" of them failed. Ranking: "),
             str_span(d, "/ranking"), text_span(".")});
  if (d.doc().at(nlohmann::json::json_pointer("/best/time_to_bound_s")).is_null()) {
    page.para(
        {text_span("No schedule of the family meets every fine claim within the "
                   "alignment. The closest (the largest smallest margin / bound, "),
         num_span(d, "/best/min_relative_margin", 3), text_span("): "), str_span(d, "/best/label"),
         text_span("; the case's own schedule ("), str_span(d, "/own/label"), text_span("): "),
         num_span(d, "/own/min_relative_margin", 3),
         text_span(". What limits it is in the per-claim 3σ below and in the Monte Carlo "
                   "confirmation's reasons.")},
        "note");
  } else {
    page.para({text_span("Designed: "), str_span(d, "/best/label"),
               text_span(", every fine claim by "), num_span(d, "/best/time_to_bound_s", 5),
               text_span(" s (covariance analysis); the case's own schedule ("),
               str_span(d, "/own/label"), text_span("): "), num_span(d, "/own/time_to_bound_s", 5),
               text_span(" s (n/a: never within the alignment).")});
  }
  Table t;
  t.head = {"", "schedule", "all fine claims by (s)", "per claim (covariance analysis)", "failure"};
  candidate_rows(t, d, "/best", "designed");
  candidate_rows(t, d, "/own", "own schedule");
  for (std::size_t i = 0; i < d.size("/runner_ups"); ++i)
    candidate_rows(t, d, json_child("/runner_ups", i), "runner-up " + std::to_string(i + 1));
  page.table(std::move(t));
  page.heading("confirmation", "Monte Carlo confirmation");
  confirmation_table(page, d, "best", "Designed");
  confirmation_table(page, d, "own", "The case's own schedule");
  page.figures({{"design_envelopes",
                 "Level (max of α, γ) and azimuth 3σ of the true errors over the alignment, "
                 "from the linear covariance analysis on the final attitude sample, log axis: "
                 "the designed schedule (solid) and the case's own (dashed) against the fine "
                 "claims' bounds (dotted)."}});
  page.heading("finalists", "Finalists and screened candidates");
  page.para({text_span("Screened on "), report::int_span(d, "/family/screen_attitudes"),
             text_span(" nominal trajectories; the best "),
             report::int_span(d, "/family/finalists"), text_span(" again on "),
             report::int_span(d, "/family/final_attitudes"),
             text_span(". Every candidate is in design.json (/finalists, /screened).")});
  Table f;
  f.head = {"", "schedule", "all fine claims by (s)", "per claim (covariance analysis)", "failure"};
  for (std::size_t i = 0; i < d.size("/finalists"); ++i)
    candidate_rows(f, d, json_child("/finalists", i), std::to_string(i + 1));
  page.table(std::move(f));
  return page;
}

}  // namespace

std::vector<fs::path> design_page_outputs() { return {"index.html", "design.md", "plots"}; }

ReportOutcome build_design_pages(const fs::path& dir, const ReportOptions& opt) {
  const JsonReader d = load_design_json(dir / "design.json");
  const Page page = design_page(d);
  const std::vector<plots::Plot> figures = {envelope_plot(d)};
  ReportOutcome outcome;
  report::write_page(dir, page, figures, "design.md", "index.html", opt, outcome);
  return outcome;
}

}  // namespace platalign
