#pragma once
/// \file html_report.hpp
/// The human-readable validation report: from a `platalign-report/1` document
/// (docs/report-schema.md) to DIR/index.html (self-contained: inline SVG, no scripts,
/// no network; well-formed XHTML-compatible markup), its Markdown twin DIR/report.md,
/// and the plots DIR/plots/*.svg (gnuplot, report/plots.hpp). Plus the several-case comparison
/// (compare.html / compare.md).
///
/// Every number printed from report.json sits in an element whose `data-key` attribute
/// holds the JSON pointer it came from (and `data-scale` when the printed value is a
/// multiple of it, e.g. 3 x a filter 1-sigma), so the page can be checked against the
/// document mechanically. In the comparison, `data-report` names the report's index.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/format.hpp"  // format_number: every printed number
#include "io/json_reader.hpp"
#include "io/publish.hpp"  // PublishOptions

namespace platalign {

/// Bad report input (unreadable file, malformed JSON, wrong schema, missing key or
/// wrong type): the one input error of io/json_reader.hpp. The message names the file
/// and the key path. CLI exit status 2.
using ReportInputError = InputError;

/// Read a case report: parse, check the schema and the top-level keys the pages need.
/// Throws ReportInputError.
JsonReader load_case_report(const std::filesystem::path& file);

struct ReportOptions {
  bool plots = true;  ///< false: no gnuplot; the figures say they were not generated
  /// --force / --record: into a validation record (io/publish.hpp)
  PublishOptions publish;
};

struct ReportOutcome {
  int claims = 0;                            ///< verdicts in the report(s)
  int failed = 0;                            ///< verdict "fail"
  int indeterminate = 0;                     ///< verdict "indeterminate"
  std::vector<std::filesystem::path> files;  ///< written, in order
};

/// The plot file stems of one case report (DIR/plots/<name>.svg), in page order, for
/// a report without /state_layout (today's filter) or for the given report. Both come
/// from the one figure table (report/figures.hpp).
std::vector<std::string> report_plot_names();
std::vector<std::string> report_plot_names(const JsonReader& report);

/// Read DIR/report.json; publish DIR/plots/*.svg, DIR/report.md and DIR/index.html as
/// one unit beside it (io/publish.hpp: built in a staging folder, then swapped in; the
/// rest of DIR, report.json included, is kept). Nothing changes unless the document is
/// valid and every plot rendered; with opt.plots false, old plots are removed. Throws
/// ReportInputError (bad input), plots::PlotError (gnuplot), OutputError (DIR not
/// writable; ProtectedOutputError: DIR is a validation record and not opt.publish.force),
/// Interrupted (SIGINT/SIGTERM).
ReportOutcome write_html_report(const std::filesystem::path& dir, const ReportOptions& opt = {});

/// The outputs write_html_report() owns, relative to DIR: index.html, report.md, plots.
std::vector<std::filesystem::path> case_page_outputs();

/// The pages and plots of `report`, the document written as DIR/report.json, written
/// straight into DIR, a folder being built by a Publication (`run` builds report.json and
/// its pages in one, from the document in memory: parsing the file again cost more than
/// the pages' own HTML).
ReportOutcome build_html_report(const std::filesystem::path& dir, const JsonReader& report,
                                const ReportOptions& opt = {});

/// `report` may name a report.json or a directory holding one.
std::filesystem::path resolve_report_file(const std::filesystem::path& report);

/// Several reports in one table and one envelope plot (fine β and level 3σ vs time):
/// out_dir/compare.html, out_dir/compare.md, out_dir/plots/compare_fine_envelopes.svg,
/// published as one unit (the rest of out_dir is kept).
/// The outputs write_comparison() owns, relative to OUT.
std::vector<std::filesystem::path> comparison_outputs();

ReportOutcome write_comparison(const std::vector<std::filesystem::path>& reports,
                               const std::filesystem::path& out_dir, const ReportOptions& opt = {});

}  // namespace platalign
