/// \file distributed_serial.cpp
/// distributed.hpp without MPI (PLATALIGN_MPI OFF): a job of one process.
#include <cstdlib>

#include "distributed.hpp"

namespace platalign::distributed {

namespace {
const Job g_job;
}  // namespace

bool built_with_mpi() { return false; }
Session::Session(int*, char***, bool) {}
Session::~Session() = default;
const Job& job() { return g_job; }

int agree(int status, int* rank0_status) {
  if (rank0_status) *rank0_status = status;
  return status;
}

void check_same(std::uint64_t, const std::string&) {}

void abort_job(int code) { std::exit(code); }

std::optional<McData> run_monte_carlo(const Case& c, const McOptions& opt) {
  return platalign::run_monte_carlo(c, opt);
}

std::optional<SweepResult> run_sweep(const Study& s, const SweepMethod& method, int threads) {
  SweepOptions opt;
  opt.threads = threads;
  return platalign::run_sweep(s, method, opt);
}

}  // namespace platalign::distributed
