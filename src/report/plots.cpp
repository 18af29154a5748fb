#include "report/plots.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string_view>

#include "io/publish.hpp"

extern char** environ;

namespace platalign::plots {

namespace fs = std::filesystem;

namespace {

/// A gnuplot single-quoted string: no escape processing, '' is a literal quote.
std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char ch : s) {
    if (ch == '\'')
      out += "''";
    else if (ch == '\n')
      out += ' ';
    else
      out += ch;
  }
  return out + "'";
}

bool plottable(double y, bool log_y) { return std::isfinite(y) && (!log_y || y > 0.0); }

bool has_points(const Series& s, bool log_y, bool log_x) {
  for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
    if (!plottable(s.x[i], log_x)) continue;
    if (s.style == Style::kPalette && !(i < s.z.size() && std::isfinite(s.z[i]))) continue;
    if (s.style == Style::kBand) {
      if (i < s.y_hi.size() && plottable(s.y[i], log_y) && plottable(s.y_hi[i], log_y)) return true;
    } else if (plottable(s.y[i], log_y)) {
      return true;
    }
  }
  return false;
}

/// The plot's data area in pixels, as gnuplot's autoscale would set it: the data's
/// extent (gnuplot rounds it out to tics, which only shrinks a pixel: the thinning errs
/// towards keeping points).
struct Screen {
  double x0 = 0.0, x1 = 1.0, y0 = 0.0, y1 = 1.0;
  bool log_x = false, log_y = false;
  double w_px = 1.0, h_px = 1.0;
  double x(double v) const { return ((log_x ? std::log10(v) : v) - x0) / (x1 - x0) * w_px; }
  double y(double v) const { return ((log_y ? std::log10(v) : v) - y0) / (y1 - y0) * h_px; }
};

Screen screen_of(const Plot& p) {
  Screen sc;
  sc.log_x = p.log_x;
  sc.log_y = p.log_y;
  sc.w_px = std::max(1, p.width_px - 90);  // less the tics, labels and margins
  sc.h_px = std::max(1, p.height_px - 80);
  double xl = INFINITY, xh = -INFINITY, yl = INFINITY, yh = -INFINITY;
  const auto take_y = [&](double v) {
    if (!plottable(v, p.log_y)) return;
    const double t = p.log_y ? std::log10(v) : v;
    yl = std::min(yl, t);
    yh = std::max(yh, t);
  };
  for (const Series& s : p.series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!plottable(s.x[i], p.log_x)) continue;
      const double t = p.log_x ? std::log10(s.x[i]) : s.x[i];
      xl = std::min(xl, t);
      xh = std::max(xh, t);
      take_y(s.y[i]);
      if (i < s.y_hi.size()) take_y(s.y_hi[i]);
    }
  for (const HLine& h : p.hlines) take_y(h.y);
  const auto axis = [](double v, bool log) { return log ? std::log10(v) : v; };
  if (std::isfinite(p.x_min) && std::isfinite(p.x_max) && p.x_max > p.x_min) {
    xl = axis(p.x_min, p.log_x);
    xh = axis(p.x_max, p.log_x);
  }
  if (std::isfinite(p.y_min) && plottable(p.y_min, p.log_y)) yl = axis(p.y_min, p.log_y);
  if (std::isfinite(p.y_max) && plottable(p.y_max, p.log_y)) yh = axis(p.y_max, p.log_y);
  if (std::isfinite(xl) && xh > xl) {
    sc.x0 = xl;
    sc.x1 = xh;
  }
  if (std::isfinite(yl) && yh > yl) {
    sc.y0 = yl;
    sc.y1 = yh;
  }
  return sc;
}

/// Ramer-Douglas-Peucker on one run [a, b] of drawable points of (x, y): marks in `keep`
/// every point farther than tol_px from the chord of the points kept around it.
void simplify_run(const std::vector<double>& sx, const std::vector<double>& sy, std::size_t a,
                  std::size_t b, double tol_px, std::vector<char>& keep) {
  keep[a] = keep[b] = 1;
  std::vector<std::pair<std::size_t, std::size_t>> todo{{a, b}};
  while (!todo.empty()) {
    const auto [i, j] = todo.back();
    todo.pop_back();
    if (j <= i + 1) continue;
    const double dx = sx[j] - sx[i], dy = sy[j] - sy[i];
    const double len = std::hypot(dx, dy);
    double worst = -1.0;
    std::size_t at = i;
    for (std::size_t k = i + 1; k < j; ++k) {
      const double d = len > 0.0 ? std::abs(dy * (sx[k] - sx[i]) - dx * (sy[k] - sy[i])) / len
                                 : std::hypot(sx[k] - sx[i], sy[k] - sy[i]);
      if (d > worst) {
        worst = d;
        at = k;
      }
    }
    if (worst > tol_px) {
      keep[at] = 1;
      todo.push_back({i, at});
      todo.push_back({at, j});
    }
  }
}

/// The points of a line or band worth drawing on its canvas: every gap (a non-drawable
/// value, which breaks the line) and, in each run between gaps, what simplify_run keeps
/// (for a band, what either edge needs). Markers, bars and maps keep every point.
std::vector<char> drawn_points(const Series& s, const Screen& sc) {
  const std::size_t n = std::min(s.x.size(), s.y.size());
  std::vector<char> keep(n, 1);
  if (s.style == Style::kPoints || s.style == Style::kPalette || s.style == Style::kBoxes)
    return keep;
  constexpr double kTolerancePx = 0.25;
  const bool band = s.style == Style::kBand;
  const auto drawable = [&](std::size_t i) {
    return plottable(s.x[i], sc.log_x) && plottable(s.y[i], sc.log_y) &&
           (!band || (i < s.y_hi.size() && plottable(s.y_hi[i], sc.log_y)));
  };
  std::vector<double> px(n), py(n), py_hi(n);
  for (std::size_t i = 0; i < n; ++i)
    if (drawable(i)) {
      px[i] = sc.x(s.x[i]);
      py[i] = sc.y(s.y[i]);
      if (band) py_hi[i] = sc.y(s.y_hi[i]);
    }
  std::fill(keep.begin(), keep.end(), 0);
  std::size_t i = 0;
  while (i < n) {
    if (!drawable(i)) {
      keep[i++] = 1;  // a gap
      continue;
    }
    std::size_t j = i;
    while (j + 1 < n && drawable(j + 1)) ++j;
    simplify_run(px, py, i, j, kTolerancePx, keep);
    if (band) simplify_run(px, py_hi, i, j, kTolerancePx, keep);
    i = j + 1;
  }
  return keep;
}

void write_series_data(const Series& s, const Screen& sc, const fs::path& file) {
  const bool log_y = sc.log_y, log_x = sc.log_x;
  const std::vector<char> keep = drawn_points(s, sc);
  std::ofstream out(file);
  if (!out) throw PlotError("cannot write " + file.string());
  out << std::setprecision(9);
  const auto value = [&](double v) -> std::string {
    if (!plottable(v, log_y)) return "NaN";
    std::ostringstream t;
    t << std::setprecision(9) << v;
    return t.str();
  };
  bool broken = true;  // the last line written is a break
  for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
    if (!keep[i]) continue;
    if (!plottable(s.x[i], log_x)) {
      if (!broken) out << '\n';  // a blank line: gnuplot starts a new line (or band) here
      broken = true;
      continue;
    }
    broken = false;
    out << s.x[i] << ' ' << value(s.y[i]);
    if (s.style == Style::kBand) out << ' ' << value(i < s.y_hi.size() ? s.y_hi[i] : NAN);
    if (s.style == Style::kPalette) {
      const double z = i < s.z.size() ? s.z[i] : NAN;
      out << ' ';
      if (std::isfinite(z))
        out << z;
      else
        out << "NaN";
    }
    out << '\n';
  }
  if (!out) throw PlotError("write failed: " + file.string());
}

std::string style_clause(Style style, const std::string& color, double width,
                         double point_size = 0.5, int point_type = 7) {
  std::ostringstream c;
  c << std::setprecision(3);
  const std::string lc = " lc rgb " + quoted(color);
  switch (style) {
    case Style::kLine:
      c << "with lines lw " << width << lc;
      break;
    case Style::kDashed:
      c << "with lines dt 2 lw " << width << lc;
      break;
    case Style::kDotted:
      c << "with lines dt 3 lw " << width << lc;
      break;
    case Style::kPoints:
      c << "with points pt " << point_type << " ps " << point_size << lc;
      break;
    case Style::kPalette:
      c << "with points pt 5 ps " << point_size << " lc palette";
      break;
    case Style::kBoxes:
      c << "with boxes fs solid 0.55 border lc rgb '#404040'"
        << " fc rgb " << quoted(color);
      break;
    case Style::kBand:
      c << "with filledcurves fs transparent solid 0.4 noborder" << lc;
      break;
  }
  return c.str();
}

std::string title_clause(const std::string& t) {
  return t.empty() ? "notitle" : "title " + quoted(t);
}

/// The gnuplot commands for one plot; its data files are written into dir.
std::string plot_commands(const Plot& p, std::size_t index, const fs::path& dir) {
  std::ostringstream g;
  g << std::setprecision(10);
  g << "reset\n";
  g << "set terminal svg size " << p.width_px << ',' << p.height_px << " font 'sans," << p.font_px
    << "' noenhanced background rgb 'white'\n";
  g << "set output " << quoted((dir / (p.name + ".svg")).string()) << "\n";
  if (p.title_on_canvas) g << "set title " << quoted(p.title) << "\n";
  g << "set xlabel " << quoted(p.x_label) << "\n";
  g << "set ylabel " << quoted(p.y_label) << "\n";
  // Grid lines at the major tics only: on a log axis the minor ones (2..9 per decade)
  // were a third of a figure's bytes; the minor tics themselves stay on the axis.
  g << "set grid xtics ytics lc rgb '#dddddd'\n";
  g << "set key " << p.key_position << " samplen 2\n";
  g << "set border 3\nset xtics nomirror\nset ytics nomirror\n";
  // The only functions plotted are the constant reference lines: two samples draw them.
  g << "set samples 2\n";
  std::vector<std::string> clauses;
  const Screen screen = screen_of(p);
  for (std::size_t k = 0; k < p.series.size(); ++k) {
    const Series& s = p.series[k];
    if (!has_points(s, p.log_y, p.log_x)) continue;
    const fs::path data = dir / ("plot" + std::to_string(index) + "_" + std::to_string(k) + ".dat");
    write_series_data(s, screen, data);
    const std::string cols =
        s.style == Style::kBand || s.style == Style::kPalette ? "1:2:3" : "1:2";
    clauses.push_back(quoted(data.string()) + " using " + cols + " " +
                      style_clause(s.style, s.color, s.width, s.point_size, s.point_type) + " " +
                      title_clause(s.title));
  }
  if (clauses.empty()) {
    // gnuplot refuses a plot without a single defined point; say so on the canvas.
    g << "set label 1 'no data' at graph 0.5, graph 0.5 center font ',14'\n"
         "set xrange [0:1]\nset yrange [0:1]\nplot -1 notitle\n";
    return g.str();
  }
  // A little room above and below the data so a bound equal to the data range's end
  // (often a round number on a tic) does not vanish into the border.
  const bool boxes = std::any_of(p.series.begin(), p.series.end(),
                                 [](const Series& s) { return s.style == Style::kBoxes; });
  const auto end = [](double v) {
    std::ostringstream e;
    e << std::setprecision(10);
    if (std::isfinite(v))
      e << v;
    else
      e << '*';
    return e.str();
  };
  if (std::isfinite(p.y_min) && std::isfinite(p.y_max) && p.y_max > p.y_min)
    g << "set yrange [" << p.y_min << ":" << p.y_max << "]\n";
  else if (std::isfinite(p.y_min) || std::isfinite(p.y_max))
    g << "set yrange [" << end(p.y_min) << ":" << end(p.y_max) << "]\n"
      << "set offsets 0, 0, graph 0.04, graph 0.04\n";
  else if (boxes)
    g << "set yrange [0:*]\nset offsets 0, 0, graph 0.04, 0\n";
  else
    g << "set offsets 0, 0, graph 0.04, graph 0.04\n";
  if (std::isfinite(p.x_min) && std::isfinite(p.x_max) && p.x_max > p.x_min)
    g << "set xrange [" << p.x_min << ":" << p.x_max << "]\n";
  if (!p.x_tics.empty()) g << "set grid noxtics\n";
  if (p.log_y) {
    g << "set logscale y\nset format y '%g'\n";
    // Under a decade and a half a log axis has one or two labelled tics: label 2 and 5
    // of every decade too, so a value can be read off.
    if (screen.y1 - screen.y0 < 1.5) {
      std::vector<double> extra;
      for (int k = static_cast<int>(std::floor(screen.y0));
           k < static_cast<int>(std::ceil(screen.y1)); ++k)  // the decades the data span
        for (double m : {2.0, 5.0}) extra.push_back(m * std::pow(10.0, k));
      g << "set ytics add (";
      for (std::size_t i = 0; i < extra.size(); ++i) g << (i ? ", " : "") << extra[i];
      g << ")\n";
    }
  }
  if (p.log_x) g << "set logscale x\nset format x '%g'\n";
  const auto tics = [&g](const char* axis, const std::vector<std::pair<double, std::string>>& t) {
    if (t.empty()) return;
    g << "set " << axis << "tics (";
    for (std::size_t i = 0; i < t.size(); ++i)
      g << (i ? ", " : "") << quoted(t[i].second) << " " << t[i].first;
    g << ")\n";
  };
  tics("x", p.x_tics);
  tics("y", p.y_tics);
  const bool palette = std::any_of(p.series.begin(), p.series.end(),
                                   [](const Series& s) { return s.style == Style::kPalette; });
  // Room around categorical values and map cells so the markers stay inside the frame.
  if (!p.x_tics.empty() || !p.y_tics.empty() || palette)
    g << "set offsets graph 0.08, graph 0.08, graph 0.08, graph 0.08\n";
  if (palette) {
    g << "set palette " << p.palette << "\n";
    if (!p.cb_label.empty()) g << "set cblabel " << quoted(p.cb_label) << "\n";
    if (std::isfinite(p.cb_min) && std::isfinite(p.cb_max) && p.cb_max > p.cb_min)
      g << "set cbrange [" << p.cb_min << ":" << p.cb_max << "]\n";
  }
  if (p.box_width > 0.0) g << "set boxwidth " << p.box_width << " absolute\n";
  int label_tag = 100;  // set label <tag>: after the canvas's own "no data" label 1
  for (const HLine& h : p.hlines) {
    if (!plottable(h.y, p.log_y) || h.label.empty()) continue;
    const bool above = h.label_side == LabelSide::kAboveLeft;
    g << "set label " << label_tag++ << " " << quoted(h.label) << " at graph "
      << (above ? "0.02" : "0.98") << ", first " << h.y << (above ? " left" : " right")
      << " offset 0," << (above ? "0.55" : "-0.6") << " textcolor rgb " << quoted(h.color)
      << " front\n";
  }
  for (const VLine& v : p.vlines) {
    if (!plottable(v.x, p.log_x)) continue;
    g << "set arrow from first " << v.x << ", graph 0 to first " << v.x
      << ", graph 1 nohead dt 3 lw 1 lc rgb " << quoted(v.color) << " back\n";
    if (!v.label.empty())
      g << "set label " << label_tag++ << " " << quoted(v.label) << " at first " << v.x
        << ", graph 0.97 right offset -0.5,0 textcolor rgb " << quoted(v.color) << "\n";
  }
  for (const Marker& m : p.markers) {
    if (!plottable(m.x, p.log_x) || !plottable(m.y, p.log_y)) continue;
    g << "set label " << label_tag++ << " " << quoted(m.text) << " at first " << m.x << ", first "
      << m.y << (m.text_left ? " right" : " left") << " point pt " << m.point_type
      << " ps 1.3 lc rgb " << quoted(m.color) << " offset " << (m.text_left ? "-0.7" : "0.7")
      << ",-0.9 textcolor rgb " << quoted(m.color) << " front\n";
  }
  for (const HLine& h : p.hlines) {
    if (!plottable(h.y, p.log_y)) continue;
    std::ostringstream c;
    c << std::setprecision(10) << h.y << " " << style_clause(h.style, h.color, 1.5) << " "
      << title_clause(h.title);
    clauses.push_back(c.str());
  }
  g << "plot ";
  for (std::size_t i = 0; i < clauses.size(); ++i) g << (i ? ", \\\n     " : "") << clauses[i];
  g << "\n";
  return g.str();
}

std::string read_tail(const fs::path& file, std::size_t max_chars) {
  std::ifstream in(file);
  std::ostringstream s;
  s << in.rdbuf();
  std::string t = s.str();
  if (t.size() > max_chars) t = "..." + t.substr(t.size() - max_chars);
  return t;
}

/// Run `gnuplot script` with stdout and stderr into log; returns its exit status.
int run_gnuplot(const std::string& exe, const fs::path& script, const fs::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::string script_arg = script.string();
  std::vector<char*> argv{const_cast<char*>(exe.c_str()), script_arg.data(), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc == ENOENT)
    throw PlotError("gnuplot not found: '" + exe +
                    "' is not on PATH (install gnuplot-nox, or point $PLATALIGN_GNUPLOT at it)");
  if (rc != 0) throw PlotError("cannot start gnuplot '" + exe + "': " + std::strerror(rc));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw PlotError(std::string("waitpid(gnuplot): ") + std::strerror(errno));
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

/// gnuplot's SVG, compacted: its empty groups removed (it opens one per layer and style
/// change) and the coordinates of paths and polygons rounded to 0.1 px. Text, styles and
/// every other attribute are left as written.
std::string compact_svg(const std::string& svg) {
  // 1. Empty groups "<g ...>" + whitespace + "</g>", innermost first (a parent emptied by
  // the removal of its children goes on the next pass).
  std::string s = svg;
  for (bool changed = true; changed;) {
    changed = false;
    std::string out;
    out.reserve(s.size());
    std::size_t copied = 0;
    for (std::size_t i = s.find("<g "); i != std::string::npos; i = s.find("<g ", i + 1)) {
      if (i < copied) continue;
      const std::size_t gt = s.find('>', i);
      if (gt == std::string::npos || s[gt - 1] == '/') continue;
      std::size_t j = gt + 1;
      while (j < s.size() && std::isspace(static_cast<unsigned char>(s[j]))) ++j;
      if (s.compare(j, 4, "</g>") != 0) continue;
      std::size_t end = j + 4;
      if (end < s.size() && s[end] == '\n') ++end;
      out.append(s, copied, i - copied);
      copied = end;
      changed = true;
    }
    out.append(s, copied, std::string::npos);
    s = std::move(out);
  }
  // 2. A style group closed and at once reopened with the same attributes (gnuplot
  // opens one per tic and per line) is one group: only groups of presentation
  // attributes ("<g fill=...", no id, no transform) are joined.
  {
    std::string t;
    t.reserve(s.size());
    std::vector<std::string> open;  // the opening tags of the groups around the cursor
    std::size_t k = 0;
    while (k < s.size()) {
      const std::size_t lt = s.find('<', k);
      if (lt == std::string::npos) break;
      const std::size_t gt = s.find('>', lt);
      if (gt == std::string::npos) break;
      t.append(s, k, lt - k);
      const std::string_view tag(s.data() + lt, gt + 1 - lt);
      if (tag.starts_with("<g ") && !tag.ends_with("/>")) {
        open.emplace_back(tag);
      } else if (tag == "</g>" && !open.empty()) {
        std::size_t next = gt + 1;
        while (next < s.size() && std::isspace(static_cast<unsigned char>(s[next]))) ++next;
        const std::string& mine = open.back();
        if (mine.starts_with("<g fill=") && s.compare(next, mine.size(), mine) == 0) {
          k = next + mine.size();  // the group goes on
          continue;
        }
        open.pop_back();
      }
      t.append(tag);
      k = gt + 1;
    }
    t.append(s, k, std::string::npos);
    s = std::move(t);
  }
  // 3. The SVG defaults gnuplot spells out on every group (butt caps, miter joins: it
  // never draws otherwise here, and its groups do not nest inside one that does).
  for (const std::string_view attr : {std::string_view(" stroke-linecap=\"butt\""),
                                      std::string_view(" stroke-linejoin=\"miter\"")}) {
    std::string t;
    t.reserve(s.size());
    std::size_t from = 0;
    for (std::size_t k = s.find(attr); k != std::string::npos; k = s.find(attr, from)) {
      t.append(s, from, k - from);
      from = k + attr.size();
    }
    t.append(s, from, std::string::npos);
    s = std::move(t);
  }
  // 4. Coordinates: the values of d='...' and points = '...', numbers to one decimal; after
  // the <defs>, whose point symbols are drawn in units of the marker size.
  std::string out;
  out.reserve(s.size());
  std::size_t copied = 0;
  const std::size_t defs_end = s.find("</defs>");
  std::size_t i = defs_end == std::string::npos ? 0 : defs_end;
  while (i < s.size()) {
    std::size_t at = std::string::npos, len = 0;
    for (const std::string_view opener :
         {std::string_view(" d='"), std::string_view("points = '")}) {
      const std::size_t k = s.find(opener, i);
      if (k < at) {
        at = k;
        len = opener.size();
      }
    }
    if (at == std::string::npos) break;
    // Only an attribute of a tag: the same letters in a text (a label, a legend entry)
    // are the text's.
    const std::size_t open = s.rfind('<', at), close = s.rfind('>', at);
    if (open == std::string::npos || (close != std::string::npos && close > open)) {
      i = at + len;
      continue;
    }
    const std::size_t v0 = at + len;
    const std::size_t v1 = s.find('\'', v0);
    if (v1 == std::string::npos) break;
    out.append(s, copied, v0 - copied);
    std::size_t k = v0;
    while (k < v1) {
      const char ch = s[k];
      const bool starts_number = std::isdigit(static_cast<unsigned char>(ch)) ||
                                 ((ch == '-' || ch == '.') && k + 1 < v1 &&
                                  std::isdigit(static_cast<unsigned char>(s[k + 1])));
      if (!starts_number) {
        out += ch;
        ++k;
        continue;
      }
      std::size_t e = k + 1;
      while (e < v1 && (std::isdigit(static_cast<unsigned char>(s[e])) || s[e] == '.')) ++e;
      const std::string token = s.substr(k, e - k);
      if (token.find('.') == std::string::npos) {
        out += token;
      } else {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.1f", std::strtod(token.c_str(), nullptr));
        std::string r = buf;
        if (r.size() > 2 && r.compare(r.size() - 2, 2, ".0") == 0) r.resize(r.size() - 2);
        if (r == "-0") r = "0";
        out += r;
      }
      k = e;
    }
    copied = v1;
    i = v1;
  }
  out.append(s, copied, std::string::npos);
  return out;
}

/// A scratch directory removed on scope exit.
struct ScratchDir {
  fs::path path;
  explicit ScratchDir(const fs::path& parent) {
    static std::atomic<unsigned> counter{0};
    path =
        parent / (".gnuplot-tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
};

}  // namespace

std::string gnuplot_executable() {
  const char* env = std::getenv("PLATALIGN_GNUPLOT");
  return env && *env ? std::string(env) : std::string("gnuplot");
}

void render(const std::vector<Plot>& plots, const fs::path& out_dir) {
  if (plots.empty()) return;
  for (const Plot& p : plots) {
    const bool ok_name = !p.name.empty() && std::all_of(p.name.begin(), p.name.end(), [](char ch) {
      return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
    });
    if (!ok_name) throw PlotError("bad plot name '" + p.name + "'");
  }
  fs::create_directories(out_dir);
  ScratchDir scratch(out_dir);
  std::ostringstream script;
  script << "# generated by platalign: " << plots.size() << " plots\nset encoding utf8\n";
  for (std::size_t i = 0; i < plots.size(); ++i) script << plot_commands(plots[i], i, scratch.path);
  script << "unset output\n";
  const fs::path script_file = scratch.path / "plots.gp";
  const fs::path log_file = scratch.path / "gnuplot.log";
  {
    std::ofstream out(script_file);
    out << script.str();
    if (!out) throw PlotError("cannot write " + script_file.string());
  }
  const std::string exe = gnuplot_executable();
  const int status = run_gnuplot(exe, script_file, log_file);
  throw_if_interrupted();  // a Ctrl-C reaches gnuplot too: say so, not "gnuplot failed"
  if (status != 0)
    throw PlotError("gnuplot ('" + exe + "') failed with exit status " + std::to_string(status) +
                    " rendering " + std::to_string(plots.size()) + " plots into " +
                    out_dir.string() + ":\n" + read_tail(log_file, 1500));
  for (const Plot& p : plots) {
    const fs::path svg = scratch.path / (p.name + ".svg");
    std::error_code ec;
    if (!fs::exists(svg) || fs::file_size(svg, ec) == 0)
      throw PlotError("gnuplot wrote no " + p.name + ".svg:\n" + read_tail(log_file, 1500));
  }
  for (const Plot& p : plots) {
    const fs::path svg = scratch.path / (p.name + ".svg");
    std::ifstream in(svg);
    std::ostringstream text;
    text << in.rdbuf();
    std::ofstream out(svg, std::ios::trunc);
    out << compact_svg(text.str());
    if (!out) throw PlotError("cannot write " + svg.string());
  }
  // Only now replace the previous plots, each by an atomic rename.
  for (const Plot& p : plots)
    fs::rename(scratch.path / (p.name + ".svg"), out_dir / (p.name + ".svg"));
}

Series histogram(const std::vector<double>& values, int bins, double* bin_width) {
  Series s;
  s.style = Style::kBoxes;
  std::vector<double> v;
  for (double x : values)
    if (std::isfinite(x)) v.push_back(x);
  if (bin_width) *bin_width = 0.0;
  if (v.empty() || bins < 1) return s;
  const auto [lo_it, hi_it] = std::minmax_element(v.begin(), v.end());
  double lo = *lo_it, hi = *hi_it;
  if (hi - lo <= 0.0) {
    const double pad = lo == 0.0 ? 1.0 : 0.05 * std::abs(lo);
    lo -= pad;
    hi += pad;
  }
  const double w = (hi - lo) / bins;
  std::vector<double> counts(static_cast<std::size_t>(bins), 0.0);
  for (double x : v) {
    int b = static_cast<int>((x - lo) / w);
    b = std::clamp(b, 0, bins - 1);
    counts[static_cast<std::size_t>(b)] += 1.0;
  }
  for (int b = 0; b < bins; ++b) {
    s.x.push_back(lo + (b + 0.5) * w);
    s.y.push_back(counts[static_cast<std::size_t>(b)]);
  }
  if (bin_width) *bin_width = w;
  return s;
}

}  // namespace platalign::plots
