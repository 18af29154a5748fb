#define BOOST_TEST_MODULE acceptance
// Acceptance suite (ctest label `acceptance`): the paper baseline, 1000 runs, as
// `platalign run cases/paper_baseline.json` computes it. Asserts every verdict the harness
// reaches on the paper's claims, and — where a claim does not hold with the paper's own
// parameters — the measured finding that explains it, against its analytic prediction.
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <fstream>
#include <functional>

#include "report.hpp"
#include "units.hpp"

using namespace platalign;
using nlohmann::json;
namespace u = units;

namespace {

struct Baseline {
  Case c;
  McOptions opt;
  McData data;
  json report;
  Baseline() : c(load_case(PLATALIGN_SOURCE_DIR "/cases/paper_baseline.json")) {
    opt.runs = c.monte_carlo.runs;
    opt.seed = c.monte_carlo.seed;
    opt.threads = 2;
    data = run_monte_carlo(c, opt);
    report = build_report(c, data, opt, {"cases/paper_baseline.json", 0.0});
  }
};

const Baseline& baseline() {
  static const Baseline b;
  return b;
}

const json& verdict(const std::string& id) {
  for (const auto& v : baseline().report["verdicts"])
    if (v["id"] == id) return v;
  throw std::runtime_error("no verdict " + id);
}

double at(const json& j, const char* pointer) {
  return j.at(json::json_pointer(pointer)).get<double>();
}

/// Is x inside the 95 % interval of a Summary (arcsec)?
bool inside_ci(double x, const json& summary) {
  return summary["three_sigma_ci95"][0].get<double>() <= x &&
         x <= summary["three_sigma_ci95"][1].get<double>();
}

}  // namespace

BOOST_AUTO_TEST_CASE(all_runs_succeed) {
  BOOST_TEST(baseline().report["runs"]["requested"].get<int>() == 1000);
  BOOST_TEST(baseline().report["runs"]["failed"].get<int>() == 0);
}

// Coarse level < 10" (§4.2). FAILS with the paper's own method and parameters:
//  (1) Table 1's bias (3 sigma 50 ug) floors any gravity-based level at
//      3 sigma_nabla / g = 10.3" (README, Findings); TRIAD and the optimal solver sit on
//      that floor, the paper's Table 2 (3.94", 4.20") lies below it;
//  (2) the paper's Eq 15 made a rotation (nearest rotation of N M^-1) leaks the vertical
//      noise of the second sample into the level about N: alpha 3 sigma ~ 68".
BOOST_AUTO_TEST_CASE(coarse_level_claim_fails_and_why) {
  const json& r = baseline().report;
  const json& v = verdict("coarse_level");
  BOOST_TEST(v["verdict"] == "fail");
  BOOST_TEST(v["decisive_component"] == "alpha");
  const double floor = at(r, "/predictions/coarse_level_three_sigma_bias_floor_arcsec");
  BOOST_TEST(floor > 10.0);  // the floor itself is above the bound
  const json& cmp = r["coarse_solver_comparison"];
  for (const char* s : {"triad", "optimal"}) {
    for (const char* a : {"alpha_arcsec", "gamma_arcsec"}) {
      BOOST_TEST_MESSAGE(s << " " << a << " 3sigma " << cmp[s][a]["three_sigma"] << " floor "
                           << floor);
      BOOST_TEST(inside_ci(floor, cmp[s][a]),
                 s << " " << a << ": the bias floor is outside its 95 % interval");
      // Table 2's coarse level 3 sigma is below what its own bias allows.
      BOOST_TEST(cmp[s][a]["three_sigma_ci95"][0].get<double>() >
                 at(r, "/paper_table2/coarse/gamma/three_sigma"));
    }
  }
  // The paper solver's level about N is noise-driven and several times the floor.
  BOOST_TEST(cmp["paper"]["alpha_arcsec"]["three_sigma"].get<double>() > 5.0 * floor);
  BOOST_TEST(inside_ci(floor, cmp["paper"]["gamma_arcsec"]));  // about E it keeps the floor
}

// Coarse azimuth < 200" (§4.2). FAILS narrowly with the paper's two-epoch solver: the
// drift limit 3 sigma_eps / (Omega cos L) = 155.6" adds in quadrature to the two-sample
// noise term 3 sqrt(2) sigma_a / (g Omega cos L dt) = 137.8" (dt = 9.9 s): 207.8".
// The optimal solver (all 100 samples) removes most of the noise term and meets it.
// 207.8" is 4 % above the bound, and 1000 runs' 95 % interval on the 3 sigma is about
// +-4.5 %: at 1000 runs the verdict is "fail" or "indeterminate" depending on the seed
// (README Finding 3). So the 1000-run baseline must not pass and its estimate must lie
// above the bound; the verdict itself is settled by 10^4 runs of the same case and seed
// (interval +-1.4 %), which must fail.
BOOST_AUTO_TEST_CASE(coarse_azimuth_claim_and_its_budget) {
  const json& r = baseline().report;
  const json& v = verdict("coarse_azimuth");
  BOOST_TEST(v["verdict"] != "pass");
  BOOST_TEST(v["three_sigma_arcsec"].get<double>() > 200.0);
  {
    McOptions o = baseline().opt;
    o.runs = 10000;
    const McData d = run_monte_carlo(baseline().c, o);
    const json r4 = build_report(baseline().c, d, o, {"cases/paper_baseline.json", 0.0});
    const json* v4 = nullptr;
    for (const auto& x : r4["verdicts"])
      if (x["id"] == "coarse_azimuth") v4 = &x;
    BOOST_REQUIRE(v4 != nullptr);
    BOOST_TEST_MESSAGE("10^4 runs: coarse azimuth 3sigma "
                       << (*v4)["three_sigma_arcsec"] << " "
                       << r4["phases"]["coarse"]["beta_arcsec"]["three_sigma_ci95"]);
    BOOST_TEST((*v4)["verdict"] == "fail");
    BOOST_TEST(r4["phases"]["coarse"]["beta_arcsec"]["three_sigma_ci95"][0].get<double>() > 200.0);
    BOOST_TEST(inside_ci(at(r4, "/predictions/coarse_azimuth_three_sigma_two_epoch_arcsec"),
                         r4["phases"]["coarse"]["beta_arcsec"]));
  }
  const double L = at(r, "/case/echo/site/latitude_deg") * u::deg;
  const double g = baseline().c.gravity.magnitude(baseline().c.site);
  const double drift = at(r, "/predictions/coarse_azimuth_three_sigma_drift_floor_arcsec");
  const double noise =
      3.0 * std::sqrt(2.0) * 0.1 * u::micro_g / (g * kOmegaIe * std::cos(L) * 9.9) / u::arcsec;
  const double predicted = std::hypot(drift, noise);
  // The report's own prediction is the same budget.
  BOOST_TEST(at(r, "/predictions/coarse_azimuth_three_sigma_two_epoch_arcsec") == predicted,
             boost::test_tools::tolerance(1e-12));
  BOOST_TEST_MESSAGE("coarse azimuth 3sigma " << v["three_sigma_arcsec"] << " predicted "
                                              << predicted);
  BOOST_TEST(predicted > 200.0);
  BOOST_TEST(inside_ci(predicted, r["phases"]["coarse"]["beta_arcsec"]));
  const json& opt = r["coarse_solver_comparison"]["optimal"]["beta_arcsec"];
  BOOST_TEST(opt["three_sigma_ci95"][1].get<double>() < 200.0);
  BOOST_TEST(opt["three_sigma_ci95"][0].get<double>() > 0.95 * drift);  // still drift-limited
}

// Fine level < 5" and azimuth < 20" within 8 minutes (§4.2, §5): HOLD, with wide margins;
// the filter is consistent (NEES in its 95 % band; MC sigma matches the filter's).
BOOST_AUTO_TEST_CASE(fine_claims_hold) {
  const json& r = baseline().report;
  const json& lv = verdict("fine_level");
  const json& az = verdict("fine_azimuth");
  BOOST_TEST(lv["verdict"] == "pass");
  BOOST_TEST(az["verdict"] == "pass");
  BOOST_TEST(lv["three_sigma_arcsec"].get<double>() < 0.1 * 5.0);
  BOOST_TEST(az["three_sigma_arcsec"].get<double>() < 0.25 * 20.0);
  BOOST_TEST(!az["time_to_bound_s"].is_null());
  BOOST_TEST(az["time_to_bound_s"].get<double>() < 480.0);
  // Filter consistency at the end: average NEES of 1000 runs within the chi2(9000)/1000 band.
  const json& nees = r["phases"]["fine"]["nees"];
  BOOST_TEST_MESSAGE("NEES " << nees["mean"] << " band " << nees["band95"]);
  BOOST_TEST(nees["consistent"].get<bool>());
  // Per axis: the MC std against the filter's rms sigma. The MC std has a +-4.5 % 95 %
  // interval; allow +-8 % (~2x that) for the spread of the runs' own sigma estimates.
  for (const char* a : {"alpha", "beta", "gamma"}) {
    const double mc = at(r, ("/phases/fine/" + std::string(a) + "_arcsec/std").c_str());
    const double kf =
        at(r, ("/phases/fine/filter_sigma_" + std::string(a) + "_arcsec_rms").c_str());
    BOOST_TEST_MESSAGE(a << ": MC std " << mc << "\" filter rms sigma " << kf << "\"");
    BOOST_TEST(std::abs(mc / kf - 1.0) < 0.08);
  }
}

// Reproducibility: the same case and seed give bit-identical statistics with 1 thread.
BOOST_AUTO_TEST_CASE(reproducible_at_any_thread_count) {
  const Baseline& b = baseline();
  McOptions o = b.opt;
  o.threads = 1;
  const McData d1 = run_monte_carlo(b.c, o);
  const json r1 = build_report(b.c, d1, o, {"cases/paper_baseline.json", 0.0});
  for (const char* k : {"phases", "envelopes", "verdicts", "coarse_solver_comparison", "per_run"})
    BOOST_TEST(r1[k].dump() == b.report[k].dump(),
               "section " << k << " differs between 1 and 2 threads");
}

// Validation record: the committed reports/paper_baseline/report.json is what
// this build regenerates with the same case and seed. Same binary and libm: identical.
// Another CPU or libm may round sin/cos/log differently by 1 ulp; amplified by the
// filter's conditioning (the cross-check measured ~1e-7 relative on sigmas for ulp
// changes of the inputs) this stays far below 1e-6 relative, the tolerance used here.
BOOST_AUTO_TEST_CASE(regenerated_statistics_match_the_committed_record) {
  std::ifstream in(PLATALIGN_SOURCE_DIR "/reports/paper_baseline/report.json");
  BOOST_REQUIRE_MESSAGE(in, "reports/paper_baseline/report.json is missing: run scripts/reproduce");
  const json rec = json::parse(in);
  const json& now = baseline().report;
  BOOST_TEST(rec["seed"] == now["seed"]);
  BOOST_TEST(rec["runs"] == now["runs"]);
  double worst = 0.0;
  int compared = 0;
  // Walk two documents in parallel and compare every number.
  std::function<void(const json&, const json&, const std::string&)> walk =
      [&](const json& a, const json& b, const std::string& path) {
        if (a.is_number() && b.is_number()) {
          const double x = a.get<double>(), y = b.get<double>();
          const double rel = std::abs(x - y) / std::max(std::abs(y), 1e-300);
          if (x != y) worst = std::max(worst, rel);
          BOOST_TEST(rel <= 1e-6, path << ": record " << x << " now " << y);
          ++compared;
        } else if (a.is_object() && b.is_object()) {
          BOOST_TEST(a.size() == b.size(), path << ": keys differ");
          for (auto it = a.begin(); it != a.end(); ++it)
            if (b.contains(it.key())) walk(it.value(), b[it.key()], path + "/" + it.key());
        } else if (a.is_array() && b.is_array()) {
          BOOST_TEST(a.size() == b.size(), path << ": lengths differ");
          for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
            walk(a[i], b[i], path + "/" + std::to_string(i));
        } else {
          BOOST_TEST(a == b, path << ": record " << a.dump() << " now " << b.dump());
        }
      };
  for (const char* k :
       {"phases", "verdicts", "coarse_solver_comparison", "envelopes", "per_run", "predictions"})
    walk(rec[k], now[k], std::string("/") + k);
  BOOST_TEST_MESSAGE("compared " << compared
                                 << " numbers with the committed record; worst relative difference "
                                 << worst);
  BOOST_TEST(compared > 10000);
}
