#pragma once
/// \file cvode.hpp
/// RAII wrapper of SUNDIALS CVODE (6.4) for small non-stiff systems: Adams-Moulton with
/// fixed-point iteration. Every return code is checked and turned into CvodeError
/// carrying CVODE's flag name and its own message.
#include <memory>
#include <stdexcept>
#include <string>
#include <sundials/sundials_context.hpp>
#include <vector>

namespace platalign {

class CvodeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Integrator statistics, summed over every solve a truth run makes.
struct CvodeStats {
  long steps = 0;
  long rhs_evals = 0;
  long error_test_failures = 0;
  long nonlinear_conv_failures = 0;
  long solves = 0;  ///< number of (re)initialisations
  CvodeStats& operator+=(const CvodeStats& o);
};

/// Right-hand side y' = f(t, y) on plain arrays of the system size.
class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  virtual void rhs(double t, const double* y, double* ydot) = 0;
};

class Cvode {
 public:
  Cvode(OdeSystem& system, int n, double rtol, double atol, long max_steps);
  ~Cvode();
  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;

  /// Start (or restart after a discontinuity) at t0 with state y0.
  void reset(double t0, const double* y0);
  /// Set a time the integrator must not step past.
  void set_stop_time(double t_stop);
  /// One internal step towards t_stop (CV_ONE_STEP); returns the new internal time.
  double step(double t_toward);
  /// Integrate (interpolating) to t_out and write y(t_out); returns t reached.
  double advance(double t_out, double* y_out);
  /// Dense output y(t) for t in the last step (CVodeGetDky, order of the method).
  void dense(double t, double* y_out);
  /// Statistics of every solve since construction (summed over resets).
  CvodeStats stats() const;
  /// Bound the steps of every solve together (since construction) to `total_steps`:
  /// step() and advance() throw CvodeError "step budget exhausted" rather than exceed
  /// it. Each call stays bounded by max_steps as well. Default: no total bound.
  void set_step_budget(long total_steps);

 private:
  void check(int flag, const char* call) const;
  friend struct CvodeCallbacks;  // the C callbacks (cvode.cpp)

  OdeSystem& system_;
  int n_;
  sundials::Context context_;
  void* y_ = nullptr;    // N_Vector
  void* tmp_ = nullptr;  // N_Vector for dense output
  void* nls_ = nullptr;  // SUNNonlinearSolver
  void* mem_ = nullptr;  // CVODE memory
  mutable std::string last_message_;
  std::string rhs_exception_;  // what an exception in OdeSystem::rhs said
  long solves_ = 0;
  long max_steps_ = 0;
  long step_budget_ = -1;  // < 0: none
  long steps_taken() const;
  [[noreturn]] void budget_exhausted(const std::string& detail) const;
  CvodeStats accumulated_;  // statistics of the solves before the last reset
  CvodeStats current() const;
};

}  // namespace platalign
