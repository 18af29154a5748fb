#pragma once
/// \file figures.hpp
/// The one table of the case report's figures: each entry names its plot file, the
/// figure block of the page it is shown in, and the function that builds it from the
/// report. The plot list, the plot names (report_plot_names) and each block's figures
/// are all derived from this table; the state figures come from /state_layout.
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "io/json_reader.hpp"
#include "report/layout.hpp"
#include "report/page.hpp"
#include "report/plots.hpp"

namespace platalign::report {

/// The figure blocks of the case page, in page order.
namespace figure_block {
inline constexpr const char* kHeadline = "headline";                 ///< the summary's figure
inline constexpr const char* kSampleRun = "sample_run";              ///< Figs 3-8, one run
inline constexpr const char* kEnvelopesCoarse = "envelopes_coarse";  ///< coarse α β γ 3σ
inline constexpr const char* kEnvelopesFine = "envelopes_fine";      ///< fine α β γ 3σ
inline constexpr const char* kCovariance = "covariance";             ///< linear covariance
inline constexpr const char* kHistograms = "histograms";             ///< final errors
inline constexpr const char* kStates = "states";                     ///< estimated state blocks
inline constexpr const char* kNees = "nees";                         ///< filter consistency
}  // namespace figure_block

struct FigureSpec {
  std::string name;   ///< plots/<name>.svg and the figure's id
  std::string block;  ///< a figure_block id
  /// Builds the plot from the report (the name is set from `name`; the title is the
  /// figure's caption on the page).
  std::function<plots::Plot(const JsonReader&)> build;
};

/// The case report's figures, in page order, for a filter of the given state layout; the
/// histograms only for a report with per-run values (`/per_run`).
std::vector<FigureSpec> case_figure_table(const std::vector<StateBlock>& layout,
                                          bool per_run = true);

/// The table for one report, with every plot built (same order).
struct CaseFigures {
  std::vector<FigureSpec> specs;
  std::vector<plots::Plot> plots;
  /// The figures of one block, captioned with their titles (and the caption's note).
  std::vector<FigureRef> in(const std::string& block) const;
};
/// Builds every figure before anything is written: a bad key throws InputError.
CaseFigures build_case_figures(const JsonReader& d);

/// Canvas sizes: a small figure is shown three to a row on a wide screen, a large one two
/// (report/page.cpp's grid); text is plots::Plot::font_px either way.
inline constexpr int kSmallWidth = 440, kSmallHeight = 280;
inline constexpr int kLargeWidth = 640, kLargeHeight = 360;
bool is_small(const plots::Plot& p);

// Plot vocabulary shared with the comparison page.
inline constexpr const char* kBoundColor = "#d62728";
inline constexpr const char* kFilterColor = "#111111";
inline constexpr const char* kFloorColor = "#7f7f7f";
inline constexpr const char* kTimeLabel = "time since start of alignment (s)";
/// Does the report hold a sample run (/sample_run/ok)? False when no run succeeded (or, in
/// an older report, when run 0 failed): its figures are empty and the page says why.
bool sample_run_kept(const JsonReader& d);

/// x and y arrays of equal length (null entries NaN), or an InputError naming both.
std::pair<std::vector<double>, std::vector<double>> xy(const JsonReader& d,
                                                       const std::string& x_ptr,
                                                       const std::string& y_ptr);
plots::Series line(std::string title, std::vector<double> x, std::vector<double> y,
                   const std::string& color, plots::Style style = plots::Style::kLine);

}  // namespace platalign::report
