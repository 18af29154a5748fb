#include "progress.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace platalign {

namespace {

constexpr double kTerminalInterval_s = 0.1;  ///< terminal: at most ten updates a second
constexpr double kLogInterval_s = 10.0;      ///< otherwise: a line at least this often

std::string printf_string(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

}  // namespace

Progress::Progress(int total, bool terminal, Sink sink, Clock::time_point start)
    : total_(std::max(total, 1)),
      terminal_(terminal),
      sink_(sink ? std::move(sink)
                 : Sink([](const std::string& s) { std::fputs(s.c_str(), stderr); })),
      start_(start),
      last_(start) {}

Progress::~Progress() {
  if (open_line_) sink_("\n");
}

std::string Progress::duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 10) return printf_string("%.2g s", s);
  if (s < 60) return printf_string("%.0f s", s);
  const long r = std::lround(s);
  char buf[64];
  if (r < 3600)
    std::snprintf(buf, sizeof buf, "%ld min %02ld s", r / 60, r % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld h %02ld min", r / 3600, (r % 3600) / 60);
  return buf;
}

std::string Progress::line(int done, int total, double elapsed_s) {
  const double rate = elapsed_s > 0 ? done / elapsed_s : 0.0;
  const std::string rate_text =
      rate <= 0 ? "?" : printf_string(rate >= 100 ? "%.0f" : "%.3g", rate);
  const std::string eta = rate > 0 ? duration((total - done) / rate) : "?";
  char buf[256];
  std::snprintf(buf, sizeof buf, "  %d/%d runs (%.0f %%) in %s, %s runs/s, ETA %s", done, total,
                100.0 * done / total, duration(elapsed_s).c_str(), rate_text.c_str(), eta.c_str());
  return buf;
}

void Progress::update(int done, Clock::time_point now) {
  const double since_last = std::chrono::duration<double>(now - last_).count();
  const bool last = done >= total_;
  const int decile = static_cast<int>(10LL * done / total_);
  if (terminal_) {
    if (!last && since_last < kTerminalInterval_s) return;
  } else if (!last && decile <= last_decile_ && since_last < kLogInterval_s) {
    return;
  }
  last_ = now;
  last_decile_ = decile;
  const std::string text = line(done, total_, std::chrono::duration<double>(now - start_).count());
  if (!terminal_) {
    sink_(text + "\n");
    return;
  }
  // Rewrite the line in place; blank what a longer earlier line left.
  std::string out = "\r" + text;
  if (text.size() < shown_width_) out.append(shown_width_ - text.size(), ' ');
  shown_width_ = text.size();
  open_line_ = !last;
  sink_(last ? out + "\n" : out);
}

}  // namespace platalign
