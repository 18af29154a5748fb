#pragma once
/// Shared test support: cases built from JSON with the defaults.
#include <nlohmann/json.hpp>
#include <string>

#include "case.hpp"

namespace platalign::test {

/// The paper's explicit filter tuning (P0 10" / 100" and Table 1, Q and R at the paper's
/// noise levels): the tuning the tests of the filter were written against. The default,
/// "from_sensors", is tested in test_tuning.cpp.
inline nlohmann::json paper_tuning() {
  return nlohmann::json::parse(R"({"P0": {"level_sigma_arcsec": 10.0, "azimuth_sigma_arcsec": 100.0,
      "drift_sigma_deg_per_h": 0.0033333333333333335, "acc_bias_sigma_ug": 16.666666666666668},
    "Q": {"gyro_noise_sigma_deg_per_h": 0.001, "drift_rw_psd_deg2_per_h2_per_s": 0.0,
      "acc_bias_rw_psd_ug2_per_s": 0.0},
    "R": {"sigma_ug": 0.1}})");
}

/// A case at Changsha with the paper's filter tuning and the given overrides merged onto
/// the defaults.
inline Case make_case(nlohmann::json overrides) {
  nlohmann::json doc = {
      {"name", "test"},
      {"site", {{"latitude_deg", 28.2}, {"longitude_deg", 112.9}, {"height_m", 50.0}}},
      {"fine", paper_tuning()}};
  doc.merge_patch(overrides);
  return parse_case(doc, "test");
}

/// The default (paper) physics over a short run: 10 s coarse + (total - 10) s fine, no claims.
inline Case short_case(double total_duration_s) {
  return make_case(
      {{"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", total_duration_s}}},
       {"claims", nlohmann::json::array()}});
}

/// Every sensor error and noise off; still platform; 10 s coarse + 50 s fine.
inline nlohmann::json errors_off() {
  return {
      {"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 60.0}}},
      {"claims", nlohmann::json::array()},
      {"accelerometer", {{"bias_ug", {{"enabled", false}}}, {"noise", {{"enabled", false}}}}},
      {"gyro", {{"drift_bias_deg_per_h", {{"enabled", false}}}, {"noise", {{"enabled", false}}}}},
      {"schedule", {{"coarse", {{"preset", "static"}}}, {"fine", {{"preset", "static"}}}}}};
}

/// A case document with every sensor error term and noise switched off (still platform,
/// default timing): the base of the one-term-at-a-time tests.
inline nlohmann::json all_error_terms_off(const std::string& name) {
  nlohmann::json d = nlohmann::json::parse(R"({"site":{"latitude_deg":28.2,"longitude_deg":112.9},
    "accelerometer":{"bias_ug":{"enabled":false},"scale_factor_ppm":{"enabled":false},
      "asymmetry_ppm":{"enabled":false},"misalignment_arcsec":{"enabled":false},
      "noise":{"enabled":false}},
    "gyro":{"drift_bias_deg_per_h":{"enabled":false},"g_sensitive_deg_per_h_per_g":{"enabled":false},
      "cross_terms_deg_per_h_per_g2":{"enabled":false},"noise":{"enabled":false},
      "torquer_misalignment_arcsec":{"enabled":false},"torquer_scale_factor_ppm":{"enabled":false}}})");
  d["name"] = name;
  d["fine"] = paper_tuning();
  return d;
}

}  // namespace platalign::test
