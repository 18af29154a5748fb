/// \file sweep_covariance.cpp
/// The linear covariance sweep method (sweep.hpp covariance_method()): every point is
/// covariance_analysis(c, covariance_options_for(c)) of the point's case, made into a
/// report-shaped document (the `run --method covariance` report plus the /phases and
/// /envelopes/fine a Monte Carlo report has) and summarised by the same point_summary(),
/// so the study pages, study.csv and the time-to-bound and verdict maps read it unchanged.
#include <cmath>
#include <stdexcept>

#include "covariance_analysis.hpp"
#include "covariance_report.hpp"
#include "io/publish.hpp"
#include "stats.hpp"
#include "sweep.hpp"
#include "units.hpp"

namespace platalign {

using nlohmann::json;

namespace {

const char* const kAngles[3] = {"alpha", "beta", "gamma"};

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

/// A covariance 3-sigma as a report's Summary: no sample, so no mean (the analysis gives
/// the covariance about the mean, not the mean) and n = 0; the interval is the attitude
/// sample's (covariance_envelopes).
json summary_json(const Summary& s) {
  const double u = units::arcsec;
  return {{"n", 0},
          {"mean", nullptr},
          {"std", num(s.std / u)},
          {"three_sigma", num(s.three_sigma / u)},
          {"three_sigma_ci95", {num(s.three_sigma_ci_lo / u), num(s.three_sigma_ci_hi / u)}}};
}

/// /phases of a Monte Carlo report from the analysis: the coarse solution handed on at the
/// window end, the fine result at the last fine epoch, the expected NEES against the band
/// of a Monte Carlo of the case's run count (as covariance_claims judges it).
json phases_json(const Case& c, const CovarianceResult& r) {
  const CovarianceEnvelopes ce = coarse_covariance_envelopes(r);
  const CovarianceEnvelopes fe = covariance_envelopes(r.fine);
  const Envelope* cenv[3] = {&ce.alpha, &ce.beta, &ce.gamma};
  const Envelope* fenv[3] = {&fe.alpha, &fe.beta, &fe.gamma};
  if (fe.beta.stats.empty()) throw std::runtime_error("covariance analysis: no fine epoch");
  json coarse = {{"t_s", r.coarse_end_s}};
  json fine = {{"t_s", r.fine.t_s.back()}};
  for (int a = 0; a < 3; ++a) {
    const std::string k = std::string(kAngles[a]) + "_arcsec";
    coarse[k] = summary_json(cenv[a]->stats.back());
    fine[k] = summary_json(fenv[a]->stats.back());
  }
  double lo = 0, hi = 0;
  const double nees = r.fine.expected_nees.empty() ? NAN : r.fine.expected_nees.back();
  chi2_mean_band95(kStates, std::max(1, c.monte_carlo.runs), &lo, &hi);
  fine["nees"] = {{"mean", num(nees)},
                  {"dof", kStates},
                  {"band95", {lo, hi}},
                  {"consistent", nees >= lo && nees <= hi},
                  {"expected_nees", true}};
  return {{"coarse", coarse}, {"fine", fine}};
}

/// /envelopes/fine of a Monte Carlo report: the fine 3-sigma of alpha, beta, gamma over time.
json fine_envelopes_json(const CovarianceResult& r) {
  const CovarianceEnvelopes fe = covariance_envelopes(r.fine);
  const Envelope* env[3] = {&fe.alpha, &fe.beta, &fe.gamma};
  json out = {{"t_s", r.fine.t_s}};
  for (int a = 0; a < 3; ++a) {
    json s = json::array();
    for (const Summary& x : env[a]->stats) s.push_back(num(x.three_sigma / units::arcsec));
    out[std::string(kAngles[a]) + "_arcsec"] = {{"three_sigma", s}};
  }
  return out;
}

}  // namespace

SweepMethod covariance_method() {
  SweepMethod m;
  m.id = "covariance";
  m.title =
      "linear covariance analysis (every point the linearised closed loop on its nominal "
      "trajectories, no Monte Carlo; docs/algorithm.md \u00a79)";
  m.evaluate = [](const Case& c, const PointRequest& req) {
    throw_if_interrupted();
    CovarianceResult r;
    try {
      r = covariance_analysis(c, covariance_options_for(c));
    } catch (const Interrupted&) {
      throw;
    } catch (const std::exception& e) {  // degenerate geometry, period-mean samples...
      throw std::runtime_error(req.origin + ": " + e.what());
    }
    ReportContext ctx;
    ctx.case_file = req.origin;
    json report = build_covariance_report(c, r, ctx);
    report["phases"] = phases_json(c, r);
    report["envelopes"]["fine"] = fine_envelopes_json(r);
    json summary = point_summary(report);
    summary["attitude_samples"] = r.attitude_nodes;
    return summary;
  };
  return m;
}

}  // namespace platalign
