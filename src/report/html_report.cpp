#include "report/html_report.hpp"

#include <map>

#include "io/files.hpp"
#include "io/publish.hpp"
#include "io/report_schema.hpp"
#include "report/figures.hpp"
#include "report/layout.hpp"
#include "report/pages.hpp"
#include "report/plots.hpp"

namespace platalign {

using report::CaseFigures;
namespace fs = std::filesystem;

namespace {

/// Throws ReportInputError unless d has what a case report's pages read.
void require_case_report_keys(const JsonReader& d) {
  for (const char* key :
       {"/tool", "/case", "/seed", "/runs", "/failed_runs", "/performance", "/phases/coarse",
        "/phases/fine", "/coarse_solver_comparison", "/envelopes/coarse", "/envelopes/fine",
        "/verdicts", "/predictions", "/sample_run", "/assumptions"})
    (void)d.at(key);
  (void)d.size("/verdicts");
  // The paper's Table 2 belongs to a case that says it is the paper's experiment.
  if (d.has("/reference") && d.text("/reference") == "paper") (void)d.at("/paper_table2");
}

}  // namespace

JsonReader load_case_report(const fs::path& file) {
  JsonReader d = load_report_json(file);
  require_case_report_keys(d);
  return d;
}

fs::path resolve_report_file(const fs::path& report) {
  std::error_code ec;
  if (fs::is_directory(report, ec)) return report / "report.json";
  return report;
}

namespace {

std::vector<std::string> names_of(const std::vector<report::FigureSpec>& table) {
  std::vector<std::string> names;
  for (const auto& f : table) names.push_back(f.name);
  return names;
}

}  // namespace

std::vector<std::string> report_plot_names() {
  return names_of(report::case_figure_table(report::default_state_layout()));
}

std::vector<std::string> report_plot_names(const JsonReader& report) {
  return names_of(report::case_figure_table(report::state_layout(report), report.has("/per_run")));
}

namespace {

/// The pages and plots of report d, written into dir (a folder being built).
ReportOutcome build_pages(const JsonReader& d, const fs::path& dir, const ReportOptions& opt) {
  // Everything is built from the document before anything is written: a bad key stops
  // the command with nothing changed.
  const CaseFigures figures = report::build_case_figures(d);
  ReportOutcome outcome;
  const report::Page page = report::case_page(d, figures, outcome);
  report::write_page(dir, page, figures.plots, "report.md", "index.html", opt, outcome);
  return outcome;
}

/// The outcome with its files named as published.
ReportOutcome as_published(ReportOutcome o, const Publication& pub) {
  for (auto& f : o.files) f = pub.published(f);
  return o;
}

}  // namespace

std::vector<fs::path> case_page_outputs() { return {"index.html", "report.md", "plots"}; }

std::vector<fs::path> comparison_outputs() {
  return {"compare.html", "compare.md", fs::path("plots") / "compare_fine_envelopes.svg"};
}

ReportOutcome build_html_report(const fs::path& dir, const JsonReader& report,
                                const ReportOptions& opt) {
  require_case_report_keys(report);
  return build_pages(report, dir, opt);
}

ReportOutcome write_html_report(const fs::path& dir, const ReportOptions& opt) {
  const JsonReader d = load_case_report(dir / "report.json");
  Publication pub(dir, case_page_outputs(), opt.publish);  // carries report.json (and the rest)
  const ReportOutcome outcome = build_pages(d, pub.dir(), opt);
  pub.commit();
  return as_published(outcome, pub);
}

ReportOutcome write_comparison(const std::vector<fs::path>& reports, const fs::path& out_dir,
                               const ReportOptions& opt) {
  if (reports.empty()) throw ReportInputError("compare: no reports given");
  std::vector<JsonReader> docs;
  for (const auto& r : reports) docs.push_back(load_case_report(resolve_report_file(r)));
  std::vector<std::string> labels;
  std::map<std::string, int> seen;
  for (const auto& d : docs) ++seen[d.text("/case/name")];
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const std::string name = docs[i].text("/case/name");
    labels.push_back(seen[name] > 1 ? name + " #" + std::to_string(i) : name);
  }
  ReportOutcome outcome;
  const report::Page page = report::compare_page(docs, labels, outcome);
  const plots::Plot plot = report::compare_plot(docs, labels);
  // Only the comparison's own files: OUT may also hold a case report.
  Publication pub(out_dir, comparison_outputs(), opt.publish);
  report::write_page(pub.dir(), page, {plot}, "compare.md", "compare.html", opt, outcome);
  pub.commit();
  return as_published(outcome, pub);
}

namespace report {

void write_page(const fs::path& dir, const Page& page, const std::vector<plots::Plot>& figures,
                const std::string& markdown_name, const std::string& html_name,
                const ReportOptions& opt, ReportOutcome& outcome) {
  const fs::path plot_dir = dir / "plots";
  if (opt.plots) {
    plots::render(figures, plot_dir);
    for (const auto& p : figures) outcome.files.push_back(plot_dir / (p.name + ".svg"));
  }
  const std::string html = render_html(page, plot_dir, opt.plots);
  write_file_atomic((dir / markdown_name).string(), render_markdown(page, opt.plots));
  outcome.files.push_back(dir / markdown_name);
  write_file_atomic((dir / html_name).string(), html);
  outcome.files.push_back(dir / html_name);
}

}  // namespace report

}  // namespace platalign
