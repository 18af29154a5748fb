#pragma once
/// \file report.hpp
/// The machine-readable Monte Carlo report (schema: docs/report-schema.md,
/// "platalign-report/1"). Angles in arcsec, drift in deg/h, accelerometer bias in µg.
#include <nlohmann/json.hpp>
#include <string>

#include "claims.hpp"
#include "covariance_analysis.hpp"
#include "io/files.hpp"  // write_file_atomic, peak_rss_mb: every report writer needs them
#include "io/report_schema.hpp"
#include "montecarlo.hpp"

namespace platalign {

struct ReportContext {
  std::string case_file;
  double peak_rss_mb = 0.0;
  /// Run the linear covariance analysis beside the Monte Carlo (/covariance_analysis).
  /// Off where the report is only read for its Monte Carlo statistics (the points of a
  /// sweep, the Monte Carlos of a budget): the analysis would cost more than a small
  /// Monte Carlo and be thrown away. Off: {available: false, reason}.
  bool covariance_analysis = true;
};

/// The /tool block of every document platalign writes: name, version, semantic version and
/// the git revision of the build.
nlohmann::json tool_json();
/// The time now, ISO 8601 UTC to the second ("2026-12-15T02:16:04Z"): /generated_utc.
std::string utc_now();

/// Build the report document.
nlohmann::json build_report(const Case& c, const McData& d, const McOptions& opt,
                            const ReportContext& ctx);

/// The linear covariance analysis of the case in report form (docs/report-schema.md
/// "covariance_analysis"), of `given` or, if null, of an analysis made here;
/// `verdicts` are the Monte Carlo's /verdicts to compare with, or null (a covariance-only
/// report); an analysis made here runs on `threads` threads (0: all; the same numbers).
nlohmann::json covariance_analysis_json(const Case& c, const CovarianceResult* given,
                                        const nlohmann::json& verdicts, int threads = 1);

/// The paper's Table 2 (arcsec), for the side-by-side comparison in the report of a case
/// with "reference": "paper" (no other report has it): the data file
/// src/data/paper_table2.json, compiled in.
nlohmann::json paper_table2();

}  // namespace platalign
