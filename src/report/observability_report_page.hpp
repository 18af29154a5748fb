#pragma once
/// \file observability_report_page.hpp
/// The pages of an observability analysis (`platalign observability`): from
/// observability.json ("platalign-observability/1", docs/observability-schema.md) to
/// DIR/index.html, its Markdown twin DIR/observability.md and DIR/plots/*.svg: per case
/// (per schedule) one plot of every state's posterior/prior sigma over time and one of the
/// Gramian's generalised eigenvalues. Every printed number carries its JSON pointer.
#include <filesystem>
#include <vector>

#include "report/html_report.hpp"  // ReportOptions, ReportOutcome

namespace platalign {

/// The outputs build_observability_pages() writes, relative to DIR.
std::vector<std::filesystem::path> observability_page_outputs();

/// The pages and plots of DIR/observability.json written into DIR. Throws
/// ReportInputError (bad document), plots::PlotError (gnuplot).
ReportOutcome build_observability_pages(const std::filesystem::path& dir,
                                        const ReportOptions& opt = {});

}  // namespace platalign
