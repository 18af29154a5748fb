#define BOOST_TEST_MODULE timeline
// Unit tests of src/timeline.hpp: the time grids every module shares.
#include <boost/test/unit_test.hpp>

#include "case.hpp"
#include "timeline.hpp"

using namespace platalign;

BOOST_AUTO_TEST_CASE(grids_of_the_baseline_timing) {
  TimingSpec t;  // 0.1 s torque, 1 s filter, 10 s coarse, 480 s in all
  const Timeline tl = Timeline::of(t, 0.5);
  BOOST_TEST(tl.periods == 4800);
  BOOST_TEST(tl.coarse_periods == 100);
  BOOST_TEST(tl.periods_per_filter == 10);
  BOOST_TEST(tl.fine_epochs == 470);
  BOOST_TEST(tl.history_step == 5);
  BOOST_TEST(tl.coarse_end_s() == 10.0);
  BOOST_TEST(tl.fine_epoch_period(1) == 110);
  BOOST_TEST(tl.fine_epoch_period(470) == 4800);
  BOOST_TEST(tl.fine_epoch_time(470) == 480.0, boost::test_tools::tolerance(1e-12));
  const auto ft = tl.fine_epoch_times();
  BOOST_TEST(ft.size() == 470u);
  BOOST_TEST(ft.front() == 11.0, boost::test_tools::tolerance(1e-12));
  const auto hk = tl.coarse_history_periods();
  BOOST_TEST(hk.size() == 20u);
  BOOST_TEST(hk.front() == 5);
  BOOST_TEST(hk.back() == 100);
  BOOST_TEST(tl.coarse_history_times().back() == 10.0, boost::test_tools::tolerance(1e-12));
}

// A history step that does not divide the window stops at the last step inside it.
BOOST_AUTO_TEST_CASE(history_inside_the_window) {
  TimingSpec t;
  t.coarse_duration_s = 10.0;
  const Timeline tl = Timeline::of(t, 3.0);
  const auto hk = tl.coarse_history_periods();
  BOOST_TEST(hk.size() == 3u);  // 3, 6, 9 s
  BOOST_TEST(hk.back() == 90);
}
