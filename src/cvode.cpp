#include "cvode.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cstring>

namespace platalign {

CvodeStats& CvodeStats::operator+=(const CvodeStats& o) {
  steps += o.steps;
  rhs_evals += o.rhs_evals;
  error_test_failures += o.error_test_failures;
  nonlinear_conv_failures += o.nonlinear_conv_failures;
  solves += o.solves;
  return *this;
}

namespace {
N_Vector nv(void* p) { return static_cast<N_Vector>(p); }
}  // namespace

/// C callbacks with CVODE's exact signatures. An exception thrown by the system is not
/// allowed to unwind through CVODE's C frames: it is stored and reported as an
/// unrecoverable right-hand-side failure (CV_RHSFUNC_FAIL), whose message carries it.
struct CvodeCallbacks {
  static int rhs(realtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<Cvode*>(user);
    try {
      self->system_.rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
      return 0;
    } catch (const std::exception& e) {
      self->rhs_exception_ = e.what();
      return -1;
    }
  }
  static void error_handler(int code, const char* module, const char* function, char* msg,
                            void* user) {
    auto* self = static_cast<Cvode*>(user);
    self->last_message_ = std::string(module ? module : "CVODE") +
                          "::" + (function ? function : "?") + " (" + std::to_string(code) +
                          "): " + (msg ? msg : "");
  }
};

Cvode::Cvode(OdeSystem& system, int n, double rtol, double atol, long max_steps)
    : system_(system), n_(n), max_steps_(max_steps) {
  y_ = N_VNew_Serial(n_, context_);
  if (!y_) throw CvodeError("N_VNew_Serial failed");
  std::memset(N_VGetArrayPointer(nv(y_)), 0, sizeof(double) * n_);
  tmp_ = N_VClone(nv(y_));
  mem_ = CVodeCreate(CV_ADAMS, context_);
  if (!mem_) {
    N_VDestroy(nv(tmp_));
    N_VDestroy(nv(y_));
    throw CvodeError("CVodeCreate failed");
  }
  try {
    check(CVodeSetErrHandlerFn(mem_, &CvodeCallbacks::error_handler, this), "CVodeSetErrHandlerFn");
    check(CVodeInit(mem_, &CvodeCallbacks::rhs, 0.0, nv(y_)), "CVodeInit");
    check(CVodeSetUserData(mem_, this), "CVodeSetUserData");
    check(CVodeSStolerances(mem_, rtol, atol), "CVodeSStolerances");
    check(CVodeSetMaxNumSteps(mem_, max_steps), "CVodeSetMaxNumSteps");
    nls_ = SUNNonlinSol_FixedPoint(nv(y_), 0, context_);
    if (!nls_) throw CvodeError("SUNNonlinSol_FixedPoint failed");
    check(CVodeSetNonlinearSolver(mem_, static_cast<SUNNonlinearSolver>(nls_)),
          "CVodeSetNonlinearSolver");
  } catch (...) {
    CVodeFree(&mem_);
    if (nls_) SUNNonlinSolFree(static_cast<SUNNonlinearSolver>(nls_));
    N_VDestroy(nv(tmp_));
    N_VDestroy(nv(y_));
    throw;
  }
}

Cvode::~Cvode() {
  CVodeFree(&mem_);
  if (nls_) SUNNonlinSolFree(static_cast<SUNNonlinearSolver>(nls_));
  N_VDestroy(nv(tmp_));
  N_VDestroy(nv(y_));
}

void Cvode::check(int flag, const char* call) const {
  if (flag >= 0) return;
  std::string what = std::string(call) + " failed: ";
  char* name = CVodeGetReturnFlagName(flag);
  what += name ? name : "unknown flag";
  free(name);
  if (!last_message_.empty()) what += " — " + last_message_;
  if (!rhs_exception_.empty()) what += " (right-hand side threw: " + rhs_exception_ + ")";
  throw CvodeError(what);
}

void Cvode::reset(double t0, const double* y0) {
  if (solves_ > 0) accumulated_ += current();
  std::memcpy(N_VGetArrayPointer(nv(y_)), y0, sizeof(double) * n_);
  check(CVodeReInit(mem_, t0, nv(y_)), "CVodeReInit");
  ++solves_;
}

void Cvode::set_stop_time(double t_stop) {
  check(CVodeSetStopTime(mem_, t_stop), "CVodeSetStopTime");
}

void Cvode::set_step_budget(long total_steps) { step_budget_ = total_steps; }

long Cvode::steps_taken() const {
  long steps = 0;
  check(CVodeGetNumSteps(mem_, &steps), "CVodeGetNumSteps");
  return accumulated_.steps + steps;
}

void Cvode::budget_exhausted(const std::string& detail) const {
  double t = 0.0;
  CVodeGetCurrentTime(mem_, &t);
  throw CvodeError("step budget exhausted: " + std::to_string(step_budget_) +
                   " CVODE steps in all, reached at t = " + std::to_string(t) + " s" + detail);
}

double Cvode::step(double t_toward) {
  if (step_budget_ >= 0 && steps_taken() >= step_budget_) budget_exhausted("");
  double t = 0.0;
  check(CVode(mem_, t_toward, nv(y_), &t, CV_ONE_STEP), "CVode(CV_ONE_STEP)");
  return t;
}

double Cvode::advance(double t_out, double* y_out) {
  // A call may take max_steps steps, and no more than the budget has left.
  long limit = max_steps_;
  if (step_budget_ >= 0) {
    long left = step_budget_ - steps_taken();
    if (left <= 0) {
      // Spent: only an output the last step already passed (interpolated, no step) is
      // still allowed.
      double t_n = 0.0;
      check(CVodeGetCurrentTime(mem_, &t_n), "CVodeGetCurrentTime");
      if (t_n < t_out) budget_exhausted("");
      left = 1;
    }
    limit = std::min(limit, left);
    check(CVodeSetMaxNumSteps(mem_, limit), "CVodeSetMaxNumSteps");
  }
  double t = 0.0;
  const int flag = CVode(mem_, t_out, nv(y_), &t, CV_NORMAL);
  if (flag == CV_TOO_MUCH_WORK && limit < max_steps_)
    budget_exhausted(" (CVODE stopped at CV_TOO_MUCH_WORK)");
  check(flag, "CVode(CV_NORMAL)");
  std::memcpy(y_out, N_VGetArrayPointer(nv(y_)), sizeof(double) * n_);
  return t;
}

void Cvode::dense(double t, double* y_out) {
  check(CVodeGetDky(mem_, t, 0, nv(tmp_)), "CVodeGetDky");
  std::memcpy(y_out, N_VGetArrayPointer(nv(tmp_)), sizeof(double) * n_);
}

CvodeStats Cvode::stats() const {
  CvodeStats s = accumulated_;
  s += current();
  s.solves = solves_;
  return s;
}

CvodeStats Cvode::current() const {
  CvodeStats s;
  check(CVodeGetNumSteps(mem_, &s.steps), "CVodeGetNumSteps");
  check(CVodeGetNumRhsEvals(mem_, &s.rhs_evals), "CVodeGetNumRhsEvals");
  check(CVodeGetNumErrTestFails(mem_, &s.error_test_failures), "CVodeGetNumErrTestFails");
  check(CVodeGetNumNonlinSolvConvFails(mem_, &s.nonlinear_conv_failures),
        "CVodeGetNumNonlinSolvConvFails");
  return s;
}

}  // namespace platalign
