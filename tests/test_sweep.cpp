#define BOOST_TEST_MODULE sweep
// Study files (study.hpp) and the sweep (sweep.hpp): parsing and every refusal, the axes
// against their closed forms, grid and zip, determinism across --jobs/--threads, common
// random numbers, failed points, and the per-point summary that does not grow with runs;
// the linear covariance method: each point the analysis of its case, against the Monte
// Carlo's interval, deterministic, its failed points.
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "case.hpp"
#include "covariance_analysis.hpp"
#include "study.hpp"
#include "support/temp_dir.hpp"
#include "sweep.hpp"
#include "units.hpp"

using nlohmann::json;
using namespace platalign;
using platalign::test::TempDir;

namespace {

/// A short case file (10 s coarse + 30 s fine, the paper's physics and tuning, a fine
/// azimuth claim without a time) written into the folder.
json base_case() {
  return json::parse(R"({"schema": "platalign-case/1", "name": "sweep_base",
    "site": {"latitude_deg": 28.2, "longitude_deg": 112.9, "height_m": 50.0},
    "timing": {"coarse_duration_s": 10.0, "total_duration_s": 40.0},
    "fine": {"P0": {"level_sigma_arcsec": 10.0, "azimuth_sigma_arcsec": 100.0,
                    "drift_sigma_deg_per_h": 0.0033333333333333335, "acc_bias_sigma_ug": 16.666666666666668},
             "Q": {"gyro_noise_sigma_deg_per_h": 0.001}, "R": {"sigma_ug": 0.1}},
    "requirements": {"coarse": {"azimuth_arcsec": 300.0}, "fine": {"azimuth_arcsec": 60.0}},
    "monte_carlo": {"seed": 7, "runs": 9}})");
}

json study_doc() {
  return {{"schema", "platalign-study/1"},
          {"name", "unit_study"},
          {"base_case", "base.json"},
          {"axes", {{{"key", "/site/latitude_deg"}, {"values", {10.0, 50.0}}}}},
          {"runs", 9}};
}

struct Files {
  TempDir dir;
  std::string study_file;
  explicit Files(const json& study, const json& base = base_case()) {
    dir.write("base.json", base.dump());
    study_file = dir.write("study.json", study.dump());
  }
};

Study parse(const json& study) {
  Files f(study);
  return load_study(f.study_file);
}

/// The study file is refused naming the file and `pointer`.
void expect_refused(const json& study, const std::string& pointer) {
  Files f(study);
  try {
    (void)load_study(f.study_file);
    BOOST_ERROR("accepted a study that should be refused at " << pointer);
  } catch (const InputError& e) {
    const std::string m = e.what();
    BOOST_TEST(m.find(f.study_file + ": " + pointer + ":") != std::string::npos,
               "message does not name " << f.study_file << ": " << pointer << ": " << m);
  }
}

/// study.json without what may differ between two runs of the same sweep (wall times,
/// the time of writing).
json comparable(json doc) {
  doc.erase("performance");
  doc.erase("generated_utc");
  return doc;
}

SweepResult sweep(const Files& f, int jobs, int threads,
                  const SweepMethod& method = monte_carlo_method()) {
  SweepOptions o;
  o.jobs = jobs;
  o.threads = threads;
  return run_sweep(load_study(f.study_file), method, o);
}

double number(const json& j) { return j.is_number() ? j.get<double>() : NAN; }

/// Largest array anywhere in j.
std::size_t longest_array(const json& j) {
  std::size_t n = j.is_array() ? j.size() : 0;
  if (j.is_structured())
    for (const json& c : j) n = std::max(n, longest_array(c));
  return n;
}

}  // namespace

BOOST_AUTO_TEST_CASE(linear_and_log_values_match_their_closed_forms) {
  const auto lin = linear_values(0.0, 80.0, 9);
  BOOST_TEST_REQUIRE(lin.size() == 9u);
  for (int i = 0; i < 9; ++i) BOOST_TEST(lin[i] == 10.0 * i);
  const auto lin2 = linear_values(-1.0, 2.0, 4);
  BOOST_TEST(lin2 == std::vector<double>({-1.0, 0.0, 1.0, 2.0}), boost::test_tools::per_element());
  const auto lg = log_values(0.5, 30.0, 7);
  BOOST_TEST_REQUIRE(lg.size() == 7u);
  BOOST_TEST(lg.front() == 0.5);
  BOOST_TEST(lg.back() == 30.0);
  for (int i = 0; i < 7; ++i) {
    const double expected = 0.5 * std::pow(60.0, i / 6.0);
    BOOST_TEST(std::abs(lg[i] - expected) <= 1e-14 * expected);
  }
  // constant ratio: the geometric spacing
  for (int i = 1; i < 6; ++i) BOOST_TEST(std::abs(lg[i + 1] / lg[i] - lg[i] / lg[i - 1]) <= 1e-14);
  const auto dec = log_values(1.0, 1000.0, 4);
  BOOST_TEST(std::abs(dec[1] - 10.0) <= 1e-13);
  BOOST_TEST(std::abs(dec[2] - 100.0) <= 1e-12);
  BOOST_TEST(linear_values(3.0, 9.0, 1) == std::vector<double>({3.0}),
             boost::test_tools::per_element());
  BOOST_TEST(log_values(3.0, 9.0, 1) == std::vector<double>({3.0}),
             boost::test_tools::per_element());
}

BOOST_AUTO_TEST_CASE(study_parsed_with_defaults_from_the_base_case) {
  json s = study_doc();
  s.erase("runs");
  const Study st = parse(s);
  BOOST_TEST(st.name == "unit_study");
  BOOST_TEST(st.runs == 9);   // the base case's /monte_carlo/runs
  BOOST_TEST(st.seed == 7u);  // and its seed
  BOOST_TEST(st.combine == "grid");
  BOOST_TEST_REQUIRE(st.axes.size() == 1u);
  BOOST_TEST(st.axes[0].label == "/site/latitude_deg");
  BOOST_TEST(st.axes[0].numeric);
  BOOST_TEST(st.axes[0].value_labels[1] == "50");
  s["runs"] = 4;
  s["seed"] = 11;
  const Study st2 = parse(s);
  BOOST_TEST(st2.runs == 4);
  BOOST_TEST(st2.seed == 11u);
}

BOOST_AUTO_TEST_CASE(grid_is_the_cartesian_product_last_axis_fastest) {
  json s = study_doc();
  s["axes"] = {{{"key", "/site/latitude_deg"}, {"range", {{"from", 0}, {"to", 60}, {"count", 3}}}},
               {{"key", "/schedule/fine/rate_deg_per_s"}, {"values", {3.0, 6.0}}}};
  const auto pts = study_points(parse(s));
  BOOST_TEST_REQUIRE(pts.size() == 6u);
  const std::vector<std::vector<std::size_t>> expected = {{0, 0}, {0, 1}, {1, 0},
                                                          {1, 1}, {2, 0}, {2, 1}};
  for (std::size_t i = 0; i < pts.size(); ++i) {
    BOOST_TEST(pts[i].value_index == expected[i], boost::test_tools::per_element());
    BOOST_TEST(pts[i].case_doc.at("/site/latitude_deg"_json_pointer).get<double>() ==
               30.0 * expected[i][0]);
    BOOST_TEST(pts[i].case_doc.at("/schedule/fine/rate_deg_per_s"_json_pointer).get<double>() ==
               3.0 * (1 + expected[i][1]));
    // a schedule phase the base case does not give starts from the default phase
    BOOST_TEST(pts[i].case_doc.at("/schedule/fine/preset"_json_pointer) == "single_axis");
    BOOST_TEST(pts[i].error.empty());
  }
  for (const auto& p : pts) (void)parse_case(p.case_doc, p.origin);  // every point is a case
}

BOOST_AUTO_TEST_CASE(zip_pairs_the_ith_values) {
  json s = study_doc();
  s["combine"] = "zip";
  s["axes"] = {{{"key", "/site/latitude_deg"}, {"values", {10.0, 20.0, 30.0}}},
               {{"key", "/site/height_m"},
                {"range", {{"from", 1}, {"to", 100}, {"count", 3}, {"spacing", "log"}}}}};
  const auto pts = study_points(parse(s));
  BOOST_TEST_REQUIRE(pts.size() == 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    BOOST_TEST(pts[k].value_index == std::vector<std::size_t>({k, k}),
               boost::test_tools::per_element());
    BOOST_TEST(pts[k].case_doc.at("/site/latitude_deg"_json_pointer).get<double>() ==
               10.0 * (k + 1));
    BOOST_TEST(std::abs(pts[k].case_doc.at("/site/height_m"_json_pointer).get<double>() -
                        std::pow(10.0, static_cast<double>(k))) <= 1e-12);
  }
}

BOOST_AUTO_TEST_CASE(overrides_merge_onto_the_base_case_null_included) {
  json s = study_doc();
  s["overrides"] = {{"site", {{"height_m", 500.0}}},
                    {"requirements", {{"fine", {{"by_time_s", nullptr}}}}}};
  const Study st = parse(s);
  BOOST_TEST(st.base_doc.at("/site/height_m"_json_pointer).get<double>() == 500.0);
  BOOST_TEST(st.base_doc.at("/site/latitude_deg"_json_pointer).get<double>() == 28.2);  // kept
  BOOST_TEST(st.base_doc.at("/requirements/fine/by_time_s"_json_pointer).is_null());
  BOOST_TEST(st.base_doc.at("/requirements/fine/azimuth_arcsec"_json_pointer).get<double>() ==
             60.0);
}

BOOST_AUTO_TEST_CASE(every_study_file_mistake_is_refused_naming_file_and_pointer) {
  auto with = [](const std::string& ptr, const json& v) {
    json s = study_doc();
    s[json::json_pointer(ptr)] = v;
    return s;
  };
  expect_refused(with("/schema", "platalign-study/9"), "/schema");
  expect_refused(with("/colour", "red"), "/colour");
  expect_refused(with("/name", "../up"), "/name");
  expect_refused(with("/base_case", "missing.json"), "/base_case");
  expect_refused(with("/overrides", json{{"site", {{"latitude_deg", 100.0}}}}), "/overrides");
  expect_refused(with("/overrides", json{{"sight", 1}}), "/overrides");
  expect_refused(with("/combine", "product"), "/combine");
  expect_refused(with("/runs", 0), "/runs");
  expect_refused(with("/axes", json::array()), "/axes");
  expect_refused(with("/axes/0/key", "/site/latitude"), "/axes/0/key");     // not a case key
  expect_refused(with("/axes/0/key", "site/latitude_deg"), "/axes/0/key");  // not a pointer
  expect_refused(with("/axes/0/key", "/site/~2"), "/axes/0/key");           // bad escape
  expect_refused(with("/axes/0/key", "/monte_carlo/seed"), "/axes/0/key");  // the study's
  expect_refused(with("/axes/0/key", "/name"), "/axes/0/key");
  expect_refused(with("/axes/0/colour", 1), "/axes/0/colour");
  expect_refused(with("/axes/0/values", json::array()), "/axes/0/values");
  expect_refused(with("/axes/0/values", 3.0), "/axes/0/values");
  expect_refused(with("/axes/0/range", json{{"from", 0}, {"to", 1}, {"count", 2}}),
                 "/axes/0");  // values and range
  expect_refused(with("/axes/0/value_labels", json{"one"}), "/axes/0/value_labels");
  json r = study_doc();
  r["axes"][0].erase("values");
  expect_refused(r, "/axes/0/values");  // neither
  r["axes"][0]["range"] = {{"from", 0}, {"to", 10}, {"count", 0}};
  expect_refused(r, "/axes/0/range/count");
  r["axes"][0]["range"] = {{"from", 0}, {"to", 10}, {"count", 3}, {"spacing", "log"}};
  expect_refused(r, "/axes/0/range/from");
  r["axes"][0]["range"] = {{"from", 1}, {"to", -10}, {"count", 3}, {"spacing", "log"}};
  expect_refused(r, "/axes/0/range/to");
  r["axes"][0]["range"] = {{"from", 1}, {"to", 10}, {"count", 3}, {"spacing", "cubic"}};
  expect_refused(r, "/axes/0/range/spacing");
  r["axes"][0]["range"] = {{"from", 1}, {"to", 10}, {"count", 3}, {"step", 1}};
  expect_refused(r, "/axes/0/range/step");
  json z = study_doc();
  z["combine"] = "zip";
  z["axes"].push_back({{"key", "/site/height_m"}, {"values", {1.0, 2.0, 3.0}}});
  expect_refused(z, "/axes/1/values");
  json o = study_doc();
  o["axes"].push_back({{"key", "/site"}, {"values", {json::object()}}});
  expect_refused(o, "/axes/1/key");  // overlaps /site/latitude_deg
}

BOOST_AUTO_TEST_CASE(vector_components_are_case_keys) {
  json s = study_doc();
  s["axes"] = {{{"key", "/accelerometer/bias_ug/three_sigma/0"}, {"values", {10.0, 50.0}}}};
  const auto pts = study_points(parse(s));
  BOOST_TEST_REQUIRE(pts.size() == 2u);
  const Case c = parse_case(pts[0].case_doc, pts[0].origin);
  BOOST_TEST(c.accelerometer.bias.sigma(0) < c.accelerometer.bias.sigma(1));  // x 10, y 50 ug
  s["axes"][0]["key"] = "/accelerometer/bias_ug/three_sigma/3";               // 3 components
  expect_refused(s, "/axes/0/key");
}

BOOST_AUTO_TEST_CASE(results_identical_for_any_jobs_and_threads) {
  json s = study_doc();
  s["axes"] = {{{"key", "/site/latitude_deg"}, {"values", {10.0, 40.0, 70.0}}}};
  const Files f(s);  // one study file: its path is in the document
  const json ref = comparable(sweep(f, 1, 1).doc);
  for (const auto& [jobs, threads] :
       std::vector<std::pair<int, int>>{{3, 3}, {2, 2}, {1, 2}, {2, 4}}) {
    const SweepResult r = sweep(f, jobs, threads);
    BOOST_TEST(r.jobs == std::min(jobs, 3));
    BOOST_TEST(comparable(r.doc).dump() == ref.dump(),
               "study.json differs at --jobs " << jobs << " --threads " << threads);
  }
  BOOST_TEST(ref.at("summary").at("failed") == 0);
}

BOOST_AUTO_TEST_CASE(common_random_numbers_leave_unaffected_statistics_bit_identical) {
  // The fine rotation rate is read only by the fine phase: every coarse statistic is the
  // same number at both points (same seed, same runs, same streams), the fine ones differ.
  json s = study_doc();
  s["axes"] = {{{"key", "/schedule/fine/rate_deg_per_s"}, {"values", {3.0, 6.0}}}};
  const json doc = sweep(Files(s), 2, 2).doc;
  const json& p0 = doc.at("points").at(0);
  const json& p1 = doc.at("points").at(1);
  BOOST_TEST_REQUIRE(p0.at("status") == "ok");
  BOOST_TEST_REQUIRE(p1.at("status") == "ok");
  BOOST_TEST(p0.at("phases").at("coarse").dump() == p1.at("phases").at("coarse").dump());
  BOOST_TEST(p0.at("verdicts").at(0).at("three_sigma_arcsec") ==
             p1.at("verdicts").at(0).at("three_sigma_arcsec"));  // coarse_azimuth
  BOOST_TEST(p0.at("phases").at("fine").at("beta_arcsec").at("three_sigma") !=
             p1.at("phases").at("fine").at("beta_arcsec").at("three_sigma"));
}

BOOST_AUTO_TEST_CASE(a_point_the_loader_refuses_is_a_failed_point_not_fatal) {
  json s = study_doc();
  s["axes"] = {{{"key", "/site/latitude_deg"}, {"values", {30.0, 95.0, "north"}}}};
  const SweepResult r = sweep(Files(s), 2, 2);
  BOOST_TEST(r.failed == 2);
  const json& pts = r.doc.at("points");
  BOOST_TEST(pts.at(0).at("status") == "ok");
  for (int i : {1, 2}) {
    BOOST_TEST(pts.at(i).at("status") == "failed");
    const std::string reason = pts.at(i).at("reason");
    BOOST_TEST(reason.find("/site/latitude_deg") != std::string::npos, reason);
    BOOST_TEST(reason.find("point " + std::to_string(i)) != std::string::npos, reason);
    BOOST_TEST(!pts.at(i).contains("phases"));
  }
  BOOST_TEST(r.doc.at("summary").at("failed") == 2);
  // study.csv: the failed point's row, all numbers, nan where it has none
  const std::string csv = build_study_csv(r.doc);
  std::istringstream in(csv);
  std::string header, line;
  std::getline(in, header);
  const auto fields = [](const std::string& l) {
    std::vector<std::string> f;
    std::stringstream ss(l);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    return f;
  };
  const std::size_t width = fields(header).size();
  int rows = 0;
  while (std::getline(in, line)) {
    const auto f = fields(line);
    BOOST_TEST(f.size() == width);
    for (const auto& x : f)
      if (x != "nan") {
        std::size_t used = 0;
        (void)std::stod(x, &used);
        BOOST_TEST(used == x.size(), "not a number: " << x);
      }
    ++rows;
  }
  BOOST_TEST(rows == 3);
  BOOST_TEST(header.find("axis0_site_latitude_deg_index") != std::string::npos);  // not numeric
}

BOOST_AUTO_TEST_CASE(a_finished_point_keeps_no_per_run_data) {
  // 37 runs, 30 fine epochs: no array of a point may have one entry per run.
  json s = study_doc();
  s["runs"] = 37;
  const json doc = sweep(Files(s), 1, 2).doc;
  for (const json& p : doc.at("points")) {
    BOOST_TEST(p.at("runs").at("requested") == 37);
    BOOST_TEST(longest_array(p) < 37u);
    BOOST_TEST(p.at("envelope_fine").at("t_s").size() == 30u);  // the fine 3-sigma over time
    BOOST_TEST(p.at("envelope_fine").at("beta_arcsec").size() == 30u);
    BOOST_TEST(!p.contains("per_run"));
  }
}

// --- the linear covariance method -------------------------------------------------------

BOOST_AUTO_TEST_CASE(covariance_point_is_the_analysis_of_its_case) {
  json s = study_doc();  // latitudes 10 and 50 deg, 9 runs (9 attitude samples), seed 7
  const SweepResult res = sweep(Files(s), 2, 2, covariance_method());
  BOOST_TEST(res.doc.at("study").at("method") == "covariance");
  BOOST_TEST(res.failed == 0);
  const double arcsec = units::arcsec;
  const char* angles[3] = {"alpha_arcsec", "beta_arcsec", "gamma_arcsec"};
  for (int i = 0; i < 2; ++i) {
    // The point's case built here from the base case, analysed by an independent call.
    json doc = base_case();
    doc["site"]["latitude_deg"] = i == 0 ? 10.0 : 50.0;
    const Case c = parse_case(doc, "direct");
    const CovarianceResult r = covariance_analysis(c, covariance_options_for(c));
    const std::vector<ClaimResult> claims = covariance_claims(c, r);
    const json& p = res.doc.at("points").at(i);
    BOOST_TEST_REQUIRE(p.at("status") == "ok");
    BOOST_TEST(p.at("method") == "covariance");
    BOOST_TEST(p.at("attitude_samples") == r.attitude_nodes);
    BOOST_TEST(r.attitude_nodes == 9);  // min(64, the study's runs): the case disperses attitude
    BOOST_TEST(p.at("runs").at("requested") == 0);  // no run is made
    BOOST_TEST(p.at("runs").at("failed") == 0);
    BOOST_TEST(p.at("failed_runs").empty());
    const json& fine = p.at("phases").at("fine");
    const json& coarse = p.at("phases").at("coarse");
    BOOST_TEST(number(fine.at("t_s")) == r.fine.t_s.back());
    BOOST_TEST(number(coarse.at("t_s")) == r.coarse_end_s);
    for (int a = 0; a < 3; ++a) {
      const double v = r.fine.abg.back()(a, a), se = r.fine.abg_se.back()(a);
      const json& f = fine.at(angles[a]);
      BOOST_TEST(number(f.at("three_sigma")) == 3.0 * std::sqrt(v) / arcsec, angles[a]);
      BOOST_TEST(number(f.at("three_sigma_ci95").at(0)) ==
                 3.0 * std::sqrt(std::max(0.0, v - 1.96 * se)) / arcsec);
      BOOST_TEST(number(f.at("three_sigma_ci95").at(1)) == 3.0 * std::sqrt(v + 1.96 * se) / arcsec);
      BOOST_TEST(se > 0.0);                // an interval from the attitude sample, not a point
      BOOST_TEST(f.at("mean").is_null());  // the analysis has no mean
      BOOST_TEST(number(coarse.at(angles[a]).at("three_sigma")) ==
                 3.0 * std::sqrt(r.coarse_end_abg(a, a)) / arcsec);
      const json& env = p.at("envelope_fine").at(angles[a]);
      BOOST_TEST_REQUIRE(env.size() == r.fine.t_s.size());
      for (std::size_t k = 0; k < env.size(); ++k)
        BOOST_TEST(number(env.at(k)) == 3.0 * std::sqrt(r.fine.abg[k](a, a)) / arcsec);
    }
    BOOST_TEST(p.at("envelope_fine").at("t_s").get<std::vector<double>>() == r.fine.t_s,
               boost::test_tools::per_element());
    BOOST_TEST(number(fine.at("nees").at("mean")) == r.fine.expected_nees.back());
    BOOST_TEST_REQUIRE(p.at("verdicts").size() == claims.size());
    for (std::size_t k = 0; k < claims.size(); ++k) {
      const json& v = p.at("verdicts").at(k);
      BOOST_TEST(v.at("id") == claims[k].claim.id);
      BOOST_TEST(number(v.at("three_sigma_arcsec")) == claims[k].three_sigma_rad / arcsec);
      BOOST_TEST(v.at("verdict") == to_string(claims[k].verdict));
      if (claims[k].time_to_bound_s)
        BOOST_TEST(number(v.at("time_to_bound_s")) == *claims[k].time_to_bound_s);
      else
        BOOST_TEST(v.at("time_to_bound_s").is_null());
    }
  }
  // study.csv reads the covariance points as it reads the Monte Carlo's: no failed run.
  const std::string csv = build_study_csv(res.doc);
  BOOST_TEST(csv.find("\n0,10,1,0,") != std::string::npos, csv);
}

// Linear covariance against the Monte Carlo on a 3-point latitude sweep: at every point,
// phase and angle the covariance 3-sigma lies in the Monte Carlo's 95 % interval on its
// 3-sigma (chi-square, n - 1 dof). 64 runs: the analysis's attitude sample is then exactly
// the Monte Carlo's 64 initial attitudes (common random numbers), so what is left between
// the two is the Monte Carlo's sampling of the sensor errors and noise, and the
// linearisation. Each of the 18 checks is a 95 % interval (deterministic at the study's
// seed 7), not a joint 95 % test: test_covariance_analysis's lincov_agrees_with_monte_carlo
// is the Bonferroni-corrected comparison with both sampling errors.
BOOST_AUTO_TEST_CASE(covariance_three_sigma_within_the_monte_carlo_interval) {
  json s = study_doc();
  s["runs"] = 64;
  s["axes"] = {{{"key", "/site/latitude_deg"}, {"values", {0.0, 45.0, 70.0}}}};
  const Files f(s);
  const json lc = sweep(f, 2, 2, covariance_method()).doc;
  const json mc = sweep(f, 1, 2).doc;
  BOOST_TEST(mc.at("study").at("method") == "monte_carlo");
  const char* angles[3] = {"alpha_arcsec", "beta_arcsec", "gamma_arcsec"};
  for (int i = 0; i < 3; ++i) {
    const json& pl = lc.at("points").at(i);
    const json& pm = mc.at("points").at(i);
    BOOST_TEST_REQUIRE(pl.at("status") == "ok");
    BOOST_TEST_REQUIRE(pm.at("status") == "ok");
    BOOST_TEST_REQUIRE(pm.at("runs").at("succeeded") == 64);
    for (const char* phase : {"coarse", "fine"})
      for (const char* a : angles) {
        const double l = number(pl.at("phases").at(phase).at(a).at("three_sigma"));
        const json& m = pm.at("phases").at(phase).at(a);
        const double lo = number(m.at("three_sigma_ci95").at(0));
        const double hi = number(m.at("three_sigma_ci95").at(1));
        BOOST_TEST_MESSAGE("latitude " << pl.at("values").at(0) << " " << phase << " " << a
                                       << ": LinCov 3s " << l << "\", MC 3s "
                                       << number(m.at("three_sigma")) << "\" [" << lo << ", " << hi
                                       << "]");
        BOOST_TEST((l >= lo && l <= hi), "latitude " << pl.at("values").at(0) << " " << phase << " "
                                                     << a << ": LinCov 3s " << l
                                                     << " outside the MC's [" << lo << ", " << hi
                                                     << "]");
      }
  }
}

BOOST_AUTO_TEST_CASE(covariance_sweep_identical_for_any_jobs_and_threads) {
  json s = study_doc();
  s["axes"] = {{{"key", "/site/latitude_deg"}, {"values", {10.0, 40.0, 70.0}}}};
  const Files f(s);
  const json ref = comparable(sweep(f, 1, 1, covariance_method()).doc);
  for (const auto& [jobs, threads] : std::vector<std::pair<int, int>>{{3, 3}, {2, 4}}) {
    const SweepResult r = sweep(f, jobs, threads, covariance_method());
    BOOST_TEST(comparable(r.doc).dump() == ref.dump(),
               "study.json differs at --jobs " << jobs << " --threads " << threads);
  }
  BOOST_TEST(ref.at("summary").at("failed") == 0);
}

BOOST_AUTO_TEST_CASE(a_point_the_analysis_refuses_is_a_failed_point) {
  // Period-mean samples: the linearisation is written for instantaneous samples, so the
  // analysis throws; latitude 95: the loader refuses the value. Both are failed points
  // with the reason, and the instantaneous point stands.
  json s = study_doc();
  s["combine"] = "zip";
  s["axes"] = {{{"key", "/accelerometer/sample"},
                {"values", {"instantaneous", "period_mean", "instantaneous"}}},
               {{"key", "/site/latitude_deg"}, {"values", {30.0, 30.0, 95.0}}}};
  const SweepResult r = sweep(Files(s), 2, 2, covariance_method());
  BOOST_TEST(r.failed == 2);
  const json& pts = r.doc.at("points");
  BOOST_TEST(pts.at(0).at("status") == "ok");
  for (int i : {1, 2}) {
    BOOST_TEST_REQUIRE(pts.at(i).at("status") == "failed");
    const std::string reason = pts.at(i).at("reason");
    BOOST_TEST(reason.find("point " + std::to_string(i)) != std::string::npos, reason);
    BOOST_TEST(reason.find(i == 1 ? "period_mean" : "/site/latitude_deg") != std::string::npos,
               reason);
    BOOST_TEST(!pts.at(i).contains("phases"));
  }
}

// Every shipped study (studies/*.json) loads, sets every point's values, and has its
// committed report under reports/studies/<name>/ with the same points (scripts/reproduce
// regenerates them): a study added or changed without its report fails here.
BOOST_AUTO_TEST_CASE(shipped_studies_load_and_have_their_reports) {
  namespace fs = std::filesystem;
  const fs::path root = PLATALIGN_SOURCE_DIR;
  int studies = 0;
  for (const auto& entry : fs::directory_iterator(root / "studies")) {
    if (entry.path().extension() != ".json") continue;
    ++studies;
    const Study s = load_study(entry.path());
    const std::vector<StudyPoint> pts = study_points(s);
    BOOST_TEST(pts.size() > 1u, entry.path());
    for (const StudyPoint& p : pts) BOOST_TEST(p.error.empty(), p.origin << ": " << p.error);
    const fs::path report = root / "reports" / "studies" / s.name / "study.json";
    BOOST_TEST_REQUIRE(fs::exists(report), report);
    std::ifstream in(report);
    const nlohmann::json doc = nlohmann::json::parse(in);
    BOOST_TEST(doc.at("points").size() == pts.size(), report);
    BOOST_TEST(doc.at("study").at("runs") == s.runs, report);
  }
  BOOST_TEST(studies >= 6);
}
