// The observability analysis' page (observability.json -> index.html, observability.md,
// plots/*.svg).
#include <cmath>
#include <string>

#include "io/files.hpp"
#include "io/format.hpp"
#include "io/report_schema.hpp"
#include "report/cells.hpp"
#include "report/observability_report_page.hpp"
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

/// One colour per state block, one dash per axis.
const char* const kBlockColour[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                    "#ff7f0e", "#8c564b", "#e377c2", "#7f7f7f"};
const plots::Style kAxisStyle[] = {plots::Style::kLine, plots::Style::kDashed,
                                   plots::Style::kDotted};

std::string case_ptr(std::size_t i) { return json_child("/cases", i); }

/// Time since the start of the fine phase of each epoch.
std::vector<double> fine_time(const JsonReader& d, const std::string& c) {
  std::vector<double> t;
  const double t0 = d.number(c + "/fine_start_s");
  for (std::size_t j = 0; j < d.size(c + "/series/t_s"); ++j)
    t.push_back(d.number(json_child(c + "/series/t_s", j)) - t0);
  return t;
}

plots::Plot sigma_plot(const JsonReader& d, std::size_t i) {
  const std::string c = case_ptr(i);
  plots::Plot p;
  p.name = "observability_sigma_" + std::to_string(i);
  p.title = d.text(c + "/case/name") + ": posterior / prior sigma of each state";
  p.x_label = "time since the start of the fine phase (s)";
  p.y_label = "sigma ratio (1: not observed)";
  p.log_y = true;
  p.key_position = "bottom left";
  const std::vector<double> t = fine_time(d, c);
  std::string block;
  int b = -1, axis = 0;
  for (std::size_t k = 0; k < d.size(c + "/states"); ++k) {
    const std::string s = json_child(c + "/states", k);
    if (d.text(s + "/block") != block) {
      block = d.text(s + "/block");
      ++b;
      axis = 0;
    }
    plots::Series ser;
    ser.title = d.text(s + "/id");
    ser.x = t;
    for (std::size_t j = 0; j < t.size(); ++j) {
      const double deg = d.number(json_child(json_child(c + "/series/degree", j), k));
      ser.y.push_back(std::sqrt(std::max(0.0, 1.0 - deg)));
    }
    ser.color = kBlockColour[b % 8];
    ser.style = kAxisStyle[axis++ % 3];
    p.series.push_back(std::move(ser));
  }
  p.hlines.push_back({.y = std::sqrt(0.5),
                      .title = "observable (degree 1/2)",
                      .color = "#555555",
                      .style = plots::Style::kDotted,
                      .label = "",
                      .label_side = plots::LabelSide::kAboveLeft});
  return p;
}

plots::Plot lambda_plot(const JsonReader& d, std::size_t i) {
  const std::string c = case_ptr(i);
  plots::Plot p;
  p.name = "observability_lambda_" + std::to_string(i);
  p.title = d.text(c + "/case/name") + ": information along each eigen-direction";
  p.x_label = "time since the start of the fine phase (s)";
  p.y_label = "lambda (measurement / prior information)";
  p.log_y = true;
  p.key_position = "bottom right";
  const std::vector<double> t = fine_time(d, c);
  const std::size_t n = d.size(c + "/states");
  for (std::size_t k = 0; k < n; ++k) {
    plots::Series ser;
    ser.title = k == 0 ? "largest" : k + 1 == n ? "smallest" : "";
    ser.x = t;
    for (std::size_t j = 0; j < t.size(); ++j)
      ser.y.push_back(d.number(json_child(json_child(c + "/series/lambda", j), k)));
    ser.color = kBlockColour[k % 8];
    p.series.push_back(std::move(ser));
  }
  p.hlines.push_back({.y = 1.0,
                      .title = "lambda = 1 (as much as the prior)",
                      .color = "#d62728",
                      .style = plots::Style::kDashed,
                      .label = "",
                      .label_side = plots::LabelSide::kAboveLeft});
  return p;
}

void case_section(Page& page, const JsonReader& d, std::size_t i) {
  const std::string c = case_ptr(i);
  page.heading("case-" + std::to_string(i), d.text(c + "/case/name"));
  page.para({text_span("Schedule: "), str_span(d, c + "/schedule/fine"), text_span(". Case "),
             str_span(d, c + "/case/file"), text_span(", latitude "),
             num_span(d, c + "/site/latitude_deg", 4), text_span(" deg; "),
             str_span(d, c + "/attitude"), text_span("; "), report::int_span(d, c + "/epochs"),
             text_span(" filter epochs from "), num_span(d, c + "/fine_start_s", 4),
             text_span(" s.")});
  std::vector<Span> rank{text_span("Structural rank "),
                         report::int_span(d, c + "/rank/structural"),
                         text_span(" of "),
                         report::int_span(d, c + "/rank/states"),
                         text_span(" (eigenvalues above "),
                         num_span(d, c + "/rank/tolerance", 2),
                         text_span(" of the largest); "),
                         report::int_span(d, c + "/rank/observable_directions"),
                         text_span(" directions observable in this alignment (lambda >= 1).")};
  page.para(std::move(rank));
  if (d.size(c + "/unobservable") > 0) {
    std::vector<Span> u{text_span("Not observable in this alignment: ")};
    for (std::size_t k = 0; k < d.size(c + "/unobservable"); ++k) {
      if (k) u.push_back(text_span("; "));
      u.push_back(str_span(d, json_child(c + "/unobservable", k)));
    }
    u.push_back(text_span("."));
    page.para(std::move(u), "note");
  }
  Table st;
  st.head = {"state",
             "unit",
             "prior 1σ",
             "degree at the end",
             "σ kept at the end",
             "observable from (s; n/a: not within the phase)"};
  for (std::size_t k = 0; k < d.size(c + "/states"); ++k) {
    const std::string s = json_child(c + "/states", k);
    st.rows.push_back({cell({str_span(d, s + "/title")}), cell({str_span(d, s + "/unit")}),
                       cell({num_span(d, s + "/prior_sigma", 4)}),
                       cell({num_span(d, s + "/degree_end", 4)}),
                       cell({num_span(d, s + "/sigma_ratio_end", 3)}),
                       cell({num_span(d, s + "/t_observable_s", 5)})});
  }
  page.table(std::move(st));
  Table dt;
  dt.head = {"eigen-direction at the end", "lambda", "σ kept", "observable"};
  for (std::size_t k = 0; k < d.size(c + "/directions"); ++k) {
    const std::string s = json_child(c + "/directions", k);
    dt.rows.push_back(
        {cell({str_span(d, s + "/name")}), cell({num_span(d, s + "/lambda", 3)}),
         cell({num_span(d, s + "/sigma_ratio", 3)}),
         cell(d.doc().at(nlohmann::json::json_pointer(s + "/observable")).get<bool>() ? "yes"
                                                                                      : "no")});
  }
  page.table(std::move(dt));
  page.figures({{"observability_sigma_" + std::to_string(i),
                 "Posterior / prior sigma of every state of x_0 (no process noise) over the fine "
                 "phase, log axis: 1 is a state the measurements do not see; below the dotted "
                 "line (1/sqrt 2) half its prior variance is removed. Colour: block; line: "
                 "axis."},
                {"observability_lambda_" + std::to_string(i),
                 "Generalised eigenvalues of the observability Gramian against the prior "
                 "information, log axis: a direction below the dashed line (lambda = 1) is "
                 "learnt less well than it was known."}});
}

Page observability_page(const JsonReader& d) {
  Page page;
  page.title = "platalign observability";
  page.heading("summary", "Summary");
  page.para({text_span("The fine filter's linearised error model (Eq 18-20) on each case's "
                       "nominal run; every quantity is of the error state at the start of the "
                       "fine phase. lambda: "),
             str_span(d, "/definitions/lambda"), text_span(". Degree: "),
             str_span(d, "/definitions/degree"), text_span(".")});
  Table t;
  t.head = {"case", "schedule", "rank", "observable directions", "not observable"};
  for (std::size_t i = 0; i < d.size("/cases"); ++i) {
    const std::string c = case_ptr(i);
    std::vector<Span> un;
    for (std::size_t k = 0; k < d.size(c + "/unobservable"); ++k) {
      if (k) un.push_back(text_span("; "));
      un.push_back(str_span(d, json_child(c + "/unobservable", k)));
    }
    if (un.empty()) un.push_back(text_span("none"));
    t.rows.push_back(
        {cell({str_span(d, c + "/case/name")}), cell({str_span(d, c + "/schedule/fine")}),
         cell({report::int_span(d, c + "/rank/structural")}),
         cell({report::int_span(d, c + "/rank/observable_directions")}), cell(std::move(un))});
  }
  page.table(std::move(t));
  for (std::size_t i = 0; i < d.size("/cases"); ++i) case_section(page, d, i);
  return page;
}

}  // namespace

std::vector<fs::path> observability_page_outputs() {
  return {"index.html", "observability.md", "plots"};
}

ReportOutcome build_observability_pages(const fs::path& dir, const ReportOptions& opt) {
  const JsonReader d = load_observability_json(dir / "observability.json");
  const Page page = observability_page(d);
  std::vector<plots::Plot> figures;
  for (std::size_t i = 0; i < d.size("/cases"); ++i) {
    figures.push_back(sigma_plot(d, i));
    figures.push_back(lambda_plot(d, i));
  }
  ReportOutcome outcome;
  report::write_page(dir, page, figures, "observability.md", "index.html", opt, outcome);
  return outcome;
}

}  // namespace platalign
