#define BOOST_TEST_MODULE design
// Unit tests of src/design.hpp: the schedule family (its size, the rate limit), the
// ranking (a schedule that meets the claims before one that does not; the case's own
// schedule never beats the winner when it is in the family), the confirmation, the
// designed case, and the refusals of `platalign design`.
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "case.hpp"
#include "design.hpp"
#include "support/run_cli.hpp"
#include "support/temp_dir.hpp"

using namespace platalign;
using namespace platalign::test;
using nlohmann::json;

namespace {

std::string case_path(const char* name) {
  return std::string(PLATALIGN_SOURCE_DIR) + "/cases/" + name + ".json";
}

/// The paper baseline shortened to 130 s (10 s coarse + 120 s fine) and 20 runs: the
/// family below is analysed in well under a second.
json short_baseline() {
  std::ifstream in(case_path("paper_baseline"));
  json doc = json::parse(in);
  doc["timing"]["total_duration_s"] = 130.0;
  doc["monte_carlo"]["runs"] = 20;
  doc["reference"] = "none";  // the paper's claims are at 480 s: this case states its own
  doc["requirements"] = {{"fine", {{"level_arcsec", 5.0}, {"azimuth_arcsec", 20.0}}}};
  return doc;
}

DesignOptions small_family() {
  DesignOptions o;
  o.max_rate_deg_per_s = 6.0;
  o.rates_deg_per_s = {3.0, 6.0, 9.0};  // 9 is above the limit: dropped
  o.dwells_s = {30.0, 60.0};
  o.screen_attitudes = 2;
  o.final_attitudes = 4;
  o.finalists = 4;
  o.runner_ups = 2;
  o.confirm_runs = 20;
  o.seed = 5;
  o.threads = 2;
  o.case_file = "short_baseline";
  return o;
}

double rate_of(const json& schedule) { return schedule.at("rate_deg_per_s").get<double>(); }

}  // namespace

BOOST_AUTO_TEST_CASE(family_ranking_confirmation_and_designed_case) {
  const json base = short_baseline();
  const DesignOptions o = small_family();
  const json d = design_schedule(base, o);
  // 3 axes x 2 rates single-axis; 12 axis sequences x 2 rates x 2 dwells multi-axis.
  BOOST_TEST(d.at("family").at("candidates") == 3 * 2 + 12 * 2 * 2);
  BOOST_TEST(d.at("finalists").size() + d.at("screened").size() == 54u);
  for (const char* list : {"finalists", "screened"})
    for (const json& c : d.at(list)) BOOST_TEST(rate_of(c.at("schedule")) <= 6.0);
  // Every finalist that meets the claims ranks before every one that does not, and in
  // time-to-bound order.
  double last = 0.0;
  bool never_seen = false;
  for (const json& c : d.at("finalists")) {
    const json& t = c.at("time_to_bound_s");
    if (t.is_null()) {
      never_seen = true;
      continue;
    }
    BOOST_TEST(!never_seen);
    BOOST_TEST(t.get<double>() >= last);
    last = t.get<double>();
  }
  // The case's own schedule (single-axis y at 6 deg/s) is in the family; the winner is
  // at least as fast on the same (final) attitude sample.
  const json& best = d.at("best");
  const json& own = d.at("own");
  BOOST_REQUIRE(!best.at("time_to_bound_s").is_null());
  BOOST_REQUIRE(!own.at("time_to_bound_s").is_null());
  BOOST_TEST(best.at("attitudes") == own.at("attitudes"));
  BOOST_TEST(best.at("time_to_bound_s").get<double>() <= own.at("time_to_bound_s").get<double>());
  // Both were confirmed by a Monte Carlo of the requested runs with every fine claim judged.
  for (const char* w : {"best", "own"}) {
    const json& m = d.at("confirmation").at(w);
    BOOST_TEST(m.at("runs").at("requested") == 20);
    int fine = 0;
    for (const json& v : m.at("verdicts")) fine += v.at("phase") == "fine";
    BOOST_TEST(fine == 2);
  }
  // The designed case loads, carries the winner's schedule and a new name.
  const json dc = designed_case(base, d);
  const Case c = parse_case(dc, "designed");
  BOOST_TEST(c.name == "paper_baseline_designed");
  BOOST_TEST(dc.at("schedule").at("fine") == best.at("schedule"));
  // Same inputs, same document (the analysis and the Monte Carlo are deterministic).
  json again = design_schedule(base, o);
  for (json* j : {&again}) {
    (*j).erase("generated_utc");
    for (const char* w : {"best", "own"}) (*j)["confirmation"][w].erase("wall_s");
  }
  json first = d;
  first.erase("generated_utc");
  for (const char* w : {"best", "own"}) first["confirmation"][w].erase("wall_s");
  BOOST_TEST(first == again);
}

BOOST_AUTO_TEST_CASE(refusals) {
  json base = short_baseline();
  DesignOptions o = small_family();
  o.max_rate_deg_per_s = 0.0;
  BOOST_CHECK_THROW(design_schedule(base, o), std::invalid_argument);
  o = small_family();
  json no_claims = base;
  no_claims.erase("requirements");
  BOOST_CHECK_THROW(design_schedule(no_claims, o), CaseError);
  json period_mean = base;
  period_mean["accelerometer"]["sample"] = "period_mean";
  BOOST_CHECK_THROW(design_schedule(period_mean, o), CaseError);

  TempDir tmp;
  const std::string file = tmp.write("no_claims.json", no_claims.dump());
  const std::string out = (tmp.path / "out").string();
  const CliResult r1 = run_cli("design " + file + " --max-rate-deg-per-s 6 --out " + out);
  BOOST_TEST(r1.status == 2, r1.output);
  BOOST_TEST(r1.output.find("no_claims.json: /claims") != std::string::npos, r1.output);
  BOOST_TEST(!std::filesystem::exists(out));
  const CliResult r2 = run_cli("design " + file + " --max-rate-deg-per-s 0 --out " + out);
  BOOST_TEST(r2.status == 2, r2.output);
  BOOST_TEST(r2.output.find("--max-rate-deg-per-s") != std::string::npos, r2.output);
  const CliResult r3 = run_cli("design " + file + " --out " + out);
  BOOST_TEST(r3.status == 2, r3.output);
  BOOST_TEST(!std::filesystem::exists(out));
}

BOOST_AUTO_TEST_CASE(shipped_designed_cases_are_their_committed_designs) {
  // cases/<c>_designed.json is reports/designs/<c>/designed_case.json (scripts/reproduce
  // copies it), and its schedule is the committed design's winner.
  for (const char* c : {"paper_baseline", "full_error_model"}) {
    const std::string root = PLATALIGN_SOURCE_DIR;
    std::ifstream a(root + "/cases/" + c + "_designed.json");
    std::ifstream b(root + "/reports/designs/" + c + "/designed_case.json");
    std::ifstream dj(root + "/reports/designs/" + c + "/design.json");
    BOOST_REQUIRE_MESSAGE(a && b && dj, c);
    const json shipped = json::parse(a), designed = json::parse(b), design = json::parse(dj);
    BOOST_TEST(shipped == designed, c);
    BOOST_TEST(shipped.at("schedule").at("fine") == design.at("best").at("schedule"), c);
    BOOST_TEST(std::filesystem::exists(root + "/reports/designs/" + c + "_designed/report.json"),
               c);
  }
}
