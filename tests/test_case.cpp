// Unit tests of src/case.hpp: defaults, unit conversion, validation, schedules.
#define BOOST_TEST_MODULE case
#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "case.hpp"
#include "case_ranges.hpp"
#include "support/cases.hpp"
#include "units.hpp"

using namespace platalign;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

json minimal() {
  return json::parse(R"({"name":"x","site":{"latitude_deg":28.2,"longitude_deg":112.9}})");
}

/// minimal() with `patch` merged in (RFC 7386 merge patch).
json with(const json& patch) {
  json d = minimal();
  d.merge_patch(patch);
  return d;
}

// Unit conversion is one multiplication of the decimal literal: <= 2 ulp.
constexpr double kConv = 4e-16;
bool rel_close(double a, double b, double rtol = kConv) {
  return std::abs(a - b) <= rtol * std::max(std::abs(a), std::abs(b));
}

/// Parse must throw CaseError whose message contains every fragment.
void expect_rejected(const json& doc, const std::vector<std::string>& fragments) {
  try {
    (void)parse_case(doc, "doc.json");
    BOOST_ERROR("accepted an invalid case: " << doc.dump());
  } catch (const CaseError& e) {
    const std::string msg = e.what();
    BOOST_TEST_MESSAGE("rejected: " << msg);
    BOOST_TEST(msg.find("doc.json") != std::string::npos, msg);
    for (const auto& f : fragments)
      BOOST_TEST(msg.find(f) != std::string::npos, "'" << f << "' not in: " << msg);
  }
}

fs::path temp_file(const std::string& stem, const std::string& content) {
  const fs::path p =
      fs::temp_directory_path() / (stem + "_" + std::to_string(::getpid()) + ".json");
  std::ofstream(p) << content;
  return p;
}

}  // namespace

BOOST_AUTO_TEST_CASE(minimal_case_gets_defaults_in_SI) {
  const Case c = parse_case(minimal(), "min");
  namespace u = units;
  BOOST_TEST(c.name == "x");
  BOOST_TEST(rel_close(c.site.latitude_rad, 28.2 * u::pi / 180.0));
  BOOST_TEST(rel_close(c.site.longitude_rad, 112.9 * u::pi / 180.0));
  BOOST_TEST(c.site.height_m == 0.0);
  BOOST_TEST((c.gravity.kind == GravityModel::Kind::kWgs84Somigliana));
  // Timing.
  BOOST_TEST(c.timing.torque_period_s == 0.1);
  BOOST_TEST(c.timing.filter_period_s == 1.0);
  BOOST_TEST(c.timing.coarse_duration_s == 10.0);
  BOOST_TEST(c.timing.total_duration_s == 480.0);
  BOOST_TEST(c.torque_periods() == 4800);
  BOOST_TEST(c.coarse_periods() == 100);
  BOOST_TEST(c.periods_per_filter() == 10);
  BOOST_TEST(c.filter_epochs() == 470);
  BOOST_TEST(c.commands.size() == 4800u);
  // Accelerometer: noise 0.1 ug, bias sigma 50/3 ug (3 sigma = 50 ug), enabled.
  const double ug = 1e-6 * 9.80665;
  BOOST_TEST(c.accelerometer.noise_enabled);
  BOOST_TEST(rel_close(c.accelerometer.noise_sigma_mps2, 0.1 * ug));
  BOOST_TEST(rel_close(c.accelerometer.noise_sigma_mps2, 0.1 * u::micro_g));
  BOOST_TEST(c.accelerometer.bias.enabled);
  for (int i = 0; i < 3; ++i) {
    BOOST_TEST(rel_close(c.accelerometer.bias.sigma(i), 50.0 / 3.0 * ug));
    BOOST_TEST(c.accelerometer.bias.mean(i) == 0.0);
  }
  BOOST_TEST(!c.accelerometer.scale_factor.enabled);
  BOOST_TEST(!c.accelerometer.misalignment.enabled);
  BOOST_TEST((c.accelerometer.sample == SampleKind::kInstantaneous));
  // Gyro: drift sigma 0.01/3 deg/h (3 sigma = 0.01 deg/h), noise 0.001 deg/h.
  const double deg_per_h = u::pi / 180.0 / 3600.0;
  BOOST_TEST(c.gyro.drift_bias.enabled);
  for (int i = 0; i < 3; ++i)
    BOOST_TEST(rel_close(c.gyro.drift_bias.sigma(i), 0.01 / 3.0 * deg_per_h, 1e-15));
  BOOST_TEST(rel_close(c.gyro.noise_sigma_rad_per_s, 0.001 * deg_per_h, 1e-15));
  BOOST_TEST(!c.gyro.g_sensitive.enabled);
  BOOST_TEST(!c.gyro.cross_terms.enabled);
  // Fine: P0, Q, R from the sensors (tests/test_tuning.cpp has the derivation).
  for (const TuningEntry& e : c.tuning) BOOST_TEST(e.from_sensors, e.key);
  BOOST_TEST(c.tuning.size() == 12u);
  BOOST_TEST(rel_close(c.fine.R_sigma_mps2, 0.1 * ug));
  BOOST_TEST(rel_close(c.fine.Q_gyro_noise_sigma_rad_per_s, 0.001 * deg_per_h, 1e-15));
  BOOST_TEST(c.fine.feedback_sign == 1);
  // Coarse, truth, Monte Carlo.
  BOOST_TEST(c.coarse.solver == "optimal");
  BOOST_TEST(c.coarse.epoch_a_s < 0.0);
  BOOST_TEST(rel_close(c.coarse.min_separation_rad, 2.0 * u::pi / 180.0 / 3600.0, 1e-15));
  BOOST_TEST((c.truth.integrator == TruthIntegrator::kFactored));
  BOOST_TEST(c.truth.rtol == 1e-12);
  BOOST_TEST(c.truth.atol_rad == 1e-14);
  BOOST_TEST(c.monte_carlo.seed == 1u);
  BOOST_TEST(c.monte_carlo.runs == 1000);
  // No requirements, no reference: no claims (the paper's are not the default).
  BOOST_TEST(c.claims.empty());
  BOOST_TEST((c.reference == Reference::kNone));
  BOOST_TEST((c.claims_from == ClaimsFrom::kNone));
  BOOST_TEST(!c.requirements.accept_inconsistent_filter);
  // Echo keeps the merged document in file units.
  BOOST_TEST(c.echo.at("name") == "x");
  BOOST_TEST(c.echo.at("timing").at("torque_period_s") == 0.1);
  BOOST_TEST(case_defaults().at("name").is_null());  // required fields stay null in defaults
}

BOOST_AUTO_TEST_CASE(scalar_broadcast_and_units) {
  const json patch = {{"accelerometer", {{"bias_ug", {{"mean", 10.0}, {"sigma", 0}}}}},
                      {"gyro",
                       {{"drift_bias_deg_per_h", {{"mean", json::array({0.01, 0.02, -0.03})}}},
                        {"torquer_scale_factor_ppm", {{"enabled", true}, {"mean", 100.0}}}}},
                      {"fine", {{"P0", {{"drift_sigma_deg_per_h", 0.02}}}}}};
  const Case c = parse_case(with(patch), "b");
  const double ug = 1e-6 * 9.80665, dph = units::pi / 180.0 / 3600.0;
  for (int i = 0; i < 3; ++i) {
    BOOST_TEST(rel_close(c.accelerometer.bias.mean(i), 10.0 * ug));  // scalar broadcast
    BOOST_TEST(c.accelerometer.bias.sigma(i) == 0.0);                // integer 0 broadcast
    BOOST_TEST(rel_close(c.gyro.torquer_scale_factor.mean(i), 100e-6));
    BOOST_TEST(rel_close(c.fine.P0_drift_sigma_rad_per_s(i), 0.02 * dph, 1e-15));
  }
  BOOST_TEST(rel_close(c.gyro.drift_bias.mean(0), 0.01 * dph, 1e-15));
  BOOST_TEST(rel_close(c.gyro.drift_bias.mean(1), 0.02 * dph, 1e-15));
  BOOST_TEST(rel_close(c.gyro.drift_bias.mean(2), -0.03 * dph, 1e-15));
  BOOST_TEST(c.gyro.torquer_scale_factor.enabled);
  // Arrays in the echo after broadcast.
  BOOST_TEST(c.echo.at("accelerometer").at("bias_ug").at("mean").size() == 3u);
}

BOOST_AUTO_TEST_CASE(rejections_name_the_key_path) {
  // Unknown keys.
  expect_rejected(with({{"nme", "y"}}), {"/nme", "unknown key"});
  expect_rejected(json::parse(R"({"name":"x","site":{"latitud_deg":28.2,"longitude_deg":112.9}})"),
                  {"/site/latitud_deg", "unknown key"});
  expect_rejected(with({{"gyro", {{"noise", {{"sigma_deg_per_hour", 1.0}}}}}}),
                  {"/gyro/noise/sigma_deg_per_hour"});
  // Wrong types.
  expect_rejected(with({{"site", {{"latitude_deg", "28.2"}}}}), {"/site/latitude_deg", "number"});
  expect_rejected(with({{"site", {{"height_m", "0"}}}}), {"/site/height_m", "number"});
  expect_rejected(with({{"accelerometer", {{"noise", {{"enabled", 1}}}}}}),
                  {"/accelerometer/noise/enabled"});
  expect_rejected(with({{"timing", {{"torque_period_s", true}}}}), {"/timing/torque_period_s"});
  expect_rejected(with({{"accelerometer", {{"bias_ug", {{"mean", json::array({1, 2})}}}}}}),
                  {"/accelerometer/bias_ug/mean"});
  expect_rejected(with({{"accelerometer", {{"bias_ug", {{"mean", json::array({1, "a", 2})}}}}}}),
                  {"/accelerometer/bias_ug/mean/1"});
  expect_rejected(with({{"monte_carlo", {{"runs", 10.5}}}}), {"/monte_carlo/runs", "integer"});
  // Missing required fields.
  expect_rejected(json::parse(R"({"site":{"latitude_deg":28.2,"longitude_deg":112.9}})"),
                  {"/name", "missing"});
  expect_rejected(json::parse(R"({"name":"x","site":{"longitude_deg":112.9}})"),
                  {"/site/latitude_deg", "missing"});
  expect_rejected(json::parse(R"({"name":"x","site":{"latitude_deg":28.2}})"),
                  {"/site/longitude_deg", "missing"});
  expect_rejected(with({{"name", "a b"}}), {"/name"});
  // Out of range.
  expect_rejected(with({{"site", {{"latitude_deg", 91.0}}}}), {"/site/latitude_deg"});
  expect_rejected(with({{"site", {{"latitude_deg", 90.0}}}}), {"/site/latitude_deg", "pole"});
  expect_rejected(with({{"site", {{"latitude_deg", -90.0}}}}), {"/site/latitude_deg"});
  expect_rejected(with({{"timing", {{"torque_period_s", 0.0}}}}), {"/timing/torque_period_s"});
  expect_rejected(with({{"timing", {{"torque_period_s", -0.1}}}}), {"/timing/torque_period_s"});
  expect_rejected(with({{"timing", {{"filter_period_s", 0.25}}}}),
                  {"/timing/filter_period_s", "multiple"});
  expect_rejected(with({{"timing", {{"total_duration_s", 480.5}}}}), {"/timing/total_duration_s"});
  expect_rejected(with({{"timing", {{"total_duration_s", 10.0}}}}), {"/timing/total_duration_s"});
  // The paper's 480-s claim beyond a shorter paper-reference run is named under /reference.
  expect_rejected(with({{"reference", "paper"}, {"timing", {{"total_duration_s", 100.0}}}}),
                  {"/reference", "fine_level", "480 s", "beyond the end of the run (100 s)"});
  expect_rejected(with({{"reference", "Paper"}}), {"/reference", "Paper"});
  expect_rejected(with({{"reference", true}}), {"/reference", "expected a string"});
  expect_rejected(with({{"monte_carlo", {{"runs", 0}}}}), {"/monte_carlo/runs"});
  expect_rejected(with({{"monte_carlo", {{"runs", -1}}}}), {"/monte_carlo/runs"});
  expect_rejected(with({{"monte_carlo", {{"seed", -3}}}}), {"/monte_carlo/seed"});
  expect_rejected(with({{"coarse", {{"solver", "quest"}}}}), {"/coarse/solver", "quest"});
  expect_rejected(with({{"truth", {{"integrator", "rk4"}}}}), {"/truth/integrator"});
  expect_rejected(with({{"accelerometer", {{"noise", {{"sigma_ug", -0.1}}}}}}),
                  {"/accelerometer/noise/sigma_ug"});
  expect_rejected(with({{"accelerometer", {{"bias_ug", {{"sigma", -1.0}}}}}}),
                  {"/accelerometer/bias_ug/sigma/0"});
  expect_rejected(with({{"fine", {{"feedback_sign", 0}}}}), {"/fine/feedback_sign"});
  // Schedules.
  expect_rejected(
      with({{"schedule",
             {{"fine",
               {{"preset", "segments"},
                {"segments",
                 json::array(
                     {{{"duration_s", 0.25}, {"rate_deg_per_s", 1.0}, {"axis", "x"}}})}}}}}}),
      {"/schedule/fine/segments/0/duration_s", "multiple"});
  expect_rejected(with({{"schedule", {{"fine", {{"preset", "spin"}}}}}}),
                  {"/schedule/fine/preset", "spin"});
  expect_rejected(
      with({{"schedule",
             {{"fine", {{"preset", "single_axis"}, {"axis", "w"}, {"rate_deg_per_s", 6}}}}}}),
      {"/schedule/fine/axis"});
  expect_rejected(
      with({{"schedule",
             {{"fine",
               {{"preset", "single_axis"}, {"axis", "y"}, {"rate_deg_per_s", 6}, {"extra", 1}}}}}}),
      {"/schedule/fine/extra", "unknown key"});
  expect_rejected(with({{"schedule",
                         {{"coarse",
                           {{"preset", "multi_axis"},
                            {"axes", json::array({"x"})},
                            {"rate_deg_per_s", 6},
                            {"segment_s", 0.15}}}}}}),
                  {"/schedule/coarse/segment_s"});
  expect_rejected(with({{"schedule",
                         {{"fine",
                           {{"preset", "single_axis"},
                            {"axis", json::array({0, 0, 0})},
                            {"rate_deg_per_s", 6}}}}}}),
                  {"/schedule/fine/axis"});
}

BOOST_AUTO_TEST_CASE(load_case_file_errors) {
  // Malformed JSON: the message names the file.
  const fs::path bad = temp_file("platalign_bad_case", "{\"name\": \"x\", \"site\": {");
  try {
    (void)load_case(bad.string());
    BOOST_ERROR("malformed JSON accepted");
  } catch (const CaseError& e) {
    const std::string msg = e.what();
    BOOST_TEST(msg.find(bad.string()) != std::string::npos, msg);
    BOOST_TEST(msg.find("malformed") != std::string::npos, msg);
  }
  fs::remove(bad);
  // Invalid content in a good file: the file name and key path.
  const fs::path inv =
      temp_file("platalign_inv_case",
                R"({"name":"x","site":{"latitude_deg":28.2,"longitude_deg":112.9,"hieght_m":1}})");
  try {
    (void)load_case(inv.string());
    BOOST_ERROR("unknown key accepted");
  } catch (const CaseError& e) {
    const std::string msg = e.what();
    BOOST_TEST(msg.find(inv.string()) != std::string::npos, msg);
    BOOST_TEST(msg.find("/site/hieght_m") != std::string::npos, msg);
  }
  fs::remove(inv);
  // A valid file loads.
  const fs::path ok = temp_file("platalign_ok_case", minimal().dump());
  BOOST_TEST(load_case(ok.string()).name == "x");
  fs::remove(ok);
  // Missing file.
  const std::string missing =
      (fs::temp_directory_path() / "platalign_no_such_case_file.json").string();
  try {
    (void)load_case(missing);
    BOOST_ERROR("nonexistent file accepted");
  } catch (const CaseError& e) {
    BOOST_TEST(std::string(e.what()).find(missing) != std::string::npos, e.what());
  }
}

BOOST_AUTO_TEST_CASE(shipped_cases_parse) {
  const fs::path dir = fs::path(PLATALIGN_SOURCE_DIR) / "cases";
  int n = 0;
  if (fs::is_directory(dir)) {
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.path().extension() != ".json") continue;
      ++n;
      BOOST_CHECK_NO_THROW((void)load_case(entry.path().string()));
    }
  }
  BOOST_TEST_MESSAGE("parsed " << n << " case file(s) in " << dir);
  BOOST_TEST(n >= 0);
}

BOOST_AUTO_TEST_CASE(single_axis_schedule_is_constant) {
  const Case c = parse_case(with({{"schedule",
                                   {{"fine",
                                     {{"preset", "single_axis"},
                                      {"axis", json::array({1, 1, 0})},
                                      {"rate_deg_per_s", 6.0}}}}}}),
                            "s");
  const Vec3 expect = 6.0 * units::pi / 180.0 * Vec3(1, 1, 0) / std::sqrt(2.0);  // axis normalised
  const int Kc = c.coarse_periods();
  for (int k = 1; k <= c.torque_periods(); ++k) {
    const Vec3 w = c.command_for_period(k);
    BOOST_TEST((c.commands[k - 1] - w).norm() == 0.0);
    if (k <= Kc) {
      BOOST_TEST(w.norm() == 0.0);  // default coarse window is static
    } else {
      BOOST_TEST((w - expect).norm() <= 1e-15 * expect.norm());  // rounding of normalise and scale
    }
  }
  // Default case: y axis, 6 deg/s.
  const Case d = parse_case(minimal(), "d");
  BOOST_TEST((d.command_for_period(d.coarse_periods() + 1) - Vec3(0, 6.0 * units::deg, 0)).norm() ==
             0.0);
  BOOST_TEST(d.command_for_period(d.torque_periods()).y() == 6.0 * units::deg);
}

BOOST_AUTO_TEST_CASE(multi_axis_schedule_cycles) {
  const Case c = parse_case(
      // The default fine claims fall at 480 s: a shorter run must drop them.
      with({{"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 40.0}}},
            {"claims", json::array()},
            {"schedule",
             {{"fine",
               {{"preset", "multi_axis"},
                {"axes", json::array({"x", "y", "z"})},
                {"rate_deg_per_s", 3.0},
                {"segment_s", 2.0}}}}}}),
      "m");
  const double rate = 3.0 * units::pi / 180.0;
  const int Kc = c.coarse_periods();
  const int per_seg = 20;  // 2 s / 0.1 s
  BOOST_TEST(c.torque_periods() == 400);
  for (int k = 1; k <= c.torque_periods(); ++k) {
    const Vec3 w = c.command_for_period(k);
    if (k <= Kc) {
      BOOST_TEST(w.norm() == 0.0);
      continue;
    }
    const int j = k - Kc - 1;            // 0-based fine period
    const int axis = (j / per_seg) % 3;  // x, y, z, x, y, z, ...
    Vec3 expect = Vec3::Zero();
    expect(axis) = rate;
    BOOST_TEST((w - expect).norm() <= 1e-15, "k=" << k);
  }
}

BOOST_AUTO_TEST_CASE(segments_schedule_and_static_coarse) {
  const json sched = {
      {"preset", "segments"},
      {"repeat", false},
      {"segments",
       json::array({{{"duration_s", 1.0}, {"rate_deg_per_s", json::array({1.0, -2.0, 0.5})}},
                    {{"duration_s", 0.5}, {"rate_deg_per_s", 4.0}, {"axis", "z"}}})}};
  const Case c = parse_case(with({{"timing", {{"total_duration_s", 20.0}}},
                                  {"claims", json::array()},
                                  {"schedule", {{"fine", sched}}}}),
                            "g");
  const double d = units::pi / 180.0;
  for (int k = 1; k <= c.torque_periods(); ++k) {
    const Vec3 w = c.command_for_period(k);
    const int j = k - c.coarse_periods() - 1;
    Vec3 expect = Vec3::Zero();
    if (j >= 0 && j < 10)
      expect = Vec3(1.0, -2.0, 0.5) * d;
    else if (j >= 10 && j < 15)
      expect = Vec3(0, 0, 4.0 * d);
    // j >= 15: a finished non-repeating schedule holds still.
    BOOST_TEST((w - expect).norm() <= 1e-15, "k=" << k);
  }
  // Schedule::command_at directly: repeating cycle of 1.5 s.
  Schedule s = c.fine_schedule;
  s.repeat = true;
  BOOST_TEST((s.command_at(1.5 + 0.25) - Vec3(1.0, -2.0, 0.5) * d).norm() <= 1e-15);
  BOOST_TEST((s.command_at(3.0 + 1.25) - Vec3(0, 0, 4.0 * d)).norm() <= 1e-15);
}

// ---------------------------------------------------------------------------------
// Plausible ranges (src/case_ranges.cpp): one table, enforced by the loader, documented.
// ---------------------------------------------------------------------------------

namespace {

/// A document that puts `v` at the field of `row` and the concrete key path it will be
/// reported under (a `*` row instantiated in the fine schedule or the first claim).
std::pair<json, std::string> doc_with(const FieldRange& row, const json& v) {
  const std::string f = row.field;
  json d = minimal();
  const json fine_claim = {{"id", "c"},
                           {"phase", "fine"},
                           {"quantity", "level"},
                           {"bound_arcsec", 5.0},
                           {"by_time_s", 480.0}};
  if (f == "/schedule/*/rate_deg_per_s") {
    d["schedule"]["fine"] = {{"preset", "single_axis"}, {"axis", "y"}, {"rate_deg_per_s", v}};
    return {d, "/schedule/fine/rate_deg_per_s"};
  }
  if (f == "/schedule/*/segment_s") {
    d["schedule"]["fine"] = {{"preset", "multi_axis"},
                             {"axes", json::array({"x", "y"})},
                             {"rate_deg_per_s", 6.0},
                             {"segment_s", v}};
    return {d, "/schedule/fine/segment_s"};
  }
  if (f == "/schedule/*/segments/*/duration_s") {
    d["schedule"]["fine"] = {
        {"preset", "segments"},
        {"segments", json::array({{{"duration_s", v}, {"rate_deg_per_s", 1.0}, {"axis", "x"}}})}};
    return {d, "/schedule/fine/segments/0/duration_s"};
  }
  if (f == "/schedule/*/segments/*/rate_deg_per_s") {
    d["schedule"]["coarse"] = {
        {"preset", "segments"},
        {"segments",
         json::array({{{"duration_s", 1.0}, {"rate_deg_per_s", json::array({0.0, v, 0.0})}}})}};
    return {d, "/schedule/coarse/segments/0/rate_deg_per_s/1"};
  }
  if (f.rfind("/claims/*/", 0) == 0) {
    json claim = fine_claim;
    claim[f.substr(10)] = v;
    d["claims"] = json::array({claim});
    return {d, "/claims/0/" + f.substr(10)};
  }
  BOOST_REQUIRE_MESSAGE(f.find('*') == std::string::npos, "no instance for " << f);
  // A noise sigma comes with its bandwidth (one form of the noise object).
  if (f == "/accelerometer/noise/sigma_ug" || f == "/accelerometer/noise/bandwidth_hz")
    d["accelerometer"]["noise"] = {{"sigma_ug", 0.1}, {"bandwidth_hz", 10.0}};
  if (f == "/gyro/noise/sigma_deg_per_h" || f == "/gyro/noise/bandwidth_hz")
    d["gyro"]["noise"] = {{"sigma_deg_per_h", 0.001}, {"bandwidth_hz", 10.0}};
  d[json::json_pointer(f)] = v;  // a vector field takes the number broadcast
  return {d, f};
}

json number_of(const FieldRange& row, double v) {
  return row.integer ? json(static_cast<long long>(v)) : json(v);
}

}  // namespace

// Every row of the table is enforced, just outside either bound, with the key path and
// the range in the message: no field can drift from its documented range.
BOOST_AUTO_TEST_CASE(every_field_range_of_the_table_is_enforced) {
  BOOST_TEST(case_ranges().size() >= 50u);
  for (const FieldRange& row : case_ranges()) {
    const double above = row.hi + std::max(1.0, std::abs(row.hi));
    const double below = row.lo_open ? row.lo : row.lo - std::max(1.0, std::abs(row.lo));
    for (const double v : {above, below}) {
      const auto [doc, path] = doc_with(row, number_of(row, v));
      expect_rejected(doc, {path, "must be in " + row.interval()});
    }
  }
}

// Absurd rates and errors are bad input (1e6 deg/s, 1e200 segments rates, huge biases).
BOOST_AUTO_TEST_CASE(absurd_rates_and_errors_are_bad_input) {
  expect_rejected(
      with({{"schedule",
             {{"fine", {{"preset", "single_axis"}, {"axis", "y"}, {"rate_deg_per_s", 1e6}}}}}}),
      {"/schedule/fine/rate_deg_per_s", "must be in (0, 1000] deg/s"});
  expect_rejected(
      with({{"schedule",
             {{"fine", {{"preset", "single_axis"}, {"axis", "y"}, {"rate_deg_per_s", 1e200}}}}}}),
      {"/schedule/fine/rate_deg_per_s"});
  for (const json& rate : {json(1e6), json(-1e6)})
    expect_rejected(
        with({{"schedule",
               {{"fine",
                 {{"preset", "segments"},
                  {"segments",
                   json::array(
                       {{{"duration_s", 1.0}, {"rate_deg_per_s", rate}, {"axis", "z"}}})}}}}}}),
        {"/schedule/fine/segments/0/rate_deg_per_s", "deg/s"});
  expect_rejected(
      with({{"schedule",
             {{"fine",
               {{"preset", "segments"},
                {"segments", json::array({{{"duration_s", 1.0},
                                           {"rate_deg_per_s", json::array({1e6, 0, 0})}}})}}}}}}),
      {"/schedule/fine/segments/0/rate_deg_per_s/0"});
  expect_rejected(with({{"gyro", {{"drift_bias_deg_per_h", {{"mean", 1e9}}}}}}),
                  {"/gyro/drift_bias_deg_per_h/mean/0", "deg/h"});
  expect_rejected(with({{"accelerometer", {{"misalignment_arcsec", {{"sigma", 1e7}}}}}}),
                  {"/accelerometer/misalignment_arcsec/sigma/0"});
  expect_rejected(with({{"truth", {{"max_steps", 0}}}}), {"/truth/max_steps"});
  // A dynamic rule still follows the table's range.
  expect_rejected(with({{"coarse", {{"epoch_a_s", 20.0}}}}),
                  {"/coarse/epoch_a_s", "coarse window"});
}

// An axis is a direction of any magnitude: one whose norm overflows or underflows is
// normalised through its largest component, never silently "no rotation".
BOOST_AUTO_TEST_CASE(axis_of_any_magnitude_is_a_direction) {
  auto fine_axis = [](const json& axis) {
    return with({{"schedule",
                  {{"fine", {{"preset", "single_axis"}, {"axis", axis}, {"rate_deg_per_s", 6}}}}}});
  };
  const double w = 6.0 * units::deg_per_s;
  const Case big = parse_case(fine_axis(json::array({1e308, 1e308, 1e308})), "big");
  const Vec3 wb = big.commands.back();
  BOOST_TEST((wb - Vec3::Constant(w / std::sqrt(3.0))).norm() <= 1e-15 * w, wb.transpose());
  const Case tiny = parse_case(fine_axis(json::array({1e-320, 0, 0})), "tiny");
  BOOST_TEST((tiny.commands.back() - Vec3(w, 0, 0)).norm() <= 1e-15 * w);
  const Case neg = parse_case(fine_axis(json::array({0, -1e200, 0})), "neg");
  BOOST_TEST((neg.commands.back() - Vec3(0, -w, 0)).norm() <= 1e-15 * w);
  expect_rejected(fine_axis(json::array({0.0, 0.0, 0.0})), {"/schedule/fine/axis", "non-zero"});
  expect_rejected(fine_axis(json::array({-0.0, 0.0, 0.0})), {"/schedule/fine/axis", "non-zero"});
}

// The name becomes a folder under the output root: one safe path component only.
BOOST_AUTO_TEST_CASE(name_is_a_single_safe_path_component) {
  for (const char* bad : {"..", ".", "", "-rf", "a/b", "a\\b", "/abs", "a b", "x\ty", "x\ny",
                          "caf\xc3\xa9", "a:b", "a*b"})
    expect_rejected(with({{"name", bad}}), {"/name", "path component"});
  expect_rejected(with({{"name", std::string(101, 'a')}}), {"/name"});
  for (const char* good : {"paper_baseline", "a.b-c_1", "..a", "x.", "A9", "z-"})
    BOOST_TEST(parse_case(with({{"name", good}}), "n").name == good);
}

// A claim is judged at the last epoch of its phase at or before its time: a time before
// the phase's first epoch is bad input naming the claim's key, not an internal error.
BOOST_AUTO_TEST_CASE(claim_before_the_first_epoch_is_bad_input) {
  for (const char* phase : {"coarse", "fine"}) {
    nlohmann::json o = {{"claims",
                         {{{"id", "early"},
                           {"phase", phase},
                           {"quantity", "level"},
                           {"bound_arcsec", 5.0},
                           {"by_time_s", std::string(phase) == "coarse" ? 0.2 : 10.5}}}}};
    BOOST_CHECK_EXCEPTION(test::make_case(o), CaseError, [](const CaseError& e) {
      return std::string(e.what()).find("/claims/0/by_time_s: before the first") !=
             std::string::npos;
    });
  }
  // The first epochs themselves are fine: 0.5 s (history step) and 11 s (coarse + 1 s).
  BOOST_CHECK_NO_THROW(test::make_case({{"claims",
                                         {{{"id", "a"},
                                           {"phase", "coarse"},
                                           {"quantity", "level"},
                                           {"bound_arcsec", 5.0},
                                           {"by_time_s", 0.5}}}}}));
  BOOST_CHECK_NO_THROW(test::make_case({{"claims",
                                         {{{"id", "a"},
                                           {"phase", "fine"},
                                           {"quantity", "level"},
                                           {"bound_arcsec", 5.0},
                                           {"by_time_s", 11.0}}}}}));
}

BOOST_AUTO_TEST_CASE(failed_run_allowance_is_a_fraction_default_zero) {
  BOOST_TEST(parse_case(with(json::object()), "doc.json").monte_carlo.failed_run_allowance == 0.0);
  BOOST_TEST(parse_case(with({{"monte_carlo", {{"failed_run_allowance", 0.05}}}}), "doc.json")
                 .monte_carlo.failed_run_allowance == 0.05);
  BOOST_TEST(parse_case(with({{"monte_carlo", {{"failed_run_allowance", 1}}}}), "doc.json")
                 .monte_carlo.failed_run_allowance == 1.0);
  expect_rejected(with({{"monte_carlo", {{"failed_run_allowance", -0.01}}}}),
                  {"/monte_carlo/failed_run_allowance", "[0, 1]"});
  expect_rejected(with({{"monte_carlo", {{"failed_run_allowance", 1.5}}}}),
                  {"/monte_carlo/failed_run_allowance", "[0, 1]"});
}

// Grade presets: every file of cases/grades/ is compiled in, names its sources, and
// makes a valid case; the case overrides a grade term by term; an unknown grade is bad
// input at /grade naming the known ones.
BOOST_AUTO_TEST_CASE(grade_presets) {
  std::size_t files = 0;
  for (const auto& f : fs::directory_iterator(fs::path(PLATALIGN_SOURCE_DIR) / "cases" / "grades"))
    if (f.path().extension() == ".json") ++files;
  BOOST_TEST(grade_names().size() == files);
  for (const std::string& name : grade_names()) {
    const json& g = grade_document(name, "test");
    BOOST_TEST(g.at("schema") == "platalign-grade/1");
    BOOST_TEST(g.at("grade") == name);
    BOOST_TEST(!g.at("sources").empty(), name);
    BOOST_TEST(!g.at("description").get<std::string>().empty(), name);
    // The file on disk is the one compiled in.
    std::ifstream in(fs::path(PLATALIGN_SOURCE_DIR) / "cases" / "grades" / (name + ".json"));
    BOOST_TEST(json::parse(in) == g, name);
    // (A tactical drift at this site leaves a coarse azimuth beyond the filter's
    // small-angle range, which from_sensors refuses: test_tuning.cpp.)
    const Case c = parse_case(
        with({{"grade", name}, {"fine", {{"P0", {{"azimuth_sigma_arcsec", 100.0}}}}}}), "doc.json");
    BOOST_TEST(c.grade == name);
  }
  namespace u = units;
  // navigation: ARW 0.002 deg/sqrt(h), drift 0.005 deg/h; override the drift only.
  const Case nav = parse_case(with({{"grade", "navigation"}}), "doc.json");
  BOOST_TEST(rel_close(nav.gyro.noise_arw, 0.002 * u::deg_per_sqrt_h));
  BOOST_TEST(rel_close(nav.gyro.drift_bias.sigma(0), 0.005 * u::deg_per_h));
  const Case over =
      parse_case(with({{"grade", "navigation"},
                       {"gyro", {{"drift_bias_deg_per_h", {{"three_sigma", 0.03}}}}}}),
                 "doc.json");
  BOOST_TEST(rel_close(over.gyro.drift_bias.sigma(2), 0.01 * u::deg_per_h, 1e-15));
  BOOST_TEST(over.gyro.noise_arw == nav.gyro.noise_arw);
  BOOST_TEST(over.accelerometer.noise_vrw == nav.accelerometer.noise_vrw);
  // A term the grade lists switched off, switched on by the case, keeps the grade's sigma.
  const Case on = parse_case(with({{"grade", "navigation"},
                                   {"accelerometer", {{"scale_factor_ppm", {{"enabled", true}}}}}}),
                             "doc.json");
  BOOST_TEST(on.accelerometer.scale_factor.enabled);
  BOOST_TEST(rel_close(on.accelerometer.scale_factor.sigma(0), 50.0 * u::ppm));
  // The paper grade is the defaults' sensors, bit for bit.
  const Case paper = parse_case(with({{"grade", "paper"}}), "doc.json");
  const Case plain = parse_case(minimal(), "doc.json");
  BOOST_TEST(paper.gyro.noise_sigma_rad_per_s == plain.gyro.noise_sigma_rad_per_s);
  BOOST_TEST(paper.accelerometer.noise_sigma_mps2 == plain.accelerometer.noise_sigma_mps2);
  BOOST_TEST(paper.accelerometer.bias.sigma == plain.accelerometer.bias.sigma);
  BOOST_TEST(paper.gyro.drift_bias.sigma == plain.gyro.drift_bias.sigma);
  expect_rejected(with({{"grade", "strategic-ish"}}), {"/grade", "unknown grade", "navigation"});
  expect_rejected(with({{"grade", 3}}), {"/grade"});
}

// ---------------------------------------------------------------------------------
// Requirements are the user's: /requirements, /claims (expert form), /reference.
// ---------------------------------------------------------------------------------

namespace {

/// The claim `id` of c (a test failure when there is none).
const Claim& claim_of(const Case& c, const std::string& id) {
  for (const Claim& cl : c.claims)
    if (cl.id == id) return cl;
  BOOST_FAIL("no claim " << id);
  throw std::logic_error("unreachable");
}

}  // namespace

// Each non-null bound is one claim; a time left null is the end of its phase: the coarse
// window's end, the end of the run (3600 s here, not the paper's 480 s).
BOOST_AUTO_TEST_CASE(requirements_make_the_claims_at_the_end_of_each_phase) {
  const Case c =
      parse_case(with({{"timing", {{"coarse_duration_s", 20.0}, {"total_duration_s", 3600.0}}},
                       {"requirements",
                        {{"coarse", {{"level_arcsec", 30.0}, {"azimuth_arcsec", 300.0}}},
                         {"fine", {{"level_arcsec", 2.5}, {"azimuth_arcsec", 12.0}}}}}}),
                 "r");
  BOOST_TEST((c.claims_from == ClaimsFrom::kRequirements));
  BOOST_REQUIRE(c.claims.size() == 4u);
  const std::vector<std::string> ids = {"coarse_level", "coarse_azimuth", "fine_level",
                                        "fine_azimuth"};
  const std::vector<double> bounds = {30.0, 300.0, 2.5, 12.0};
  for (std::size_t i = 0; i < 4; ++i) {
    BOOST_TEST(c.claims[i].id == ids[i]);
    BOOST_TEST(c.claims[i].source == "requirements");
    BOOST_TEST(rel_close(c.claims[i].bound_rad, bounds[i] * units::pi / 180.0 / 3600.0, 1e-15));
  }
  BOOST_TEST(claim_of(c, "coarse_level").phase == "coarse");
  BOOST_TEST(claim_of(c, "coarse_azimuth").quantity == "azimuth");
  BOOST_TEST(claim_of(c, "coarse_level").by_time_s == 20.0);
  BOOST_TEST(claim_of(c, "coarse_azimuth").by_time_s == 20.0);
  BOOST_TEST(claim_of(c, "fine_level").by_time_s == 3600.0);
  BOOST_TEST(claim_of(c, "fine_azimuth").by_time_s == 3600.0);
  // Only the bounds given make claims; a time given is used.
  const Case d = parse_case(with({{"timing", {{"total_duration_s", 3600.0}}},
                                  {"requirements",
                                   {{"coarse", {{"azimuth_arcsec", 300.0}, {"by_time_s", 5.0}}},
                                    {"fine", {{"azimuth_arcsec", 20.0}, {"by_time_s", 600.0}}},
                                    {"accept_inconsistent_filter", true}}}}),
                            "r");
  BOOST_REQUIRE(d.claims.size() == 2u);
  BOOST_TEST(d.claims[0].id == "coarse_azimuth");
  BOOST_TEST(d.claims[0].by_time_s == 5.0);
  BOOST_TEST(d.claims[1].id == "fine_azimuth");
  BOOST_TEST(d.claims[1].by_time_s == 600.0);
  BOOST_TEST(d.requirements.accept_inconsistent_filter);
  // The echo keeps what the user wrote (null times stay null).
  BOOST_TEST(c.echo.at("requirements").at("fine").at("by_time_s").is_null());
}

BOOST_AUTO_TEST_CASE(requirements_are_checked_and_named) {
  // A time without a bound claims nothing: bad input, not silently ignored.
  expect_rejected(with({{"requirements", {{"fine", {{"by_time_s", 100.0}}}}}}),
                  {"/requirements/fine/by_time_s", "without a bound"});
  // Times outside their phase.
  expect_rejected(
      with({{"requirements", {{"coarse", {{"level_arcsec", 10.0}, {"by_time_s", 11.0}}}}}}),
      {"/requirements/coarse/by_time_s", "inside the coarse window"});
  expect_rejected(
      with({{"requirements", {{"fine", {{"level_arcsec", 5.0}, {"by_time_s", 10.5}}}}}}),
      {"/requirements/fine/by_time_s", "before the first fine epoch"});
  expect_rejected(
      with({{"requirements", {{"fine", {{"level_arcsec", 5.0}, {"by_time_s", 481.0}}}}}}),
      {"/requirements/fine/by_time_s", "beyond the end of the run (480 s)"});
  // Types and ranges.
  expect_rejected(with({{"requirements", {{"fine", {{"level_arcsec", "5"}}}}}}),
                  {"/requirements/fine/level_arcsec", "number"});
  expect_rejected(with({{"requirements", {{"fine", {{"level_arcsec", 0.0}}}}}}),
                  {"/requirements/fine/level_arcsec", "(0, 648000]"});
  expect_rejected(with({{"requirements", {{"accept_inconsistent_filter", 1}}}}),
                  {"/requirements/accept_inconsistent_filter"});
  expect_rejected(with({{"requirements", {{"fine", {{"level", 5.0}}}}}}),
                  {"/requirements/fine/level", "unknown key"});
}

// /claims is the expert form: never together with a requirement bound (the message names
// both keys); its by_time_s is optional with the same end-of-phase default.
BOOST_AUTO_TEST_CASE(explicit_claims_and_requirements_exclude_each_other) {
  const json list = json::array(
      {{{"id", "a"}, {"phase", "fine"}, {"quantity", "azimuth"}, {"bound_arcsec", 20.0}}});
  expect_rejected(with({{"claims", list}, {"requirements", {{"fine", {{"level_arcsec", 5.0}}}}}}),
                  {"/claims", "/requirements/fine/level_arcsec", "cannot both be given"});
  expect_rejected(with({{"claims", json::array()},
                        {"requirements", {{"coarse", {{"azimuth_arcsec", 200.0}}}}}}),
                  {"/claims", "/requirements/coarse/azimuth_arcsec"});
  const Case c = parse_case(with({{"timing", {{"total_duration_s", 1200.0}}},
                                  {"claims", json::array({list[0],
                                                          {{"id", "b"},
                                                           {"phase", "coarse"},
                                                           {"quantity", "level"},
                                                           {"bound_arcsec", 10.0},
                                                           {"by_time_s", nullptr}}})},
                                  {"requirements", {{"accept_inconsistent_filter", true}}}}),
                            "c");
  BOOST_TEST((c.claims_from == ClaimsFrom::kClaims));
  BOOST_REQUIRE(c.claims.size() == 2u);
  BOOST_TEST(c.claims[0].by_time_s == 1200.0);  // the end of the run
  BOOST_TEST(c.claims[1].by_time_s == 10.0);    // the end of the coarse window
  BOOST_TEST(c.requirements.accept_inconsistent_filter);
  // An explicit empty list: no claims, whatever the reference.
  const Case none = parse_case(with({{"reference", "paper"}, {"claims", json::array()}}), "n");
  BOOST_TEST(none.claims.empty());
  BOOST_TEST((none.claims_from == ClaimsFrom::kClaims));
}

// The paper's claims belong to a case that says "reference": "paper" and states none of
// its own; they are the data file's, compiled in (compared here with the file on disk).
BOOST_AUTO_TEST_CASE(paper_reference_gives_the_papers_claims) {
  std::ifstream in(fs::path(PLATALIGN_SOURCE_DIR) / "src" / "data" / "paper_claims.json");
  BOOST_REQUIRE(in);
  const json data = json::parse(in);
  const Case c = parse_case(with({{"reference", "paper"}}), "p");
  BOOST_TEST((c.reference == Reference::kPaper));
  BOOST_TEST((c.claims_from == ClaimsFrom::kPaper));
  BOOST_REQUIRE(c.claims.size() == data.at("claims").size());
  BOOST_REQUIRE(c.claims.size() == 4u);
  for (std::size_t i = 0; i < c.claims.size(); ++i) {
    const json& d = data["claims"][i];
    BOOST_TEST(c.claims[i].id == d["id"].get<std::string>());
    BOOST_TEST(c.claims[i].phase == d["phase"].get<std::string>());
    BOOST_TEST(c.claims[i].quantity == d["quantity"].get<std::string>());
    BOOST_TEST(c.claims[i].source == d["source"].get<std::string>());
    BOOST_TEST(c.claims[i].by_time_s == d["by_time_s"].get<double>());
    BOOST_TEST(rel_close(c.claims[i].bound_rad,
                         d["bound_arcsec"].get<double>() * units::pi / 180.0 / 3600.0, 1e-15));
  }
  // §4.2 and the abstract: 10", 200" by 10 s; 5", 20" by 480 s.
  BOOST_TEST(claim_of(c, "coarse_level").bound_rad / units::arcsec == 10.0,
             boost::test_tools::tolerance(1e-12));
  BOOST_TEST(claim_of(c, "coarse_azimuth").bound_rad / units::arcsec == 200.0,
             boost::test_tools::tolerance(1e-12));
  BOOST_TEST(claim_of(c, "fine_level").bound_rad / units::arcsec == 5.0,
             boost::test_tools::tolerance(1e-12));
  BOOST_TEST(claim_of(c, "fine_azimuth").bound_rad / units::arcsec == 20.0,
             boost::test_tools::tolerance(1e-12));
  BOOST_TEST(claim_of(c, "coarse_level").by_time_s == 10.0);
  BOOST_TEST(claim_of(c, "fine_azimuth").by_time_s == 480.0);
  // The user's requirements win over the paper's claims.
  const Case u = parse_case(
      with({{"reference", "paper"}, {"requirements", {{"fine", {{"azimuth_arcsec", 30.0}}}}}}),
      "u");
  BOOST_REQUIRE(u.claims.size() == 1u);
  BOOST_TEST(u.claims[0].source == "requirements");
  BOOST_TEST((u.claims_from == ClaimsFrom::kRequirements));
  // Without the reference the same case has no claims, and any length is fine.
  BOOST_TEST(parse_case(with({{"timing", {{"total_duration_s", 100.0}}}}), "n").claims.empty());
}

// The shipped cases are the paper's experiment and its variants: they say so.
BOOST_AUTO_TEST_CASE(shipped_cases_are_paper_references) {
  for (const char* name : {"paper_baseline", "static_fine", "multi_axis", "full_error_model"}) {
    const Case c = load_case(std::string(PLATALIGN_SOURCE_DIR) + "/cases/" + name + ".json");
    BOOST_TEST((c.reference == Reference::kPaper), name);
    BOOST_TEST((c.claims_from == ClaimsFrom::kPaper), name);
    BOOST_TEST(c.claims.size() == 4u, name);
    BOOST_TEST(!c.requirements.accept_inconsistent_filter, name);
  }
}

// /fine/augment: each block takes its prior from the case's own sensor term (mean and
// sigma, SI), in list order; a component of sigma 0 is not counted in the NEES; unknown,
// repeated and period-mean cases are refused naming the item.
BOOST_AUTO_TEST_CASE(augmented_blocks_take_their_prior_from_the_sensors) {
  json doc =
      with({{"gyro",
             {{"torquer_scale_factor_ppm",
               {{"enabled", true}, {"mean", {1.0, 2.0, 3.0}}, {"sigma", {10.0, 0.0, 10.0}}}}}},
            {"accelerometer",
             {{"misalignment_arcsec", {{"enabled", true}, {"mean", 0.0}, {"sigma", 5.0}}}}},
            {"fine", {{"augment", {"acc_misalignment", "torquer_scale_factor"}}}}});
  const Case c = parse_case(doc, "doc.json");
  BOOST_REQUIRE(c.fine.augment.size() == 2u);
  BOOST_TEST(std::string(to_string(c.fine.augment[0].kind)) == "acc_misalignment");
  BOOST_TEST(c.fine.augment[0].sigma.size() == 6u);
  BOOST_TEST(rel_close(c.fine.augment[0].sigma[5], 5.0 * units::arcsec));
  BOOST_TEST(c.fine.augment[1].source == "/gyro/torquer_scale_factor_ppm");
  BOOST_TEST(rel_close(c.fine.augment[1].x0[2], 3.0 * units::ppm));
  BOOST_TEST(c.fine.augment[1].sigma[1] == 0.0);
  BOOST_TEST(c.fine.states() == 18);
  BOOST_TEST(c.fine.nees_dof() == 17);
  BOOST_TEST(parse_case(with(json::object()), "doc.json").fine.states() == 9);

  expect_rejected(with({{"fine", {{"augment", {"torquer_scale"}}}}}),
                  {"/fine/augment/0", "torquer_scale_factor"});
  expect_rejected(with({{"fine", {{"augment", {"acc_scale_factor", "acc_scale_factor"}}}}}),
                  {"/fine/augment/1", "listed twice"});
  expect_rejected(with({{"fine", {{"augment", "acc_scale_factor"}}}}), {"/fine/augment"});
  expect_rejected(with({{"accelerometer", {{"sample", "period_mean"}}},
                        {"fine", {{"augment", {"acc_scale_factor"}}}}}),
                  {"/fine/augment/0", "instantaneous"});
}
