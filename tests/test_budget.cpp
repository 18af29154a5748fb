#define BOOST_TEST_MODULE budget
// The Monte Carlo error budget (src/budget.*): the source table against the case's error
// terms, the switches and common random numbers, the pinned tuning, an analytic budget
// (static-base level error from the accelerometer bias alone), the RSS check on a linear
// case, determinism across thread counts, the CSV.
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "budget.hpp"
#include "case.hpp"
#include "earth.hpp"
#include "io/json_reader.hpp"
#include "report/budget_report.hpp"
#include "support/cases.hpp"
#include "support/temp_dir.hpp"
#include "truth.hpp"
#include "units.hpp"

namespace u = platalign::units;
using namespace platalign;
using nlohmann::json;

namespace {

/// Every error term and noise on (values of cases/full_error_model.json), a short
/// single-axis run with the paper's explicit tuning.
json all_terms_on() {
  json d = test::all_error_terms_off("all_on");
  json& a = d["accelerometer"];
  a["bias_ug"] = {{"enabled", true}, {"mean", 0.0}, {"three_sigma", 50.0}};
  a["scale_factor_ppm"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 20.0}};
  a["asymmetry_ppm"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 5.0}};
  a["misalignment_arcsec"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 5.0}};
  a["noise"] = {{"enabled", true}, {"sigma_ug", 0.1}, {"bandwidth_hz", 10.0}};
  json& g = d["gyro"];
  g["drift_bias_deg_per_h"] = {{"enabled", true}, {"mean", 0.0}, {"three_sigma", 0.01}};
  g["g_sensitive_deg_per_h_per_g"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 0.002}};
  g["cross_terms_deg_per_h_per_g2"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 0.0005}};
  g["noise"] = {{"enabled", true}, {"sigma_deg_per_h", 0.001}, {"bandwidth_hz", 10.0}};
  g["torquer_misalignment_arcsec"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 5.0}};
  g["torquer_scale_factor_ppm"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 10.0}};
  d["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 20.0}};
  d["claims"] = json::array();
  return d;
}

/// The terms of a case document that the truth draws: every object under /accelerometer
/// and /gyro with an "enabled" key, and /initial_attitude (its dispersion).
std::set<std::string> error_term_keys(const json& doc) {
  std::set<std::string> keys = {"/initial_attitude"};
  for (const char* sensor : {"accelerometer", "gyro"})
    for (const auto& [k, v] : doc.at(sensor).items())
      if (v.is_object() && v.contains("enabled")) keys.insert(std::string("/") + sensor + "/" + k);
  return keys;
}

std::vector<bool> mask(std::size_t n, int only = -1, int all_but = -1) {
  std::vector<bool> m(n, only < 0);
  if (only >= 0) m[static_cast<std::size_t>(only)] = true;
  if (all_but >= 0) m[static_cast<std::size_t>(all_but)] = false;
  return m;
}

/// The additive draws of a run (every sensor error, the noises) flattened, the
/// installation matrices as their off-diagonal part (C - I).
std::vector<double> additive_draws(const RunDraws& d) {
  std::vector<double> v;
  auto put = [&v](const auto& m) {
    for (int i = 0; i < m.size(); ++i) v.push_back(m.data()[i]);
  };
  const SensorErrors& e = d.errors;
  put(e.K_a0);
  put(e.K_a1);
  put(e.K_a1s);
  put(Mat3(e.C_p_sa - Mat3::Identity()));
  put(e.k_g0);
  put(e.K_g1);
  put(e.K_g3);
  put(Mat3(e.C_sg_p - Mat3::Identity()));
  put(e.dK_G);
  for (const Vec3& n : d.gyro_noise_rad_per_s) put(n);
  for (const Vec3& n : d.accel_noise_mps2) put(n);
  return v;
}

/// A budget's evaluation of `phase` (the first one).
const json& evaluation(const json& b, const std::string& phase) {
  for (const json& e : b.at("evaluations"))
    if (e.at("phase") == phase) return e;
  BOOST_FAIL("no " << phase << " evaluation");
  return b;
}

const json& term_of(const json& axis, const std::string& source) {
  for (const json& t : axis.at("terms"))
    if (t.at("source") == source) return t;
  BOOST_FAIL("no term " << source);
  return axis;
}

/// The budget document without its run-dependent parts (time, wall times).
json numbers_only(json b) {
  b.erase("generated_utc");
  b.erase("performance");
  return b;
}

/// Every axis of every evaluation is self-consistent: the shares sum to 1, each drop is
/// (3 sigma_full^2 - 3 sigma_all-but^2) / 9, the RSS is of the alone 3-sigmas, `linear`
/// is the RSS inside the full run's interval.
void check_arithmetic(const json& b) {
  for (const json& e : b.at("evaluations"))
    for (const char* a : {"alpha", "beta", "gamma"}) {
      const json& ax = e.at("axes").at(a);
      const double full = ax.at("full").at("three_sigma_arcsec").get<double>();
      double shares = 0.0, sum2 = 0.0;
      for (const json& t : ax.at("terms")) {
        shares += t.at("share").get<double>();
        const double alone = t.at("alone_three_sigma_arcsec").get<double>();
        sum2 += alone * alone;
        const double ab = t.at("all_but_three_sigma_arcsec").get<double>();
        BOOST_TEST(t.at("drop_sigma2_arcsec2").get<double>() == (full * full - ab * ab) / 9.0,
                   boost::test_tools::tolerance(1e-9));
      }
      BOOST_TEST(shares == 1.0, boost::test_tools::tolerance(1e-12));
      const double rss = ax.at("rss_alone_three_sigma_arcsec").get<double>();
      BOOST_TEST(rss == std::sqrt(sum2), boost::test_tools::tolerance(1e-12));
      const double lo = ax.at("full").at("three_sigma_ci95_arcsec").at(0).get<double>();
      const double hi = ax.at("full").at("three_sigma_ci95_arcsec").at(1).get<double>();
      BOOST_TEST(ax.at("linear").get<bool>() == (rss >= lo && rss <= hi));
    }
}

double get(const json& v) { return v.is_number() ? v.get<double>() : std::nan(""); }

/// /covariance_budget adds up: at every filter evaluation and axis the terms' variances
/// sum to the filter's total (the Joseph recursions of each P0 block, Q term and R alone
/// through the filter's gains against the filter's own P) and their shares to 1; at every
/// evaluation of the linear covariance analysis the sources' variances sum to its total
/// and their shares to 1; the filter has no coarse evaluation; the comparison pairs every
/// Monte Carlo evaluation (same phase and t_s).
void check_covariance_arithmetic(const json& b) {
  const json& cb = b.at("covariance_budget");
  BOOST_TEST_REQUIRE(cb.at("available").get<bool>(), cb.value("reason", std::string()));
  BOOST_TEST_REQUIRE(cb.at("linear_covariance").at("available").get<bool>());
  std::size_t fine_evals = 0;
  for (const json& e : b.at("evaluations")) fine_evals += e.at("phase") == "fine" ? 1 : 0;
  BOOST_TEST(cb.at("evaluations").size() == fine_evals);
  for (const json& e : cb.at("evaluations")) {
    BOOST_TEST(e.at("phase") == "fine");
    for (const char* a : {"alpha", "beta", "gamma"}) {
      const json& ax = e.at("axes").at(a);
      const double total = get(ax.at("total_three_sigma_arcsec"));
      double sum2 = 0.0, shares = 0.0;
      BOOST_TEST(ax.at("terms").size() == 7u);  // 3 P0 blocks, 3 Q terms, R
      for (const json& t : ax.at("terms")) {
        sum2 += std::pow(get(t.at("three_sigma_arcsec")), 2);
        shares += get(t.at("share"));
      }
      BOOST_TEST(total > 0.0);
      BOOST_TEST(sum2 == total * total, boost::test_tools::tolerance(1e-9));
      BOOST_TEST(shares == 1.0, boost::test_tools::tolerance(1e-9));
    }
  }
  const json& lc = cb.at("linear_covariance");
  BOOST_TEST(lc.at("evaluations").size() == b.at("evaluations").size());
  for (const json& e : lc.at("evaluations"))
    for (const char* a : {"alpha", "beta", "gamma"}) {
      const json& ax = e.at("axes").at(a);
      const double total = get(ax.at("total_three_sigma_arcsec"));
      double sum2 = 0.0, shares = 0.0;
      for (const json& t : ax.at("terms")) {
        if (t.at("source") == "initial_attitude") {  // not an input of the linear analysis
          BOOST_TEST(t.at("three_sigma_arcsec").is_null());
          continue;
        }
        sum2 += std::pow(get(t.at("three_sigma_arcsec")), 2);
        shares += get(t.at("share"));
      }
      BOOST_TEST(sum2 == total * total, boost::test_tools::tolerance(1e-9));
      BOOST_TEST(shares == 1.0, boost::test_tools::tolerance(1e-9));
    }
  BOOST_TEST_REQUIRE(cb.at("comparison").size() == b.at("evaluations").size());
  for (std::size_t i = 0; i < b.at("evaluations").size(); ++i) {
    const json& e = b.at("evaluations").at(i);
    const json& c = cb.at("comparison").at(i);
    BOOST_TEST(c.at("phase") == e.at("phase"));
    BOOST_TEST(c.at("t_s") == e.at("t_s"));
    for (const char* a : {"alpha", "beta", "gamma"}) {
      const json& ax = c.at("axes").at(a);
      BOOST_TEST(ax.at("monte_carlo_three_sigma_arcsec") ==
                 e.at("axes").at(a).at("full").at("three_sigma_arcsec"));
      // Negligible: both methods below 1e-6 of the full 3 sigma, and then no in/out flag;
      // otherwise a flag wherever both numbers exist.
      const double full = ax.at("monte_carlo_three_sigma_arcsec").get<double>();
      for (const json& r : ax.at("sources")) {
        if (r.at("kept").get<bool>()) continue;
        const json& l = r.at("lincov_alone_three_sigma_arcsec");
        const json& hi = r.at("monte_carlo_alone_three_sigma_ci95_arcsec").at(1);
        if (!l.is_number() || !hi.is_number()) continue;
        const bool tiny = l.get<double>() < 1e-6 * full && hi.get<double>() < 1e-6 * full;
        BOOST_TEST(r.at("negligible").get<bool>() == tiny, r.at("source"));
        BOOST_TEST(r.at("lincov_within_ci95").is_null() == tiny, r.at("source"));
      }
    }
  }
}

}  // namespace

// The one table of sources names every error term a case file has (a new term of the
// case -- a new RandomTerm with its key -- fails here until it is listed), and no other.
BOOST_AUTO_TEST_CASE(source_table_covers_every_error_term) {
  std::set<std::string> table;
  std::set<std::string> ids;
  for (const BudgetSource& s : budget_source_table()) {
    table.insert(s.key);
    BOOST_TEST(ids.insert(s.id).second, "duplicate id " << s.id);
    BOOST_TEST(!s.title.empty());
  }
  const std::set<std::string> terms = error_term_keys(case_defaults());
  for (const std::string& k : terms) BOOST_TEST(table.count(k) == 1, k << " is not a source");
  for (const std::string& k : table) BOOST_TEST(terms.count(k) == 1, k << " is not a case term");
  // The loader's list of terms with alternative forms (every RandomTerm and both noises).
  for (const CaseAlternativeForms& f : case_alternative_forms())
    BOOST_TEST(table.count(f.path) == 1, f.path << " is not a source");
  // With every term on, every source is enabled.
  const Case c = parse_case(all_terms_on(), "all_on");
  BOOST_TEST(enabled_budget_sources(c).size() == budget_source_table().size());
}

// Each switch turns exactly its own source off, and the draws of the others stay as they
// were (common random numbers): for every additive draw, full = alone + all-but - none.
BOOST_AUTO_TEST_CASE(switches_are_exact_and_keep_the_other_draws) {
  const Case full = parse_case(all_terms_on(), "all_on");
  const auto sources = enabled_budget_sources(full);
  const std::size_t n = sources.size();
  const Case none = budget_variant(full, sources, std::vector<bool>(n, false));
  BOOST_TEST(enabled_budget_sources(none).empty());
  const std::vector<double> d_full = additive_draws(draw_run(full, 7, 3));
  const std::vector<double> d_none = additive_draws(draw_run(none, 7, 3));
  for (double v : d_none) BOOST_TEST(v == 0.0);
  const Mat3 C_full = draw_run(full, 7, 3).C_p_n0;
  for (std::size_t i = 0; i < n; ++i) {
    const int k = static_cast<int>(i);
    const Case alone = budget_variant(full, sources, mask(n, k));
    const Case all_but = budget_variant(full, sources, mask(n, -1, k));
    const auto on_alone = enabled_budget_sources(alone);
    BOOST_TEST_REQUIRE(on_alone.size() == 1u);
    BOOST_TEST(on_alone[0] == sources[i]);
    BOOST_TEST(enabled_budget_sources(all_but).size() == n - 1);
    const RunDraws ra = draw_run(alone, 7, 3), rb = draw_run(all_but, 7, 3);
    const std::vector<double> da = additive_draws(ra), db = additive_draws(rb);
    bool changed = false;
    for (std::size_t j = 0; j < d_full.size(); ++j) {
      BOOST_TEST(d_full[j] == da[j] + db[j] - d_none[j], sources[i]->id << " draw " << j);
      changed = changed || da[j] != 0.0;
    }
    // The initial attitude is not additive: the alone run has it, the all-but one not.
    if (sources[i]->id == "initial_attitude") {
      BOOST_TEST((ra.C_p_n0 - C_full).norm() == 0.0);
      BOOST_TEST((rb.C_p_n0 - C_full).norm() > 1e-3);
      changed = true;
    } else {
      BOOST_TEST((rb.C_p_n0 - C_full).norm() == 0.0);
    }
    BOOST_TEST(changed, sources[i]->id << " alone draws nothing");
  }
}

// The budget's filter is the full case's: a variant's tuning is the full case's to the
// bit, also where from_sensors on the variant's own truth would give another one.
BOOST_AUTO_TEST_CASE(tuning_is_pinned_to_the_full_cases) {
  json doc = all_terms_on();
  doc.erase("fine");  // every P0/Q/R value from_sensors
  const Case full = parse_case(doc, "from_sensors");
  for (const TuningEntry& e : full.tuning) BOOST_TEST(e.from_sensors, e.key);
  const auto sources = enabled_budget_sources(full);
  const std::size_t n = sources.size();
  for (std::size_t i = 0; i < n; ++i)
    for (const auto& m : {mask(n, static_cast<int>(i)), mask(n, -1, static_cast<int>(i))}) {
      const Case v = budget_variant(full, sources, m);
      const FineSpec &a = v.fine, &b = full.fine;
      BOOST_TEST(a.P0_level_sigma_rad == b.P0_level_sigma_rad);
      BOOST_TEST(a.P0_azimuth_sigma_rad == b.P0_azimuth_sigma_rad);
      BOOST_TEST((a.P0_drift_sigma_rad_per_s - b.P0_drift_sigma_rad_per_s).norm() == 0.0);
      BOOST_TEST((a.P0_acc_bias_sigma_mps2 - b.P0_acc_bias_sigma_mps2).norm() == 0.0);
      BOOST_TEST(a.Q_gyro_noise_sigma_rad_per_s == b.Q_gyro_noise_sigma_rad_per_s);
      BOOST_TEST(a.Q_drift_rw_psd == b.Q_drift_rw_psd);
      BOOST_TEST(a.Q_acc_bias_rw_psd == b.Q_acc_bias_rw_psd);
      BOOST_TEST(a.R_sigma_mps2 == b.R_sigma_mps2);
      BOOST_TEST_REQUIRE(v.tuning.size() == full.tuning.size());
      for (std::size_t k = 0; k < v.tuning.size(); ++k) {
        BOOST_TEST(v.tuning[k].key == full.tuning[k].key);
        BOOST_TEST(v.tuning[k].used == full.tuning[k].used);
      }
    }
  // Not vacuous: the case without its drift bias, resolved from its own sensors, has
  // another filter (its azimuth P0 loses the drift term; the drift P0 would be 0, which
  // from_sensors refuses, so it is given).
  json no_drift = doc;
  no_drift["gyro"]["drift_bias_deg_per_h"]["enabled"] = false;
  no_drift["fine"] = {{"P0", {{"drift_sigma_deg_per_h", 1e-4}}}};  // from_sensors would be 0
  const Case resolved = parse_case(no_drift, "no_drift");
  BOOST_TEST(resolved.fine.P0_azimuth_sigma_rad != full.fine.P0_azimuth_sigma_rad);
}

// A case without any source is bad input naming the file.
BOOST_AUTO_TEST_CASE(a_case_without_sources_is_refused) {
  json d = test::all_error_terms_off("nothing");
  d["initial_attitude"] = {{"level_half_range_deg", 0.0}, {"azimuth_half_range_deg", 0.0}};
  const Case c = parse_case(d, "nothing.json");
  BOOST_TEST(enabled_budget_sources(c).empty());
  BudgetOptions opt;
  opt.runs = 2;
  opt.case_file = "nothing.json";
  try {
    build_budget(c, opt);
    BOOST_FAIL("no error");
  } catch (const CaseError& e) {
    BOOST_TEST(std::string(e.what()).find("nothing.json: ") == 0, e.what());
    BOOST_TEST(std::string(e.what()).find("no error source is enabled") != std::string::npos);
  }
}

// The analytic budget: a still platform with the accelerometer bias alone (no noise).
// The coarse level error is the bias over g, alpha = -bias_E / g, gamma = +bias_N / g
// (README Findings 1, test_coarse triad_static_limits): the bias has the whole level
// share, and its 3-sigma is 3 sigma_bias / g within the chi-square interval. The other
// source, the initial attitude dispersion (level 5 deg, azimuth 90 deg), alone gives no
// error at all.
BOOST_AUTO_TEST_CASE(bias_only_static_level_budget_is_analytic) {
  json d = test::all_error_terms_off("bias_only");
  d["accelerometer"]["bias_ug"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 20.0}};
  d["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 20.0}};
  d["schedule"] = {{"coarse", {{"preset", "static"}}}, {"fine", {{"preset", "static"}}}};
  d["coarse"] = {{"solver", "triad"}};
  d["claims"] = json::array();
  const Case c = parse_case(d, "bias_only");
  const auto sources = enabled_budget_sources(c);
  BOOST_TEST_REQUIRE(sources.size() == 2u);
  BudgetOptions opt;
  opt.runs = 300;
  opt.seed = 11;
  const json b = build_budget(c, opt);
  BOOST_TEST(b.at("monte_carlos").size() == 3u);  // full, bias alone, attitude alone
  check_arithmetic(b);
  const json& coarse = evaluation(b, "coarse");
  BOOST_TEST(coarse.at("at") == "coarse_window_end");
  BOOST_TEST(coarse.at("t_s").get<double>() == 10.0);
  const double g = c.gravity.magnitude(c.site);
  const double expect = 3.0 * 20.0 * u::micro_g / g / u::arcsec;  // 3 sigma_bias / g
  for (const char* axis : {"alpha", "gamma"}) {
    const json& ax = coarse.at("axes").at(axis);
    const json& bias = term_of(ax, "accelerometer_bias");
    BOOST_TEST(bias.at("share").get<double>() > 1.0 - 1e-9, axis);
    BOOST_TEST(term_of(ax, "initial_attitude").at("alone_three_sigma_arcsec").get<double>() <
                   1e-6 * expect,
               axis);
    const double lo = bias.at("alone_three_sigma_ci95_arcsec").at(0).get<double>();
    const double hi = bias.at("alone_three_sigma_ci95_arcsec").at(1).get<double>();
    BOOST_TEST_MESSAGE(axis << ": bias alone 3sigma "
                            << bias.at("alone_three_sigma_arcsec").get<double>() << "\" [" << lo
                            << ", " << hi << "], expected 3 sigma/g = " << expect << "\"");
    BOOST_TEST(lo <= expect);
    BOOST_TEST(expect <= hi);
    // The same within the full run's interval (the attitude only turns the bias).
    const double flo = ax.at("full").at("three_sigma_ci95_arcsec").at(0).get<double>();
    const double fhi = ax.at("full").at("three_sigma_ci95_arcsec").at(1).get<double>();
    BOOST_TEST(flo <= expect);
    BOOST_TEST(expect <= fhi);
    BOOST_TEST(ax.at("linear").get<bool>(), axis);
  }
  // The covariance budget of the same case: at the coarse window end the linear
  // covariance analysis gives the closed form, 3 sigma_bias / g, for the bias alone on
  // both level axes (and, the bias being isotropic, for the full case over the dispersed
  // attitudes), and the Monte Carlo's bias-alone 3 sigma holds it within its 95 % interval.
  // In the fine phase the level error is no longer exactly -bias/g (the filter's
  // corrections through the Earth-rate coupling change alpha by about 1 % in 10 s): there
  // the analysis' number lies within the Monte Carlo's interval.
  check_covariance_arithmetic(b);
  const json& cb = b.at("covariance_budget");
  BOOST_TEST(cb.at("linear_covariance").at("alone_attitudes") == "centre");
  for (const json& e : cb.at("comparison"))
    for (const char* axis : {"alpha", "gamma"}) {
      const json& ax = e.at("axes").at(axis);
      for (const json& r : ax.at("sources")) {
        const double lincov = get(r.at("lincov_alone_three_sigma_arcsec"));
        if (r.at("source") == "initial_attitude") {
          BOOST_TEST(r.at("lincov_alone_three_sigma_arcsec").is_null());
          continue;
        }
        BOOST_TEST(r.at("source") == "accelerometer_bias");
        BOOST_TEST_MESSAGE(e.at("phase")
                           << " " << axis << ": LinCov bias alone " << lincov << "\", Monte Carlo "
                           << r.at("monte_carlo_alone_three_sigma_arcsec") << " "
                           << r.at("monte_carlo_alone_three_sigma_ci95_arcsec") << ", expected "
                           << expect << "\"");
        const double lo = get(r.at("monte_carlo_alone_three_sigma_ci95_arcsec").at(0));
        const double hi = get(r.at("monte_carlo_alone_three_sigma_ci95_arcsec").at(1));
        BOOST_TEST(lo <= lincov);
        BOOST_TEST(lincov <= hi);
        BOOST_TEST(r.at("lincov_within_ci95").get<bool>(), e.at("phase") << " " << axis);
        BOOST_TEST(get(r.at("lincov_share")) == 1.0, boost::test_tools::tolerance(1e-9));
        if (e.at("phase") == "coarse")
          BOOST_TEST(lincov == expect, boost::test_tools::tolerance(1e-6));
      }
      if (e.at("phase") == "coarse")
        BOOST_TEST(get(ax.at("lincov_three_sigma_arcsec")) == expect,
                   boost::test_tools::tolerance(1e-6));
    }
}

// Two independent sources, accelerometer bias and drift bias (no noise, no attitude
// dispersion): the coarse level is the bias's, the coarse azimuth the drift's
// (3 sigma_eps / (Omega_ie cos L)), and the RSS check holds in the coarse phase and for
// the fine level. The fine azimuth is not linear in the two: the full run's 3 sigma
// exceeds the RSS of the sources alone, RSS / full 0.92 on average (0.86-1.02 over seeds
// 1-20, with either random-number scheme; an interaction of about 15 % of the variance),
// so the budget finds it "linear within sampling error" at 7 of those 20 seeds only.
// The interaction is of second order: the residual full - alone - alone of each run
// scales with the square of the error sizes (its RMS 6.9e-6 rad at these sigmas, 6.8e-8
// rad at 0.1x), so at 0.1x the fine azimuth is linear too (RSS / full 0.99999), and that
// is checked below. At 1x the ratio is required inside [0.75, 1.05] (measured 0.86-1.02):
// a source alone counted twice, lost, or the wrong source turned off would leave it.
BOOST_AUTO_TEST_CASE(drift_and_bias_budget_adds_up) {
  json d = test::all_error_terms_off("drift_bias");
  d["accelerometer"]["bias_ug"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 20.0}};
  d["gyro"]["drift_bias_deg_per_h"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 0.01}};
  d["initial_attitude"] = {{"level_half_range_deg", 0.0}, {"azimuth_half_range_deg", 0.0}};
  d["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 40.0}};
  d["coarse"] = {{"solver", "triad"}};
  d["claims"] = json::array();
  const Case c = parse_case(d, "drift_bias");
  BudgetOptions opt;
  opt.runs = 300;
  opt.seed = 5;
  const json b = build_budget(c, opt);
  BOOST_TEST(b.at("monte_carlos").size() == 3u);  // full and each alone (= all but the other)
  check_arithmetic(b);
  for (const json& e : b.at("evaluations"))
    for (const char* axis : {"alpha", "beta", "gamma"}) {
      const json& ax = e.at("axes").at(axis);
      BOOST_TEST_MESSAGE(e.at("phase") << " " << axis << ": RSS/full " << ax.at("rss_ratio"));
      if (e.at("phase") == "fine" && std::string(axis) == "beta") {
        BOOST_TEST(ax.at("rss_ratio").get<double>() > 0.75);
        BOOST_TEST(ax.at("rss_ratio").get<double>() < 1.05);
      } else
        BOOST_TEST(ax.at("linear").get<bool>(), e.at("phase") << " " << axis);
    }
  const json& coarse = evaluation(b, "coarse").at("axes");
  BOOST_TEST(term_of(coarse.at("alpha"), "accelerometer_bias").at("share").get<double>() > 0.999);
  BOOST_TEST(term_of(coarse.at("gamma"), "accelerometer_bias").at("share").get<double>() > 0.999);
  const json& az = term_of(coarse.at("beta"), "gyro_drift_bias");
  BOOST_TEST(az.at("share").get<double>() > 0.999);
  const double expect =
      3.0 * 0.01 * u::deg_per_h / (kOmegaIe * std::cos(c.site.latitude_rad)) / u::arcsec;
  BOOST_TEST_MESSAGE("coarse azimuth, drift alone: " << az.at("alone_three_sigma_arcsec")
                                                     << "\", expected " << expect << "\"");
  BOOST_TEST(az.at("alone_three_sigma_ci95_arcsec").at(0).get<double>() <= expect);
  BOOST_TEST(expect <= az.at("alone_three_sigma_ci95_arcsec").at(1).get<double>());
  {
    // The same two sources at 0.1x their sigmas: the second-order interaction 100x smaller
    // relative to the first-order terms, every axis of both phases linear.
    json d01 = d;
    d01["accelerometer"]["bias_ug"]["sigma"] = 2.0;
    d01["gyro"]["drift_bias_deg_per_h"]["sigma"] = 0.001;
    const json b01 = build_budget(parse_case(d01, "drift_bias_small"), opt);
    for (const json& e : b01.at("evaluations"))
      for (const char* axis : {"alpha", "beta", "gamma"}) {
        const json& ax = e.at("axes").at(axis);
        BOOST_TEST_MESSAGE("0.1x: " << e.at("phase") << " " << axis << ": RSS/full "
                                    << ax.at("rss_ratio"));
        BOOST_TEST(ax.at("linear").get<bool>(), "0.1x: " << e.at("phase") << " " << axis);
      }
  }
  // With two sources, all but one is the other alone: the same Monte Carlo, the same numbers.
  for (const char* axis : {"alpha", "beta", "gamma"}) {
    const json& ax = coarse.at(axis);
    BOOST_TEST(term_of(ax, "accelerometer_bias").at("all_but_three_sigma_arcsec") ==
               term_of(ax, "gyro_drift_bias").at("alone_three_sigma_arcsec"));
  }
}

// The budget is the same at any thread count, and it evaluates at the claim times: a
// coarse claim inside the window on the history, a fine claim before the end on the
// fine envelopes.
BOOST_AUTO_TEST_CASE(same_budget_at_any_thread_count_at_the_claim_times) {
  json d = all_terms_on();
  d["claims"] = {{{"id", "early_level"},
                  {"phase", "coarse"},
                  {"quantity", "level"},
                  {"bound_arcsec", 100.0},
                  {"by_time_s", 5.0}},
                 {{"id", "fine_az"},
                  {"phase", "fine"},
                  {"quantity", "azimuth"},
                  {"bound_arcsec", 100.0},
                  {"by_time_s", 15.0}},
                 {{"id", "fine_level"},
                  {"phase", "fine"},
                  {"quantity", "level"},
                  {"bound_arcsec", 100.0},
                  {"by_time_s", 15.5}}};
  const Case c = parse_case(d, "claims");
  BudgetOptions opt;
  opt.runs = 40;  // three blocks of kStatsBlockRuns: two threads share them
  opt.threads = 1;
  const json one = build_budget(c, opt);
  opt.threads = 2;
  const json two = build_budget(c, opt);
  BOOST_TEST(numbers_only(one) == numbers_only(two));
  BOOST_TEST(two.at("performance").at("threads") == 2);
  BOOST_TEST(one.at("monte_carlos").size() == 1u + 2u * budget_source_table().size());
  const json& ev = one.at("evaluations");
  BOOST_TEST_REQUIRE(ev.size() == 2u);  // both fine claims at the same filter epoch (15 s)
  BOOST_TEST(ev[0].at("phase") == "coarse");
  BOOST_TEST(ev[0].at("at") == "coarse_history_epoch");
  BOOST_TEST(ev[0].at("t_s").get<double>() == 5.0);
  BOOST_TEST(ev[0].at("claims") == json({"early_level"}));
  BOOST_TEST(ev[1].at("at") == "fine_epoch");
  BOOST_TEST(ev[1].at("t_s").get<double>() == 15.0);
  BOOST_TEST(ev[1].at("claims") == json({"fine_az", "fine_level"}));
  BOOST_TEST(one.at("tuning").at("pinned") == true);
  // The covariance budget: the filter's at the fine evaluation only (15 s), the linear
  // covariance analysis at both, every term of the full error model adding up.
  check_covariance_arithmetic(one);
  const json& cb = one.at("covariance_budget");
  BOOST_TEST_REQUIRE(cb.at("evaluations").size() == 1u);
  BOOST_TEST(cb.at("evaluations").at(0).at("t_s").get<double>() == 15.0);
  BOOST_TEST(cb.at("linear_covariance").at("evaluations").at(0).at("t_s").get<double>() == 5.0);
  BOOST_TEST(cb.at("comparison")
                 .at(0)
                 .at("axes")
                 .at("beta")
                 .at("filter_three_sigma_arcsec")
                 .is_null());  // no filter in the coarse phase
  // Every enabled source is beside the Monte Carlo's alone run; the filter's belief exists
  // for the four sources the 9-state model has.
  const json& rows = cb.at("comparison").at(1).at("axes").at("alpha").at("sources");
  BOOST_TEST(rows.size() == budget_source_table().size());
  int believed = 0;
  for (const json& r : rows) {
    BOOST_TEST(r.at("monte_carlo_alone_three_sigma_arcsec") ==
               term_of(ev[1].at("axes").at("alpha"), r.at("source").get<std::string>())
                   .at("alone_three_sigma_arcsec"));
    believed += r.at("filter_three_sigma_arcsec").is_number() ? 1 : 0;
  }
  BOOST_TEST(believed == 4);
}

// budget.csv: a header and one row per evaluation, axis and source, its numbers those of
// budget.json.
BOOST_AUTO_TEST_CASE(csv_rows_are_the_documents) {
  json d = test::all_error_terms_off("csv");
  d["accelerometer"]["bias_ug"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 20.0}};
  d["gyro"]["drift_bias_deg_per_h"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 0.01}};
  d["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 20.0}};
  d["claims"] = json::array();
  const Case c = parse_case(d, "csv");
  BudgetOptions opt;
  opt.runs = 8;
  const json b = build_budget(c, opt);
  std::istringstream in(budget_csv(b));
  std::string line;
  std::getline(in, line);
  BOOST_TEST(line.rfind("phase,t_s,axis,source,alone_three_sigma_arcsec,share,", 0) == 0u);
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  const std::size_t n = b.at("sources").size();
  BOOST_TEST(n == 3u);  // bias, drift, initial attitude
  BOOST_TEST_REQUIRE(rows.size() == b.at("evaluations").size() * 3 * n);
  // First row: the first evaluation, alpha, the first source.
  std::istringstream r(rows[0]);
  std::vector<std::string> f;
  for (std::string x; std::getline(r, x, ',');) f.push_back(x);
  BOOST_TEST_REQUIRE(f.size() == 20u);
  const json& t = b.at("evaluations").at(0).at("axes").at("alpha").at("terms").at(0);
  BOOST_TEST(f[0] == b.at("evaluations").at(0).at("phase").get<std::string>());
  BOOST_TEST(f[2] == "alpha");
  BOOST_TEST(f[3] == t.at("source").get<std::string>());
  BOOST_TEST(std::stod(f[4]) == t.at("alone_three_sigma_arcsec").get<double>(),
             boost::test_tools::tolerance(1e-9));
  BOOST_TEST(std::stod(f[5]) == t.at("share").get<double>(), boost::test_tools::tolerance(1e-9));
  // The covariance columns: the comparison's numbers for the same epoch, axis and source.
  const json& cmp = b.at("covariance_budget").at("comparison").at(0).at("axes").at("alpha");
  const json& row = cmp.at("sources").at(0);
  BOOST_TEST(row.at("source") == t.at("source"));
  BOOST_TEST(std::stod(f[15]) == row.at("lincov_alone_three_sigma_arcsec").get<double>(),
             boost::test_tools::tolerance(1e-9));
  BOOST_TEST(std::stod(f[16]) == row.at("lincov_share").get<double>(),
             boost::test_tools::tolerance(1e-9));
  BOOST_TEST(f[17] == "nan");  // the first evaluation is the coarse one: no filter
  BOOST_TEST(std::stod(f[18]) == cmp.at("lincov_three_sigma_arcsec").get<double>(),
             boost::test_tools::tolerance(1e-9));
  BOOST_TEST(f[19] == "nan");
}

bool has_key(const std::string& html, const std::string& ptr) {
  return html.find("data-key=\"" + ptr + "\"") != std::string::npos;
}

/// The budget page of document b (budget.json written to a scratch folder, pages built
/// without plots): its index.html.
std::string budget_page_html(const json& b) {
  test::TempDir dir;
  ReportOptions ro;
  ro.plots = false;
  std::ofstream(dir.path / "budget.json") << b.dump();
  build_budget_pages(dir.path, ro);
  return test::slurp(dir.path / "index.html");
}

// The pages render the covariance budget a budget has (the filter's terms, the
// comparison of the Monte Carlo, the linear covariance analysis and the filter's belief,
// each number with its pointer), one of the documented shape beside the Monte Carlo's
// full 3-sigma at the same epoch, and say so when it is null.
BOOST_AUTO_TEST_CASE(pages_render_a_covariance_budget_when_present) {
  json d = test::all_error_terms_off("pages");
  d["accelerometer"]["bias_ug"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 20.0}};
  d["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 20.0}};
  d["claims"] = json::array();
  BudgetOptions opt;
  opt.runs = 4;
  json b = build_budget(parse_case(d, "pages"), opt);
  {
    const std::string html = budget_page_html(b);
    const std::string cb = "/covariance_budget";
    BOOST_TEST(has_key(html, cb + "/method"));
    BOOST_TEST(has_key(html, cb + "/evaluations/0/axes/beta/terms/0/three_sigma_arcsec"));
    BOOST_TEST(has_key(html, cb + "/evaluations/0/axes/alpha/terms/6/share"));  // R
    BOOST_TEST(has_key(html, cb + "/evaluations/0/axes/gamma/total_three_sigma_arcsec"));
    // The comparison: coarse (0) and fine (1), per source and in total.
    const std::string c1 = cb + "/comparison/1/axes/alpha";
    BOOST_TEST(has_key(html, cb + "/comparison/0/axes/gamma/sources/0/"
                                  "lincov_alone_three_sigma_arcsec"));
    BOOST_TEST(has_key(html, c1 + "/sources/0/monte_carlo_alone_three_sigma_arcsec"));
    BOOST_TEST(has_key(html, c1 + "/sources/0/monte_carlo_alone_three_sigma_ci95_arcsec/1"));
    BOOST_TEST(has_key(html, c1 + "/sources/0/lincov_share"));
    BOOST_TEST(has_key(html, c1 + "/sources/0/filter_three_sigma_arcsec"));
    BOOST_TEST(has_key(html, c1 + "/lincov_three_sigma_arcsec"));
    BOOST_TEST(has_key(html, c1 + "/filter_three_sigma_arcsec"));
    BOOST_TEST(has_key(html, c1 + "/filter_over_monte_carlo"));
    BOOST_TEST(html.find("Monte Carlo, linear covariance analysis and the filter") !=
               std::string::npos);
    BOOST_TEST(html.find("/covariance_budget is null") == std::string::npos);
  }
  b["covariance_budget"] = nullptr;
  BOOST_TEST(budget_page_html(b).find("/covariance_budget is null") != std::string::npos);
  // A covariance budget of the documented shape at the fine evaluation's epoch.
  const json& fine = evaluation(b, "fine");
  b["covariance_budget"] = {{"method", "test: the filter's P split by P0, Q and R"},
                            {"evaluations",
                             {{{"phase", "fine"},
                               {"t_s", fine.at("t_s")},
                               {"axes",
                                {{"beta",
                                  {{"total_three_sigma_arcsec", 12.5},
                                   {"terms",
                                    {{{"id", "P0_azimuth"},
                                      {"title", "P0 azimuth"},
                                      {"three_sigma_arcsec", 12.0},
                                      {"share", 0.9216}},
                                     {{"id", "R"},
                                      {"title", "R"},
                                      {"three_sigma_arcsec", 3.5},
                                      {"share", 0.0784}}}}}}}}}}}};
  const std::string html = budget_page_html(b);
  BOOST_TEST((html.find("test: the filter&#39;s P split") != std::string::npos ||
              html.find("test: the filter's P split") != std::string::npos));
  BOOST_TEST(html.find("data-key=\"/covariance_budget/evaluations/0/axes/beta/terms/1/"
                       "three_sigma_arcsec\"") != std::string::npos);
  BOOST_TEST(html.find("data-key=\"/covariance_budget/evaluations/0/axes/beta/"
                       "total_three_sigma_arcsec\"") != std::string::npos);
  // Beside it, the Monte Carlo's full 3-sigma of the same epoch.
  BOOST_TEST(html.find("Monte Carlo full") != std::string::npos);
  BOOST_TEST(html.find("/covariance_budget is null") == std::string::npos);
}

// --keep: a source kept on in every run is a condition, not budgeted: with the initial
// attitude kept, the bias-only case has one source, whose alone run is the full run
// itself (the same numbers), over the dispersed attitudes. A kept id that is not a source
// or not enabled is bad input naming --keep; keeping every source leaves nothing.
BOOST_AUTO_TEST_CASE(kept_sources_are_conditions_not_sources) {
  json d = test::all_error_terms_off("keep");
  d["accelerometer"]["bias_ug"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 20.0}};
  d["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 20.0}};
  d["claims"] = json::array();
  const Case c = parse_case(d, "keep.json");
  BudgetOptions opt;
  opt.runs = 20;
  opt.keep = {"initial_attitude"};
  const json b = build_budget(c, opt);
  BOOST_TEST_REQUIRE(b.at("sources").size() == 1u);
  BOOST_TEST(b.at("sources").at(0).at("id") == "accelerometer_bias");
  BOOST_TEST(b.at("kept_sources").size() == 1u);
  BOOST_TEST(b.at("kept_sources").at(0).at("id") == "initial_attitude");
  BOOST_TEST(b.at("monte_carlos").size() == 2u);  // full (= bias alone), none
  for (const json& e : b.at("evaluations"))
    for (const char* axis : {"alpha", "beta", "gamma"}) {
      const json& ax = e.at("axes").at(axis);
      BOOST_TEST(term_of(ax, "accelerometer_bias").at("alone_three_sigma_arcsec") ==
                 ax.at("full").at("three_sigma_arcsec"));
    }
  // The bias alone with the attitude kept differs from the bias alone at the centre
  // attitude (the attitude is on in the first, off in the second).
  opt.keep.clear();
  const json centre = build_budget(c, opt);
  BOOST_TEST(term_of(evaluation(centre, "coarse").at("axes").at("gamma"), "accelerometer_bias")
                 .at("alone_three_sigma_arcsec") !=
             term_of(evaluation(b, "coarse").at("axes").at("gamma"), "accelerometer_bias")
                 .at("alone_three_sigma_arcsec"));
  auto refused = [&](std::vector<std::string> keep, const std::string& message) {
    try {
      budget_sources(c, keep, "keep.json");
      BOOST_ERROR("no error for " << message);
    } catch (const InputError& e) {
      BOOST_TEST(std::string(e.what()).find(message) != std::string::npos, e.what());
    }
  };
  refused({"no_such"}, "--keep: 'no_such' is not an error source (one of: accelerometer_bias,");
  refused({"gyro_noise"}, "--keep: 'gyro_noise' is not enabled in keep.json");
  refused({"initial_attitude", "accelerometer_bias"},
          "keep.json: /accelerometer, /gyro, /initial_attitude: no error source is enabled "
          "besides the ones kept on (--keep)");
}

// A case the covariance analyses cannot linearise (period-mean accelerometer samples) has a
// budget all the same: /covariance_budget records why, for the filter's budget and the
// linear covariance analysis, the comparison keeps the Monte Carlo's numbers, and the
// page shows the reasons.
BOOST_AUTO_TEST_CASE(a_case_the_covariance_cannot_linearise_records_why) {
  json d = test::all_error_terms_off("period_mean");
  d["accelerometer"]["bias_ug"] = {{"enabled", true}, {"mean", 0.0}, {"sigma", 20.0}};
  d["accelerometer"]["sample"] = "period_mean";
  d["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 20.0}};
  d["claims"] = json::array();
  BudgetOptions opt;
  opt.runs = 4;
  std::vector<std::string> progress;
  opt.covariance_progress = [&](const std::string& label, double wall_s) {
    progress.push_back(label);
    BOOST_TEST(wall_s >= 0.0);
  };
  const json b = build_budget(parse_case(d, "period_mean"), opt);
  BOOST_TEST(progress.size() == 3u);  // the filter's budget, the analysis, both
  const json& cb = b.at("covariance_budget");
  BOOST_TEST(cb.at("available") == false);
  BOOST_TEST(cb.at("reason").get<std::string>().find("period_mean") != std::string::npos,
             cb.at("reason"));
  BOOST_TEST(cb.at("evaluations").empty());
  const json& lc = cb.at("linear_covariance");
  BOOST_TEST(lc.at("available") == false);
  BOOST_TEST(lc.at("reason").get<std::string>().find("period_mean") != std::string::npos);
  BOOST_TEST(lc.at("evaluations").empty());
  BOOST_TEST_REQUIRE(cb.at("comparison").size() == b.at("evaluations").size());
  const json& ax = cb.at("comparison").at(0).at("axes").at("alpha");
  BOOST_TEST(ax.at("monte_carlo_three_sigma_arcsec") ==
             b.at("evaluations").at(0).at("axes").at("alpha").at("full").at("three_sigma_arcsec"));
  BOOST_TEST(ax.at("lincov_three_sigma_arcsec").is_null());
  const std::string html = budget_page_html(b);
  BOOST_TEST(has_key(html, "/covariance_budget/reason"));
  BOOST_TEST(has_key(html, "/covariance_budget/linear_covariance/reason"));
  BOOST_TEST(html.find("not available") != std::string::npos);
}
