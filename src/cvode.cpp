#include "cvode.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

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
    : system_(system), n_(n) {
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

double Cvode::step(double t_toward) {
  double t = 0.0;
  check(CVode(mem_, t_toward, nv(y_), &t, CV_ONE_STEP), "CVode(CV_ONE_STEP)");
  return t;
}

double Cvode::advance(double t_out, double* y_out) {
  double t = 0.0;
  check(CVode(mem_, t_out, nv(y_), &t, CV_NORMAL), "CVode(CV_NORMAL)");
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
