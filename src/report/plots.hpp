#pragma once
/// \file plots.hpp
/// SVG plots through gnuplot (a subprocess; `set terminal svg`). The caller describes
/// each plot as data (series, horizontal reference lines, axis labels with units); one
/// gnuplot run renders all of them from a script and data files written into a
/// temporary directory inside the output directory, and each finished SVG is moved into
/// place by rename (a failed run leaves the previous plots untouched).
///
/// The executable is `gnuplot` on PATH, or $PLATALIGN_GNUPLOT if set.
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace platalign::plots {

/// gnuplot is missing, failed, or produced no output. The message says which and
/// carries the tail of gnuplot's own messages.
class PlotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Style {
  kLine,     ///< solid line
  kDashed,   ///< dashed line
  kDotted,   ///< dotted line
  kPoints,   ///< markers only
  kBoxes,    ///< histogram bars (x = bin centre, y = count), width Plot::box_width
  kBand,     ///< shaded band between y (lower) and y_hi (upper)
  kPalette,  ///< square markers coloured by z through Plot::palette (a map of points)
};

/// One curve. Non-finite values are gaps; on a log axis so are values <= 0.
struct Series {
  std::string title;         ///< legend entry; empty: no entry
  std::vector<double> x, y;  ///< same length
  std::vector<double> y_hi;  ///< kBand only: the upper edge
  std::vector<double> z;     ///< kPalette only: the value that colours each marker
  Style style = Style::kLine;
  std::string color = "#1f77b4";  ///< #rrggbb
  double width = 1.5;             ///< line width (gnuplot lw)
  double point_size = 0.5;        ///< kPoints, kPalette: marker size (gnuplot ps)
  int point_type = 7;             ///< kPoints: gnuplot pt (7 filled circle, 2 cross, 9 triangle)
};

/// Where a reference line's own label is written on the plot: two lines a few per cent
/// apart (a claim bound and an analytic floor) stay told apart by their labels, one above
/// its line at the left, the other below its line at the right.
enum class LabelSide { kAboveLeft, kBelowRight };

/// A horizontal reference line across the whole plot (a claim bound, a prediction).
struct HLine {
  double y = 0.0;
  std::string title;  ///< legend entry; empty: none
  std::string color = "#d62728";
  Style style = Style::kDashed;
  std::string label;  ///< written on the plot beside the line; empty: none
  LabelSide label_side = LabelSide::kAboveLeft;
};

/// A vertical reference line (a phase boundary), labelled at its top.
struct VLine {
  double x = 0.0;
  std::string label;
  std::string color = "#7f7f7f";
};

/// A marked point with its text (a time to bound).
struct Marker {
  double x = 0.0, y = 0.0;
  std::string text;
  std::string color = "#111111";
  int point_type = 7;      ///< gnuplot pt
  bool text_left = false;  ///< the text ends left of the point (else starts right of it)
};

struct Plot {
  std::string name;  ///< file stem: <name>.svg; [A-Za-z0-9_-] only
  std::string title;
  std::string x_label;  ///< with unit, e.g. "time since start of alignment (s)"
  std::string y_label;  ///< with unit
  bool log_y = false;
  bool log_x = false;  ///< values <= 0 of x are then gaps
  /// Non-empty: labelled tics at these positions instead of numbers (categorical axes, the
  /// bars of a bar chart).
  std::vector<std::pair<double, std::string>> x_tics, y_tics;
  /// kPalette series: the gnuplot palette (`set palette <this>`), the colour-box label
  /// and range (NaN: autoscale).
  std::string palette = "rgb 33,13,10";
  std::string cb_label;
  double cb_min = std::numeric_limits<double>::quiet_NaN();
  double cb_max = std::numeric_limits<double>::quiet_NaN();
  double box_width = 0.0;                  ///< kBoxes bar width in x units; 0: gnuplot's choice
  std::string key_position = "top right";  ///< gnuplot `set key` placement
  /// Fixed y range (axis units); NaN: autoscale (either end alone). Curves outside are
  /// clipped.
  double y_min = std::numeric_limits<double>::quiet_NaN();
  double y_max = std::numeric_limits<double>::quiet_NaN();
  /// Fixed x range (axis units); NaN: autoscale.
  double x_min = std::numeric_limits<double>::quiet_NaN();
  double x_max = std::numeric_limits<double>::quiet_NaN();
  std::vector<Series> series;
  std::vector<HLine> hlines;
  std::vector<VLine> vlines;
  std::vector<Marker> markers;
  /// The SVG canvas. A page shows it at about this width (report/page.cpp's grid), so
  /// font_px is the size a reader sees at 100 % zoom: every text of the plot (title, axis
  /// labels, tics, legend, labels) is set in it.
  int width_px = 640, height_px = 380;
  int font_px = 12;
  /// false: the title is not drawn (a page captions the figure with it instead).
  bool title_on_canvas = true;
};

/// The gnuplot executable used: $PLATALIGN_GNUPLOT or "gnuplot".
std::string gnuplot_executable();

/// Render every plot to out_dir/<name>.svg (out_dir is created). Throws PlotError.
/// Each line and band is thinned to what its canvas can show (points within a quarter of
/// a pixel of the line through their neighbours are dropped: a peak is never lost), and
/// gnuplot's SVG is compacted (empty groups removed, coordinates to 0.1 px), so a page
/// that inlines twenty plots stays small.
void render(const std::vector<Plot>& plots, const std::filesystem::path& out_dir);

/// Histogram of the finite values: `bins` equal bins over [min, max]. Returns the bin
/// centres and counts as a kBoxes series, and the bin width through *bin_width.
Series histogram(const std::vector<double>& values, int bins, double* bin_width);

}  // namespace platalign::plots
