#pragma once
/// \file study_report.hpp
/// The pages of a design study: from a sweep's study.json (docs/study-schema.md) to
/// index.html (self-contained, inline SVG), its Markdown twin study.md and plots/*.svg:
/// 3σ of α β γ (coarse and fine) vs each axis with the 95 % band, time-to-bound vs each
/// axis for every claim (never reached drawn at the end of the phase, marked, never as
/// 0), the fine azimuth 3σ over time at every point, and for a two-axis grid the verdict
/// map and the time-to-bound map of each claim. Every number printed carries the JSON
/// pointer it came from (`data-key`), as on the case pages.
#include <filesystem>
#include <vector>

#include "io/json_reader.hpp"
#include "report/html_report.hpp"  // ReportOptions, ReportOutcome

namespace platalign {

/// The outputs build_study_pages() writes, relative to the folder: index.html, study.md, plots.
std::vector<std::filesystem::path> study_page_outputs();

/// Read dir/study.json and write dir/index.html, dir/study.md and dir/plots/*.svg into dir
/// (a folder being built by a Publication). Everything is built from the document before
/// anything is written. Throws InputError (bad document), plots::PlotError (gnuplot).
ReportOutcome build_study_pages(const std::filesystem::path& dir, const ReportOptions& opt = {});

}  // namespace platalign
