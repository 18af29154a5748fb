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
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <sstream>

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

void write_series_data(const Series& s, bool log_y, bool log_x, const fs::path& file) {
  std::ofstream out(file);
  if (!out) throw PlotError("cannot write " + file.string());
  out << std::setprecision(9);
  const auto value = [&](double v) -> std::string {
    if (!plottable(v, log_y)) return "NaN";
    std::ostringstream t;
    t << std::setprecision(9) << v;
    return t.str();
  };
  for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
    if (!plottable(s.x[i], log_x)) continue;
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
      c << "with filledcurves fs transparent solid 0.18 noborder" << lc;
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
  g << "set terminal svg size " << p.width_px << ',' << p.height_px
    << " font 'sans,11' noenhanced background rgb 'white'\n";
  g << "set output " << quoted((dir / (p.name + ".svg")).string()) << "\n";
  g << "set title " << quoted(p.title) << "\n";
  g << "set xlabel " << quoted(p.x_label) << "\n";
  g << "set ylabel " << quoted(p.y_label) << "\n";
  g << "set grid xtics ytics mytics lc rgb '#dddddd'\n";
  g << "set key " << p.key_position << " font ',9' samplen 2\n";
  g << "set border 3\nset xtics nomirror\nset ytics nomirror\n";
  std::vector<std::string> clauses;
  for (std::size_t k = 0; k < p.series.size(); ++k) {
    const Series& s = p.series[k];
    if (!has_points(s, p.log_y, p.log_x)) continue;
    const fs::path data = dir / ("plot" + std::to_string(index) + "_" + std::to_string(k) + ".dat");
    write_series_data(s, p.log_y, p.log_x, data);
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
  if (std::isfinite(p.y_min) && std::isfinite(p.y_max) && p.y_max > p.y_min)
    g << "set yrange [" << p.y_min << ":" << p.y_max << "]\n";
  else if (boxes)
    g << "set yrange [0:*]\nset offsets 0, 0, graph 0.04, 0\n";
  else
    g << "set offsets 0, 0, graph 0.04, graph 0.04\n";
  if (std::isfinite(p.x_min) && std::isfinite(p.x_max) && p.x_max > p.x_min)
    g << "set xrange [" << p.x_min << ":" << p.x_max << "]\n";
  if (!p.x_tics.empty()) g << "set grid noxtics\n";
  if (p.log_y) g << "set logscale y\nset format y '%g'\n";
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
