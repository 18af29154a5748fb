#pragma once
/// \file design_report_page.hpp
/// The pages of a schedule design (`platalign design`): from design.json
/// ("platalign-design/1", docs/design-schema.md) to DIR/index.html, DIR/design.md and
/// DIR/plots/*.svg: the winner, the case's own schedule and the runner-ups with their
/// time-to-bound and margins per fine claim, the Monte Carlo confirmation, and the fine
/// 3-sigma envelopes of the winner and of the case's own schedule against the bounds.
#include <filesystem>
#include <vector>

#include "report/html_report.hpp"  // ReportOptions, ReportOutcome

namespace platalign {

std::vector<std::filesystem::path> design_page_outputs();

/// Throws ReportInputError (bad document), plots::PlotError (gnuplot).
ReportOutcome build_design_pages(const std::filesystem::path& dir, const ReportOptions& opt = {});

}  // namespace platalign
