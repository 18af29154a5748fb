#pragma once
/// \file budget_report.hpp
/// The pages of an error budget (`platalign budget`): from budget.json
/// (docs/budget-schema.md, "platalign-budget/1") to DIR/index.html, its Markdown twin
/// DIR/budget.md and DIR/plots/*.svg (one stacked bar chart of the variance shares per
/// evaluation epoch). Every printed number carries the JSON pointer it came from
/// (`data-key`; `data-scale` 100 for a share printed in percent).
#include <filesystem>
#include <vector>

#include "report/html_report.hpp"  // ReportOptions, ReportOutcome

namespace platalign {

/// The outputs build_budget_pages() writes, relative to DIR: index.html, budget.md, plots.
std::vector<std::filesystem::path> budget_page_outputs();

/// The pages and plots of DIR/budget.json written straight into DIR (a folder being built
/// by a Publication). Everything is built from the document before anything is written.
/// Throws ReportInputError (bad document), plots::PlotError (gnuplot).
ReportOutcome build_budget_pages(const std::filesystem::path& dir, const ReportOptions& opt = {});

}  // namespace platalign
