// Unit tests of src/cvode.hpp: the CVODE wrapper on ODEs with closed-form solutions.
#define BOOST_TEST_MODULE cvode
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <string>

#include "cvode.hpp"

using namespace platalign;

namespace {

struct Decay : OdeSystem {
  long calls = 0;
  void rhs(double, const double* y, double* ydot) override {
    ++calls;
    ydot[0] = -y[0];
  }
};

struct Oscillator : OdeSystem {  // y' = [0 1; -1 0] y: y = [cos t, -sin t] for y0 = [1, 0]
  void rhs(double, const double* y, double* ydot) override {
    ydot[0] = y[1];
    ydot[1] = -y[0];
  }
};

struct TimeDependent : OdeSystem {  // y' = cos t: y = sin t
  void rhs(double t, const double*, double* ydot) override { ydot[0] = std::cos(t); }
};

bool contains(const std::string& s, const std::string& f) { return s.find(f) != std::string::npos; }

}  // namespace

BOOST_AUTO_TEST_CASE(exponential_decay) {
  Decay sys;
  Cvode cv(sys, 1, 1e-12, 1e-14, 100000);
  const double y0[1] = {1.0};
  cv.reset(0.0, y0);
  double y[1];
  const double t = cv.advance(1.0, y);
  BOOST_TEST(t == 1.0);
  // rtol 1e-12 per step; Adams global error stays within ~100 local tolerances here.
  BOOST_TEST(std::abs(y[0] - std::exp(-1.0)) <= 1e-10);
  BOOST_TEST_MESSAGE("y'=-y: |y(1) - e^-1| = " << std::abs(y[0] - std::exp(-1.0)));
  // Continuing to t = 5 from the same solve.
  cv.advance(5.0, y);
  BOOST_TEST(std::abs(y[0] - std::exp(-5.0)) <= 1e-10 * std::exp(-5.0) * 10 + 1e-13);
  const CvodeStats s = cv.stats();
  BOOST_TEST(s.steps > 0);
  BOOST_TEST(s.rhs_evals > 0);
  BOOST_TEST(s.rhs_evals == sys.calls);  // the wrapper reports CVODE's own count of our calls
  BOOST_TEST(s.solves == 1);
}

BOOST_AUTO_TEST_CASE(harmonic_oscillator) {
  Oscillator sys;
  Cvode cv(sys, 2, 1e-12, 1e-14, 100000);
  const double y0[2] = {1.0, 0.0};
  cv.reset(0.0, y0);
  double worst = 0.0;
  for (double t = 0.5; t <= 10.0 + 1e-12; t += 0.5) {
    double y[2];
    cv.advance(t, y);
    worst = std::max({worst, std::abs(y[0] - std::cos(t)), std::abs(y[1] + std::sin(t))});
  }
  // Over 1.6 periods the global error grows roughly linearly from ~1e-12 per unit time.
  BOOST_TEST(worst <= 1e-9);
  BOOST_TEST_MESSAGE("oscillator worst error over [0,10]: " << worst);
}

BOOST_AUTO_TEST_CASE(reset_restarts_and_accumulates_stats) {
  TimeDependent sys;
  Cvode cv(sys, 1, 1e-12, 1e-14, 100000);
  double y[1] = {0.0};
  cv.reset(0.0, y);
  cv.advance(1.0, y);
  const long steps1 = cv.stats().steps;
  // Restart at t = 1 from the exact value; integrate to 2.
  const double y1[1] = {std::sin(1.0)};
  cv.reset(1.0, y1);
  cv.advance(2.0, y);
  BOOST_TEST(std::abs(y[0] - std::sin(2.0)) <= 1e-10);
  const CvodeStats s = cv.stats();
  BOOST_TEST(s.solves == 2);
  BOOST_TEST(s.steps > steps1);  // summed over both solves
  // Stop time and one-step mode with dense output inside the last step.
  const double zero[1] = {0.0};
  cv.reset(0.0, zero);
  cv.set_stop_time(0.75);
  double t = 0.0, tprev = 0.0;
  int n = 0;
  while (t < 0.75) {
    tprev = t;
    t = cv.step(0.75);
    BOOST_TEST(t <= 0.75);  // never past the stop time
    ++n;
  }
  BOOST_TEST(t == 0.75);
  BOOST_TEST(n > 1);
  double yd[1];
  const double tm = 0.5 * (tprev + t);
  cv.dense(tm, yd);
  // Interpolant of order q over the last step: error of the order of the tolerance.
  BOOST_TEST(std::abs(yd[0] - std::sin(tm)) <= 1e-9);
  cv.dense(t, yd);
  BOOST_TEST(std::abs(yd[0] - std::sin(0.75)) <= 1e-10);
}

BOOST_AUTO_TEST_CASE(errors_carry_the_cvode_flag_name) {
  Oscillator sys;
  {
    Cvode cv(sys, 2, 1e-12, 1e-14, 5);  // 5 steps cannot reach t = 1000
    const double y0[2] = {1.0, 0.0};
    cv.reset(0.0, y0);
    double y[2];
    try {
      cv.advance(1000.0, y);
      BOOST_ERROR("max_steps 5 over 1000 s did not fail");
    } catch (const CvodeError& e) {
      BOOST_TEST_MESSAGE("CvodeError: " << e.what());
      BOOST_TEST(contains(e.what(), "CV_TOO_MUCH_WORK"), e.what());
      BOOST_TEST(contains(e.what(), "CVode"), e.what());
    }
  }
  // Negative tolerance: rejected at construction with CV_ILL_INPUT.
  try {
    Cvode cv(sys, 2, -1.0, 1e-14, 100);
    BOOST_ERROR("negative rtol accepted");
  } catch (const CvodeError& e) {
    BOOST_TEST(contains(e.what(), "CV_ILL_INPUT"), e.what());
  }
  // Dense output outside the last step: CV_BAD_T.
  {
    Cvode cv(sys, 2, 1e-8, 1e-10, 1000);
    const double y0[2] = {1.0, 0.0};
    cv.reset(0.0, y0);
    double y[2];
    cv.advance(1.0, y);
    try {
      cv.dense(50.0, y);
      BOOST_ERROR("dense output far outside the step accepted");
    } catch (const CvodeError& e) {
      BOOST_TEST(contains(e.what(), "CV_BAD_T"), e.what());
    }
  }
}
