#pragma once
/// \file covariance_report.hpp
/// The report of `platalign run --method covariance`: report.json from the linear
/// covariance analysis alone (no Monte Carlo), docs/report-schema.md "Covariance-method
/// reports". Its verdicts have the keys of the Monte Carlo report's, judged on the
/// analysis's 3-sigma envelopes (covariance_analysis.hpp covariance_claims).
#include <nlohmann/json.hpp>

#include "case.hpp"
#include "report.hpp"

namespace platalign {

struct CovarianceResult;

/// The analysis runs on `threads` threads (0: all cores; the same numbers at any count).
nlohmann::json build_covariance_report(const Case& c, const ReportContext& ctx, int threads = 1);
/// The same from an analysis already made (covariance_analysis(c, covariance_options_for(c))),
/// e.g. by the covariance sweep method (sweep.hpp), which also needs the result itself.
nlohmann::json build_covariance_report(const Case& c, const CovarianceResult& r,
                                       const ReportContext& ctx);

}  // namespace platalign
