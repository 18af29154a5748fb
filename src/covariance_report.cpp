#include "covariance_report.hpp"

#include <chrono>
#include <cmath>
#include <ctime>

#include "covariance_analysis.hpp"
#include "units.hpp"
#include "version.hpp"

namespace platalign {

using nlohmann::json;

namespace {

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

json build_covariance_report(const Case& c, const ReportContext& ctx, int threads) {
  return build_covariance_report(c, covariance_analysis(c, covariance_options_for(c, threads)),
                                 ctx);
}

json build_covariance_report(const Case& c, const CovarianceResult& r, const ReportContext& ctx) {
  const double arcsec = units::arcsec;
  json j;
  j["schema"] = kReportSchema;
  j["method"] = "covariance";
  j["tool"] = tool_json();
  j["generated_utc"] = utc_now();
  j["units"] = {{"angles", "arcsec"},
                {"drift", "deg/h"},
                {"accelerometer_bias", "ug"},
                {"time", "s"},
                {"nees", "dimensionless"}};
  j["case"] = {
      {"name", c.name}, {"file", ctx.case_file}, {"description", c.description}, {"echo", c.echo}};
  j["reference"] = to_string(c.reference);
  j["requirements"] = {{"claims_from", to_string(c.claims_from)},
                       {"accept_inconsistent_filter", c.requirements.accept_inconsistent_filter}};
  j["assumptions"] = c.assumptions;
  j["seed"] = c.monte_carlo.seed;
  // No run is made: the counts are zero and no run can fail.
  j["runs"] = {{"requested", 0},
               {"succeeded", 0},
               {"failed", 0},
               {"failed_fraction", 0.0},
               {"failed_run_allowance", c.monte_carlo.failed_run_allowance}};
  json verdicts = json::array();
  for (const ClaimResult& v : covariance_claims(c, r)) {
    json consistency = nullptr;
    if (v.consistency) {
      const FilterConsistency& f = *v.consistency;
      consistency = {{"at_s", f.at_s},
                     {"nees_mean", num(f.nees_mean)},
                     {"nees_runs", f.runs},
                     {"nees_dof", f.dof},
                     {"nees_band95", {f.band_lo, f.band_hi}},
                     {"consistent", f.consistent()},
                     {"accept_inconsistent_filter", v.accept_inconsistent},
                     {"expected_nees", true}};
    }
    verdicts.push_back(
        {{"id", v.claim.id},
         {"phase", v.claim.phase},
         {"quantity", v.claim.quantity},
         {"source", v.claim.source},
         {"bound_arcsec", v.claim.bound_rad / arcsec},
         {"by_time_s", v.claim.by_time_s},
         {"evaluated_at_s", v.evaluated_at_s},
         {"decisive_component", v.component},
         {"three_sigma_arcsec", num(v.three_sigma_rad / arcsec)},
         {"three_sigma_ci95_arcsec", {num(v.ci_lo_rad / arcsec), num(v.ci_hi_rad / arcsec)}},
         {"margin_arcsec", num(v.margin_rad / arcsec)},
         {"verdict", to_string(v.verdict)},
         {"statistical_verdict", to_string(v.statistical_verdict)},
         {"reason", v.reason},
         {"failed_runs", 0},
         {"failed_fraction", 0.0},
         {"failed_run_allowance", v.failures.allowance},
         {"consistency", consistency},
         {"time_to_bound_s", v.time_to_bound_s ? json(*v.time_to_bound_s) : json(nullptr)}});
  }
  j["verdicts"] = verdicts;
  j["covariance_analysis"] = covariance_analysis_json(c, &r, nullptr);
  j["covariance_analysis"].erase("wall_s");  // the machine's: in /performance
  j["performance"] = {{"wall_s", r.wall_s}, {"peak_rss_mb", ctx.peak_rss_mb}};
  return j;
}

}  // namespace platalign
