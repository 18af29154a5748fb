#pragma once
/// \file report.hpp
/// The machine-readable Monte Carlo report (schema: docs/report-schema.md,
/// "platalign-report/1"). Angles in arcsec, drift in deg/h, accelerometer bias in µg.
#include <string>

#include <nlohmann/json.hpp>

#include "claims.hpp"
#include "montecarlo.hpp"

namespace platalign {

inline constexpr const char* kReportSchema = "platalign-report/1";

struct ReportContext {
  std::string case_file;
  double peak_rss_mb = 0.0;
};

/// Build the report document.
nlohmann::json build_report(const Case& c, const McData& d, const McOptions& opt,
                            const ReportContext& ctx);

/// Write text to path atomically: a temporary file in the same directory, flushed,
/// then renamed over the target (an interrupted run leaves no half file).
void write_file_atomic(const std::string& path, const std::string& text);

/// Peak resident set size of this process (MB), from /proc/self/status (VmHWM).
double peak_rss_mb();

/// The paper's Table 2 (arcsec), for the side-by-side comparison: the data file
/// src/data/paper_table2.json, compiled in.
nlohmann::json paper_table2();

}  // namespace platalign
