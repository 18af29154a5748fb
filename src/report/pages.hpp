#pragma once
/// \file pages.hpp
/// The pages of the report layer (internal to src/report/): each is built whole from
/// its document(s) before anything is written, so a bad key stops with nothing changed.
#include <string>
#include <vector>

#include "io/json_reader.hpp"
#include "report/figures.hpp"
#include "report/html_report.hpp"
#include "report/page.hpp"
#include "report/plots.hpp"

namespace platalign::report {

/// The case page of one report; counts its verdicts into `outcome`.
Page case_page(const JsonReader& d, const CaseFigures& figures, ReportOutcome& outcome);

/// The comparison page of several reports (labels: one per report, unique).
Page compare_page(const std::vector<JsonReader>& docs, const std::vector<std::string>& labels,
                  ReportOutcome& outcome);
/// The comparison's one plot: fine β and level 3σ vs time per case.
plots::Plot compare_plot(const std::vector<JsonReader>& docs,
                         const std::vector<std::string>& labels);

/// A finished page into `dir`: its plots rendered into dir/plots (unless !opt.plots), then
/// dir/<markdown_name> and dir/<html_name>; each file written is appended to outcome.files.
/// The page and the plots are built (every key read) before this is called.
void write_page(const std::filesystem::path& dir, const Page& page,
                const std::vector<plots::Plot>& figures, const std::string& markdown_name,
                const std::string& html_name, const ReportOptions& opt, ReportOutcome& outcome);

}  // namespace platalign::report
