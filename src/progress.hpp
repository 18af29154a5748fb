#pragma once
/// \file progress.hpp
/// Progress of a batch of runs (the Monte Carlo of `platalign run`) on stderr: runs done
/// of the total, elapsed time, rate (runs/s) and the estimated time left (ETA).
///  * on a terminal: one line rewritten in place (`\r`), at most every 0.1 s, ended by a
///    newline when the batch completes (or the Progress is destroyed, e.g. interrupted);
///  * otherwise (a log file, a pipe): whole lines, one at every further 10 % of the runs
///    and at least every 10 s, and the last one: a long batch gives a few dozen lines,
///    never one per run.
#include <chrono>
#include <functional>
#include <string>

namespace platalign {

class Progress {
 public:
  using Clock = std::chrono::steady_clock;
  /// Receives the text to print: a whole line with its `\n`, or on a terminal `\r` and
  /// the updated line.
  using Sink = std::function<void(const std::string&)>;

  /// A batch of `total` runs started at `start`. `terminal`: stderr is a terminal.
  /// `sink` defaults to stderr.
  Progress(int total, bool terminal, Sink sink = {}, Clock::time_point start = Clock::now());
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// `done` runs have finished (monotonic, 1 ... total). The caller serializes the calls.
  void update(int done) { update(done, Clock::now()); }
  void update(int done, Clock::time_point now);

  /// The text of one progress line (no `\r`/`\n`), e.g.
  /// `  500/1000 runs (50 %) in 0.61 s, 820 runs/s, ETA 0.61 s`.
  static std::string line(int done, int total, double elapsed_s);
  /// A duration for people: `0.61 s`, `42 s`, `3 min 05 s`, `2 h 07 min`.
  static std::string duration(double s);

 private:
  int total_;
  bool terminal_;
  Sink sink_;
  Clock::time_point start_;
  Clock::time_point last_;       ///< when the last line was printed
  int last_decile_ = 0;          ///< the 10 % mark of the last line (not on a terminal)
  std::size_t shown_width_ = 0;  ///< length of the line on the terminal, to blank it
  bool open_line_ = false;       ///< a terminal line without its newline yet
};

}  // namespace platalign
