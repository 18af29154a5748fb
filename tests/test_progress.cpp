#define BOOST_TEST_MODULE progress
// Unit tests of src/progress.hpp: the progress line's counts, rate and ETA, and how often
// it is printed on a terminal and in a log (a fake clock: no sleeping).
#include <boost/test/unit_test.hpp>
#include <chrono>
#include <string>
#include <vector>

#include "progress.hpp"

using platalign::Progress;
using namespace std::chrono_literals;

namespace {

struct Capture {
  std::vector<std::string> writes;
  Progress::Sink sink() {
    return [this](const std::string& s) { writes.push_back(s); };
  }
};

const Progress::Clock::time_point t0{};

/// "\r" + s (appended: GCC 12 warns falsely on `"\r" + s`, -Wrestrict).
std::string cr(const std::string& s) {
  std::string r = "\r";
  r += s;
  return r;
}

}  // namespace

// rate = done / elapsed, ETA = (total - done) / rate, both from the numbers given.
BOOST_AUTO_TEST_CASE(line_states_counts_rate_and_eta) {
  BOOST_TEST(Progress::line(500, 1000, 2.0) ==
             "  500/1000 runs (50 %) in 2 s, 250 runs/s, ETA 2 s");
  BOOST_TEST(Progress::line(30, 1200, 4.0) ==
             "  30/1200 runs (2 %) in 4 s, 7.5 runs/s, ETA 2 min 36 s");  // 1170 / 7.5 = 156 s
  BOOST_TEST(Progress::line(1, 100000, 1.0) ==
             "  1/100000 runs (0 %) in 1 s, 1 runs/s, ETA 27 h 46 min");  // 99999 s
  BOOST_TEST(Progress::line(8, 8, 0.25) == "  8/8 runs (100 %) in 0.25 s, 32 runs/s, ETA 0 s");
  BOOST_TEST(Progress::line(3, 8, 0.0) == "  3/8 runs (38 %) in 0 s, ? runs/s, ETA ?");
}

BOOST_AUTO_TEST_CASE(durations_for_people) {
  BOOST_TEST(Progress::duration(0.0123) == "0.012 s");
  BOOST_TEST(Progress::duration(9.4) == "9.4 s");
  BOOST_TEST(Progress::duration(42.4) == "42 s");
  BOOST_TEST(Progress::duration(185.0) == "3 min 05 s");
  BOOST_TEST(Progress::duration(7620.0) == "2 h 07 min");
  BOOST_TEST(Progress::duration(-1.0) == "?");
}

// Not a terminal: a whole line at every further 10 % and the last, nothing in between
// (1000 runs in 1 s: 10 lines, not 1000).
BOOST_AUTO_TEST_CASE(a_log_gets_a_line_per_ten_percent) {
  Capture c;
  {
    Progress p(1000, false, c.sink(), t0);
    for (int n = 1; n <= 1000; ++n) p.update(n, t0 + n * 1ms);
  }
  BOOST_TEST(c.writes.size() == 10u);
  BOOST_TEST(c.writes.front() == Progress::line(100, 1000, 0.1) + "\n");
  BOOST_TEST(c.writes.back() == Progress::line(1000, 1000, 1.0) + "\n");
  for (const auto& w : c.writes) BOOST_TEST(w.find('\r') == std::string::npos);
}

// ... and at least one line every 10 s while a slow batch crawls inside one 10 %.
BOOST_AUTO_TEST_CASE(a_slow_batch_still_reports_every_ten_seconds) {
  Capture c;
  Progress p(1000, false, c.sink(), t0);
  for (int n = 1; n <= 50; ++n) p.update(n, t0 + n * 1s);  // 1 run/s: 5 % in 50 s
  BOOST_TEST(c.writes.size() == 5u);                       // at 10, 20, 30, 40, 50 s
  BOOST_TEST(c.writes[0] == Progress::line(10, 1000, 10.0) + "\n");
  BOOST_TEST(c.writes[4] == Progress::line(50, 1000, 50.0) + "\n");
}

// A terminal: one line rewritten in place, at most every 0.1 s, the last one always,
// then a newline; a shorter line blanks what the longer one left.
BOOST_AUTO_TEST_CASE(a_terminal_gets_one_updating_line) {
  Capture c;
  Progress p(10, true, c.sink(), t0);
  p.update(1, t0 + 50ms);      // too soon
  p.update(2, t0 + 100ms);     // shown
  p.update(3, t0 + 150ms);     // too soon after the last
  p.update(9, t0 + 10s);       // shown (a line of another length)
  p.update(10, t0 + 10010ms);  // the last: always, with its newline
  BOOST_REQUIRE(c.writes.size() == 3u);
  const std::string l2 = Progress::line(2, 10, 0.1), l9 = Progress::line(9, 10, 10.0);
  BOOST_TEST(c.writes[0] == cr(l2));
  BOOST_TEST(c.writes[1].rfind(cr(l9), 0) == 0);
  BOOST_TEST(c.writes[1].size() == 1 + std::max(l2.size(), l9.size()));
  BOOST_TEST(c.writes[2].back() == '\n');
  BOOST_TEST(c.writes[2].rfind(cr(Progress::line(10, 10, 10.01)), 0) == 0);
}

// Interrupted mid-batch: the open terminal line is ended, so the next message starts on
// its own line.
BOOST_AUTO_TEST_CASE(an_unfinished_terminal_line_is_ended) {
  Capture c;
  {
    Progress p(10, true, c.sink(), t0);
    p.update(5, t0 + 1s);
  }
  BOOST_REQUIRE(c.writes.size() == 2u);
  BOOST_TEST(c.writes[1] == "\n");
  Capture log;
  {
    Progress p(10, false, log.sink(), t0);
    p.update(5, t0 + 1s);
  }
  BOOST_TEST(log.writes.size() == 1u);  // whole lines: nothing to end
}
