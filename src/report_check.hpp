#pragma once
/// \file report_check.hpp
/// `platalign check` re-judges, it does not trust: a report's counts and types are
/// validated and every stored verdict is recomputed from the statistics stored beside it
/// with verdict.hpp decide(), the very decision the run made. A report edited by hand (a
/// pass beside a 3 sigma above its bound, failed runs that no verdict counts, a negative
/// count, a null statistic judged) is bad input: exit 2, naming the JSON pointer and the
/// claim. Reports of every kind `check` reads (a Monte Carlo's, `run --method covariance`'s)
/// and of the older generations (before the failed-run allowance: the stored verdict is the
/// interval's; before the consistency rule: the allowance's) are judged by their own rule.
#include "io/json_reader.hpp"

namespace platalign {

/// Throws InputError "FILE: /pointer: what" for the first count, type or verdict out of
/// place (/runs, /failed_runs, /verdicts/i); returns when the report is what a run writes.
void verify_report(const JsonReader& rep);

}  // namespace platalign
