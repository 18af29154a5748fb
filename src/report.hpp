#pragma once
/// \file report.hpp
/// The machine-readable Monte Carlo report (schema: docs/report-schema.md,
/// "platalign-report/1"). Angles in arcsec, drift in deg/h, accelerometer bias in µg.
#include <string>

#include <nlohmann/json.hpp>

#include "io/files.hpp"  // write_file_atomic, peak_rss_mb: every report writer needs them
#include "io/report_schema.hpp"
#include "montecarlo.hpp"
#include "verdict.hpp"

namespace platalign {

/// Envelopes of alpha, beta, gamma over the phase's epochs, from the MC data.
struct PhaseEnvelopes {
  Envelope alpha, beta, gamma;
};
PhaseEnvelopes coarse_envelopes(const McData& d);
PhaseEnvelopes fine_envelopes(const McData& d);

/// All verdicts of the case's claims.
std::vector<ClaimResult> evaluate_claims(const Case& c, const McData& d);

struct ReportContext {
  std::string case_file;
  double peak_rss_mb = 0.0;
};

/// Build the report document.
nlohmann::json build_report(const Case& c, const McData& d, const McOptions& opt,
                            const ReportContext& ctx);

/// The paper's Table 2 (arcsec), for the side-by-side comparison.
nlohmann::json paper_table2();

}  // namespace platalign
