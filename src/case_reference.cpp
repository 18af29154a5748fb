#include "case_reference.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <limits>

#include "case.hpp"
#include "case_ranges.hpp"
#include "coarse.hpp"
#include "io/format.hpp"
#include "tuning.hpp"

namespace platalign {

using nlohmann::json;
using nlohmann::ordered_json;

namespace {

using T = KeyType;

/// The rows of one random error term {enabled, mean, sigma or three_sigma} (Eq 8, 9, 16,
/// 17): `what` names it with its equation, `symbol` is the paper's letter, `layout` says
/// what the components are, `note` (optional) what the paper gives for its dispersion,
/// `example` a valid value of the dispersion form the defaults do not give.
void add_term(std::vector<CaseKey>& rows, const std::string& key, int n, const std::string& what,
              const std::string& symbol, const std::string& layout, const std::string& note = "",
              const std::string& example = "0.0") {
  const bool three = case_defaults().at(json::json_pointer(key)).contains("three_sigma");
  rows.push_back({.key = key,
                  .type = T::kObject,
                  .meaning = "The " + what + ", " + symbol + ", " + layout +
                             ": drawn once per run as mean + σ·N(0,1) per component, the "
                             "dispersion given as sigma (1σ) or three_sigma (3σ), exactly one.",
                  .forms = {{"sigma"}, {"three_sigma"}}});
  rows.push_back({.key = key + "/enabled",
                  .type = T::kBoolean,
                  .meaning = "Switches " + symbol + " on; off, it is zero in every run."});
  rows.push_back({.key = key + "/mean",
                  .type = T::kVector,
                  .size = n,
                  .meaning = "Mean of " + symbol + " over the runs, per component."});
  rows.push_back({.key = key + "/sigma",
                  .type = T::kVector,
                  .size = n,
                  .example = three ? example : "",
                  .meaning = "1σ of " + symbol +
                             " over the runs, per component: the standard deviation of the "
                             "per-run constant about its mean." +
                             (note.empty() ? std::string() : " " + note)});
  rows.push_back({.key = key + "/three_sigma",
                  .type = T::kVector,
                  .size = n,
                  .example = three ? "" : example,
                  .meaning = "3σ of " + symbol +
                             " over the runs, per component: 3 × the 1σ dispersion, as data "
                             "sheets quote it; the loader divides by 3." +
                             (note.empty() ? std::string() : " " + note)});
}

std::string solver_meaning() {
  std::string m = "The coarse solver (Eq 12–15; one of coarse_solvers(), src/coarse.cpp: ";
  bool first = true;
  for (const CoarseSolverDef& s : coarse_solvers()) {
    m += std::string(first ? "" : ", ") + s.id + " = " + s.title;
    first = false;
  }
  return m +
         "). paper: C = N M⁻¹ from two epochs (Eq 14–15 in their consistent order), then the "
         "nearest rotation; triad: the same two vector pairs, the first kept exactly; "
         "optimal: Wahba's problem over every stride-th sample of the window.";
}

std::vector<CaseKey> build_rows() {
  std::vector<CaseKey> r;
  const std::vector<std::string> kRotating = {"single_axis", "multi_axis"};

  // Top level.
  r.push_back({.key = "/schema",
               .type = T::kChoice,
               .choices = {"platalign-case/1"},
               .meaning = "The case file format; platalign-case/1 is the only one."});
  r.push_back(
      {.key = "/name",
       .type = T::kString,
       .required = true,
       .pattern = "^(?!-)(?!\\.\\.?$)[A-Za-z0-9._-]{1,100}$",
       .meaning =
           "The case's name; it names the output folder (platalign-out/<name> by default), so it "
           "is one safe path component: 1 to 100 characters of A-Z a-z 0-9 . _ "
           "-, not starting with '-', not '.' or '..'."});
  r.push_back({.key = "/description",
               .type = T::kString,
               .meaning = "Free text saying what the case shows; printed with the report."});
  r.push_back({.key = "/grade",
               .type = T::kChoice,
               .choices = grade_names(),
               .nullable = true,
               .meaning = "A sensor grade preset (cases/grades/<grade>.json, compiled in, each "
                          "naming its sources): its accelerometer and gyro sections are merged "
                          "onto the defaults before the file, so the file overrides them term by "
                          "term; null: none, the defaults' sensors (the paper's Table 1)."});

  // Site and gravity.
  r.push_back({.key = "/site",
               .meaning = "Where the platform stands on the earth (the paper does not say; the "
                          "baseline takes the authors' institute in Changsha)."});
  r.push_back({.key = "/site/latitude_deg",
               .type = T::kNumber,
               .required = true,
               .meaning = "Geodetic latitude L, north positive: sets C_e_n (Eq 2), the split of "
                          "the earth rate into its level and vertical parts, and normal gravity."});
  r.push_back({.key = "/site/longitude_deg",
               .type = T::kNumber,
               .required = true,
               .meaning = "Longitude λ, east positive: sets C_e_n (Eq 2)."});
  r.push_back({.key = "/site/height_m",
               .type = T::kNumber,
               .meaning = "Height above the WGS-84 ellipsoid: the free-air term of normal "
                          "gravity."});
  r.push_back({.key = "/gravity",
               .meaning = "The gravity model shared by the truth and the platform computer "
                          "(the paper does not state one)."});
  r.push_back({.key = "/gravity/model",
               .type = T::kChoice,
               .choices = {"wgs84_somigliana", "constant"},
               .meaning = "wgs84_somigliana: WGS-84 normal gravity (Somigliana) with the free-air "
                          "height term; constant: /gravity/constant_mps2 everywhere."});
  r.push_back({.key = "/gravity/constant_mps2",
               .type = T::kNumber,
               .meaning = "The gravity magnitude of the constant model (used only when "
                          "/gravity/model is constant)."});

  // Timing.
  r.push_back({.key = "/timing",
               .meaning = "The time grid of a run (docs/algorithm.md §3): torque periods, the "
                          "coarse window (0, T_c], the fine phase (T_c, T_end] and its filter "
                          "epochs."});
  r.push_back({.key = "/timing/torque_period_s",
               .type = T::kNumber,
               .meaning = "Torque period T: the rate command is held over each period and one "
                          "accelerometer sample is taken per period (paper §4.1: 0.1 s)."});
  r.push_back({.key = "/timing/filter_period_s",
               .type = T::kNumber,
               .meaning = "Time between two Kalman updates of the fine alignment (Eq 19–21)."});
  r.push_back({.key = "/timing/coarse_duration_s",
               .type = T::kNumber,
               .meaning = "Length T_c of the coarse window from t0, whose samples the analytic "
                          "coarse alignment uses (Eq 12–15; paper: 'within 10 seconds')."});
  r.push_back({.key = "/timing/total_duration_s",
               .type = T::kNumber,
               .meaning = "Length T_end of the whole alignment, coarse window plus fine phase "
                          "(paper: 'less than 8 minutes')."});

  // Initial attitude.
  r.push_back({.key = "/initial_attitude",
               .meaning = "The true initial attitude C_p_n(0) = R_U(azimuth) R_E(pitch) "
                          "R_N(roll), each angle drawn uniformly per run in centre ± half range "
                          "(§4.1 gives the ranges, not the Euler order)."});
  r.push_back({.key = "/initial_attitude/roll_deg",
               .type = T::kNumber,
               .meaning = "Centre of the roll draw (rotation about N)."});
  r.push_back({.key = "/initial_attitude/pitch_deg",
               .type = T::kNumber,
               .meaning = "Centre of the pitch draw (rotation about E)."});
  r.push_back({.key = "/initial_attitude/azimuth_deg",
               .type = T::kNumber,
               .meaning = "Centre of the azimuth draw (rotation about U)."});
  r.push_back({.key = "/initial_attitude/level_half_range_deg",
               .type = T::kNumber,
               .meaning = "Half width of the uniform roll and pitch draws (§4.1: ±5°)."});
  r.push_back({.key = "/initial_attitude/azimuth_half_range_deg",
               .type = T::kNumber,
               .meaning = "Half width of the uniform azimuth draw (§4.1: ±90°)."});

  // Accelerometer (Eq 8-9).
  r.push_back({.key = "/accelerometer",
               .meaning = "The accelerometer model of the truth, Z_a = K_a0 + (I + K_a1) a + "
                          "K_a1* |a| + noise with a = C_p_sa f_p (Eq 8–9); every term can be "
                          "switched off."});
  add_term(r, "/accelerometer/bias_ug", 3, "accelerometer bias (Eq 8)", "K_a0",
           "per axis x, y, z of p", "Table 1: 50 µg 3σ (50/3 µg 1σ).", "16.7");
  add_term(r, "/accelerometer/scale_factor_ppm", 3, "scale factor error (Eq 8, diagonal)", "K_a1",
           "per axis");
  add_term(r, "/accelerometer/asymmetry_ppm", 3, "scale factor asymmetry (Eq 8, diagonal)", "K_a1*",
           "per axis");
  add_term(r, "/accelerometer/misalignment_arcsec", 6,
           "installation error of the accelerometer axes (Eq 9)", "E of C_p_sa = I + E",
           "the off-diagonals of E in the order xy, xz, yx, yz, zx, zy");
  r.push_back({.key = "/accelerometer/noise",
               .meaning = "White noise on every accelerometer sample, in one of two data-sheet "
                          "forms (docs/conventions.md, Sensor noise in data-sheet units): a "
                          "velocity random walk, or a per-sample σ with the bandwidth it is "
                          "quoted in.",
               .forms = {{"vrw_ug_per_sqrt_hz"}, {"sigma_ug", "bandwidth_hz"}}});
  r.push_back({.key = "/accelerometer/noise/enabled",
               .type = T::kBoolean,
               .meaning = "Switches the sample noise on."});
  r.push_back({.key = "/accelerometer/noise/vrw_ug_per_sqrt_hz",
               .type = T::kNumber,
               .example = "0.0316",
               .meaning = "Velocity random walk N, the white-noise density of the specific force: "
                          "each sample, the velocity increment over its torque period T divided "
                          "by T, has σ = N/√T."});
  r.push_back({.key = "/accelerometer/noise/sigma_ug",
               .type = T::kNumber,
               .meaning = "1σ of the noise of one sample, per axis, the rms in the noise "
                          "bandwidth bandwidth_hz (§4.1 gives 0.1 µg without a bandwidth; taken "
                          "per sample)."});
  r.push_back({.key = "/accelerometer/noise/bandwidth_hz",
               .type = T::kNumber,
               .meaning = "The noise-equivalent bandwidth B the σ is quoted in: the density is "
                          "N = σ/√B (σ = N√B); the default 10 Hz is 1/T for the paper's 0.1 s."});
  r.push_back({.key = "/accelerometer/sample",
               .type = T::kChoice,
               .choices = {"instantaneous", "period_mean"},
               .meaning = "How sample k is formed: the output at the end t_k of torque period k "
                          "(instantaneous), or its mean over the period, as from a velocity "
                          "increment (period_mean)."});

  // Gyro (Eq 16-17).
  r.push_back({.key = "/gyro",
               .meaning = "The gyro drift (Eq 17) and torquer errors (Eq 16) of the truth: the "
                          "platform turns at w_ip_p = (C_sg_p + ΔK_G) w_cmd + ε(f_p) + noise."});
  add_term(r, "/gyro/drift_bias_deg_per_h", 3, "gyro drift bias (Eq 17)", "k_g0", "per gyro axis",
           "Table 1: 0.01 °/h 3σ (0.01/3 °/h 1σ).", "0.0033");
  add_term(r, "/gyro/g_sensitive_deg_per_h_per_g", 9, "first-order specific-force drift (Eq 17)",
           "K_g1", "a 3×3 matrix row by row: gyro axis × specific-force axis");
  add_term(r, "/gyro/cross_terms_deg_per_h_per_g2", 9,
           "second-order cross-term drift (Eq 17; the paper's k_g3i, also called k_g2i)", "K_g3",
           "a 3×3 matrix row by row: gyro axis × [f_x f_y, f_x f_z, f_y f_z]");
  r.push_back({.key = "/gyro/noise",
               .meaning = "White gyro rate noise, held constant over each torque period, in one "
                          "of two data-sheet forms (docs/conventions.md, Sensor noise in "
                          "data-sheet units): an angle random walk, or a rate σ with the "
                          "bandwidth it is quoted in.",
               .forms = {{"arw_deg_per_sqrt_h"}, {"sigma_deg_per_h", "bandwidth_hz"}}});
  r.push_back({.key = "/gyro/noise/enabled",
               .type = T::kBoolean,
               .meaning = "Switches the rate noise on."});
  r.push_back({.key = "/gyro/noise/arw_deg_per_sqrt_h",
               .type = T::kNumber,
               .example = "5.27e-06",
               .meaning = "Angle random walk N: the angle after t has variance N²t (IEEE Std "
                          "952); held per torque period T as the rate σ = ARW/√T."});
  r.push_back({.key = "/gyro/noise/sigma_deg_per_h",
               .type = T::kNumber,
               .meaning = "1σ of the rate noise, per axis, the rms in the noise bandwidth "
                          "bandwidth_hz (§4.1: 0.001 °/h, bandwidth unstated); held per torque "
                          "period T as σ/√(B T)."});
  r.push_back({.key = "/gyro/noise/bandwidth_hz",
               .type = T::kNumber,
               .meaning = "The noise-equivalent bandwidth B the σ is quoted in: ARW = σ/√B (σ = "
                          "N√B); the default 10 Hz is 1/T for the paper's 0.1 s, where the "
                          "held σ is the σ given."});
  add_term(r, "/gyro/torquer_misalignment_arcsec", 6,
           "installation error of the torquer axes (Eq 16)", "E of C_sg_p = I + E",
           "the off-diagonals of E in the order xy, xz, yx, yz, zx, zy");
  add_term(r, "/gyro/torquer_scale_factor_ppm", 3, "torquer scale factor error (Eq 16, diagonal)",
           "ΔK_G", "per axis");

  // Torque schedules.
  r.push_back({.key = "/schedule",
               .meaning = "The inertial rate w_cmd commanded to the platform's torquers (Eq 16), "
                          "one schedule per phase."});
  r.push_back({.key = "/schedule/coarse",
               .meaning = "The schedule of the coarse window, from t0 (default: still, as §2 "
                          "aligns a stationary platform)."});
  r.push_back({.key = "/schedule/fine",
               .meaning = "The schedule of the fine phase, restarted at the end of the coarse "
                          "window (the paper only says torque is applied; the baseline turns "
                          "about p-y at 6 °/s)."});
  r.push_back({.key = "/schedule/*/preset",
               .type = T::kChoice,
               .choices = {"static", "single_axis", "multi_axis", "segments"},
               .required = true,
               .meaning = "The form of the schedule, which decides its other keys: static (held "
                          "still, no other key), single_axis (one constant rotation), multi_axis "
                          "(a cycle of axes at one rate), segments (explicit commands)."});
  r.push_back({.key = "/schedule/*/axis",
               .type = T::kAxis,
               .required = true,
               .presets = {"single_axis"},
               .example = "\"y\"",
               .meaning = "The rotation axis in platform axes (normalised)."});
  r.push_back({.key = "/schedule/*/rate_deg_per_s",
               .type = T::kNumber,
               .required = true,
               .presets = kRotating,
               .example = "6.0",
               .meaning = "The commanded rate about the axis (or each axis of the cycle)."});
  r.push_back({.key = "/schedule/*/axes",
               .type = T::kList,
               .size = 1,
               .required = true,
               .presets = {"multi_axis"},
               .example = R"(["y", "x", "z"])",
               .meaning = "The axes turned about in order, segment_s each, the cycle repeated "
                          "(y, x, z modulates every drift and bias component)."});
  r.push_back({.key = "/schedule/*/axes/*",
               .type = T::kAxis,
               .example = "\"x\"",
               .meaning = "One axis of the cycle, in platform axes."});
  r.push_back({.key = "/schedule/*/segment_s",
               .type = T::kNumber,
               .required = true,
               .presets = {"multi_axis"},
               .example = "60.0",
               .meaning = "How long each axis of the cycle is held."});
  r.push_back({.key = "/schedule/*/segments",
               .type = T::kList,
               .size = 1,
               .required = true,
               .presets = {"segments"},
               .meaning = "The segments, played in order from the start of the phase."});
  r.push_back({.key = "/schedule/*/segments/*",
               .meaning = "One segment: a constant rate command held for a duration."});
  r.push_back({.key = "/schedule/*/segments/*/duration_s",
               .type = T::kNumber,
               .required = true,
               .example = "60.0",
               .meaning = "How long the segment's command is held."});
  r.push_back({.key = "/schedule/*/segments/*/rate_deg_per_s",
               .type = T::kNumberOrVector,
               .size = 3,
               .required = true,
               .example = "[0.0, 6.0, 0.0]",
               .meaning = "The command: one number, the rate about the segment's axis (axis "
                          "required), or 3 numbers, the rate vector in platform axes (no axis)."});
  r.push_back({.key = "/schedule/*/segments/*/axis",
               .type = T::kAxis,
               .example = "\"y\"",
               .meaning = "The axis of a one-number rate; absent, the rate is the 3-vector."});
  r.push_back({.key = "/schedule/*/repeat",
               .type = T::kBoolean,
               .presets = {"segments"},
               .implicit_default = "true",
               .example = "false",
               .meaning = "Play the segments again from the first when the last ends; false: "
                          "hold still after the last."});

  // Coarse alignment.
  r.push_back({.key = "/coarse",
               .meaning = "The analytic coarse alignment in the inertial frame (Eq 5–15) over "
                          "the coarse window."});
  r.push_back({.key = "/coarse/solver",
               .type = T::kChoice,
               .choices = coarse_solver_ids(),
               .meaning = solver_meaning()});
  r.push_back({.key = "/coarse/epoch_a_s",
               .type = T::kNumber,
               .nullable = true,
               .meaning = "The first epoch of the two-epoch solvers (paper, triad; Eq 14); null: "
                          "the window's first sample, at T."});
  r.push_back({.key = "/coarse/epoch_b_s",
               .type = T::kNumber,
               .nullable = true,
               .meaning = "The second epoch of the two-epoch solvers; null: the window's last "
                          "sample, at T_c."});
  r.push_back({.key = "/coarse/stride",
               .type = T::kInteger,
               .meaning = "The optimal solver uses every stride-th sample of the window."});
  r.push_back({.key = "/coarse/min_separation_arcsec",
               .type = T::kNumber,
               .meaning = "The least angle the gravity direction must turn in i over the window "
                          "(about Ω_ie T_c cos L); below it the geometry of Eq 14 is refused as "
                          "degenerate."});
  r.push_back({.key = "/coarse/history_step_s",
               .type = T::kNumber,
               .meaning = "Spacing of the coarse error history (the coarse curves of the report "
                          "and the epochs coarse claims are judged at)."});

  // Fine alignment.
  r.push_back({.key = "/fine",
               .meaning = "The closed-loop 9-state EKF of the fine phase (Eq 18–21; states φ, "
                          "D_F, K_a0): its P0, Q, R and feedback."});
  r.push_back({.key = "/fine/P0",
               .meaning = "The initial covariance P0 (diagonal, given as 1σ); the string "
                          "from_sensors stands for every member.",
               .whole_from_sensors = true});
  r.push_back({.key = "/fine/P0/level_sigma_arcsec",
               .type = T::kTuning,
               .meaning = "1σ of the initial misalignment about N and E (n axes, rotated into c "
                          "at the start of the fine phase); from_sensors: the chosen coarse "
                          "solver's analytic level 1σ at the site, √((∇/g)² + noise²)."});
  r.push_back({.key = "/fine/P0/azimuth_sigma_arcsec",
               .type = T::kTuning,
               .meaning = "1σ of the initial misalignment about U; from_sensors: the chosen "
                          "coarse solver's analytic azimuth 1σ at the site, the drift floor "
                          "ε_E/(Ω_ie cos L) with the samples' noise across the arc."});
  r.push_back({.key = "/fine/P0/drift_sigma_deg_per_h",
               .type = T::kTuningVector,
               .size = 3,
               .meaning = "1σ of the drift state D_F (Eq 20) per platform axis (Table 1: 0.01/3 "
                          "°/h); from_sensors: √(mean² + σ²) of /gyro/drift_bias_deg_per_h, 0 "
                          "when it is off."});
  r.push_back({.key = "/fine/P0/acc_bias_sigma_ug",
               .type = T::kTuningVector,
               .size = 3,
               .meaning = "1σ of the accelerometer bias state K_a0 per axis (Table 1: 50/3 µg); "
                          "from_sensors: √(mean² + σ²) of /accelerometer/bias_ug, 0 when it is "
                          "off."});
  r.push_back({.key = "/fine/Q",
               .meaning = "The process noise of the filter (Eq 18, 20), discretised exactly over "
                          "each period; the string from_sensors stands for every member.",
               .whole_from_sensors = true});
  r.push_back({.key = "/fine/Q/gyro_noise_sigma_deg_per_h",
               .type = T::kTuning,
               .meaning = "1σ of the gyro rate noise the filter assumes, held over each torque "
                          "period as in the truth; from_sensors: the truth's held rate σ, "
                          "ARW/√T (0 when the noise is off)."});
  r.push_back({.key = "/fine/Q/drift_rw_psd_deg2_per_h2_per_s",
               .type = T::kTuning,
               .meaning = "PSD of a random walk of the drift state D_F (0: a constant, as in "
                          "Eq 20); from_sensors: 0, the truth's drift is constant in a run."});
  r.push_back({.key = "/fine/Q/acc_bias_rw_psd_ug2_per_s",
               .type = T::kTuning,
               .meaning = "PSD of a random walk of the bias state K_a0 (0: a constant); "
                          "from_sensors: 0, the truth's bias is constant in a run."});
  r.push_back({.key = "/fine/R",
               .meaning = "The measurement noise of the filter (Eq 19); the string from_sensors "
                          "stands for every member.",
               .whole_from_sensors = true});
  r.push_back({.key = "/fine/R/sigma_ug",
               .type = T::kTuning,
               .meaning = "1σ of the accelerometer measurement per axis: R = σ² I; from_sensors: "
                          "the accelerometer's per-sample σ (from the VRW, or the σ given)."});
  r.push_back({.key = "/fine/feedback_drift",
               .type = T::kBoolean,
               .meaning = "Also feed the drift estimate back into the computed frame's rate; "
                          "false: attitude only, as §3.2 and Eq 21."});
  r.push_back({.key = "/fine/feedback_sign",
               .type = T::kInteger,
               .meaning = "1: the Eq 21 feedback in its consistent form (docs/conventions.md); "
                          "-1 flips it, a diagnostic that shows the sign matters."});
  r.push_back({.key = "/fine/augment",
               .type = T::kList,
               .meaning = "Sensor errors the filter estimates beside φ, D_F and K_a0, in state "
                          "order (docs/algorithm.md §11); each a random constant whose prior, "
                          "mean and σ, is the case's own sensor term (a term off in the truth "
                          "is estimated all the same, with a warning). Empty: the paper's "
                          "9-state filter. Needs instantaneous samples."});
  r.push_back(
      {.key = "/fine/augment/*",
       .type = T::kChoice,
       .choices = {"torquer_scale_factor", "torquer_misalignment", "g_sensitive_drift",
                   "drift_cross_terms", "acc_scale_factor", "acc_asymmetry", "acc_misalignment"},
       .example = "\"torquer_scale_factor\"",
       .meaning = "One block: torquer_scale_factor ΔK_G (Eq 16, into φ through "
                  "Γ·diag(ω_cmd)), torquer_misalignment (Eq 16, Γ·M(ω_cmd)), "
                  "g_sensitive_drift k_g1 and drift_cross_terms k_g3 (Eq 17, the "
                  "specific force along the computed frame integrated over each torque "
                  "period), acc_scale_factor K_a1, acc_asymmetry K_a1* and "
                  "acc_misalignment (Eq 8–9, in H through diag(g_c), diag(|g_c|), "
                  "M(g_c))."});

  // Truth integration.
  r.push_back({.key = "/truth",
               .meaning = "How the truth simulator integrates the platform's attitude "
                          "(src/truth.hpp, README 'The truth model')."});
  r.push_back({.key = "/truth/integrator",
               .type = T::kChoice,
               .choices = {"factored", "direct"},
               .meaning = "factored: exact rotation products with one CVODE solve for the "
                          "specific-force drift; direct: CVODE over the whole rate, restarted at "
                          "every torque period (the cross-check of the first)."});
  r.push_back({.key = "/truth/rtol", .type = T::kNumber, .meaning = "CVODE's relative tolerance."});
  r.push_back({.key = "/truth/atol_rad",
               .type = T::kNumber,
               .meaning = "CVODE's absolute tolerance on the attitude residual."});
  r.push_back({.key = "/truth/max_steps",
               .type = T::kInteger,
               .meaning = "CVODE steps one run's truth integration may take in all; a run that "
                          "needs more fails with the reason."});

  // Monte Carlo.
  r.push_back({.key = "/monte_carlo",
               .meaning = "The Monte Carlo: how many runs, their randomness, the failures a "
                          "claim tolerates."});
  r.push_back({.key = "/monte_carlo/seed",
               .type = T::kSeed,
               .meaning = "Seed of the random streams: run r draws from streams seeded by "
                          "(seed, r, source), so results do not depend on the thread count "
                          "(--seed overrides it)."});
  r.push_back({.key = "/monte_carlo/runs",
               .type = T::kInteger,
               .meaning = "Number of runs (§4.2: 1000; --runs overrides it)."});
  r.push_back({.key = "/monte_carlo/failed_run_allowance",
               .type = T::kNumber,
               .meaning = "Fraction of runs that may fail (CVODE failure, degenerate coarse "
                          "geometry, filter divergence) while a claim can still pass; 0: every "
                          "run must succeed."});

  // Reference and requirements.
  r.push_back({.key = "/reference",
               .type = T::kChoice,
               .choices = {"none", "paper"},
               .meaning = "What the case is compared with: none, its own requirements only; "
                          "paper, also the paper (its claims when the case states none, and its "
                          "Table 2 in the report)."});
  r.push_back({.key = "/requirements",
               .meaning = "The user's requirements: each non-null bound is one claim on the "
                          "Monte Carlo 3σ (ids <phase>_<quantity>), judged at its phase's "
                          "by_time_s."});
  for (const std::string phase : {"coarse", "fine"}) {
    const std::string base = "/requirements/" + phase;
    const std::string end =
        phase == "coarse" ? "the end of the coarse window" : "the end of the run";
    r.push_back(
        {.key = base, .meaning = "The requirements on the " + phase + " attitude error (3σ)."});
    r.push_back({.key = base + "/level_arcsec",
                 .type = T::kNumber,
                 .nullable = true,
                 .meaning = "Bound on the 3σ of the larger of α and γ (about N and E) of the " +
                            phase + " phase; null: no " + phase + " level requirement."});
    r.push_back({.key = base + "/azimuth_arcsec",
                 .type = T::kNumber,
                 .nullable = true,
                 .meaning = "Bound on the 3σ of β (about U) of the " + phase + " phase; null: no " +
                            phase + " azimuth requirement."});
    r.push_back({.key = base + "/by_time_s",
                 .type = T::kNumber,
                 .nullable = true,
                 .meaning = "Time since t0 by which the " + phase +
                            " bounds must hold, judged at the last epoch of the phase at or "
                            "before it; null: " +
                            end + ". Only with a bound."});
  }
  r.push_back({.key = "/requirements/accept_inconsistent_filter",
               .type = T::kBoolean,
               .meaning = "true: a fine verdict stands on a filter whose NEES is outside its 95 % "
                          "band; false: such a verdict is indeterminate (the filter's own σ "
                          "cannot be trusted)."});

  // Claims.
  r.push_back({.key = "/claims",
               .type = T::kList,
               .nullable = true,
               .meaning = "The expert form of the claims: an explicit list, each judged on the "
                          "Monte Carlo 3σ (Table 2, §4.2), never together with a /requirements "
                          "bound; null: the claims come from /requirements (or, for reference "
                          "paper with none, the paper's four)."});
  r.push_back({.key = "/claims/*",
               .meaning = "One claim: the 3σ of quantity in phase must be below bound_arcsec by "
                          "by_time_s (the end of the phase when it is not given)."});
  r.push_back({.key = "/claims/*/id",
               .type = T::kString,
               .required = true,
               .example = "\"fine_level\"",
               .meaning = "Name of the claim in the report and in platalign check."});
  r.push_back({.key = "/claims/*/phase",
               .type = T::kChoice,
               .choices = {"coarse", "fine"},
               .required = true,
               .example = "\"fine\"",
               .meaning = "Whose attitude error is judged: the coarse result or the fine "
                          "filter's."});
  r.push_back({.key = "/claims/*/quantity",
               .type = T::kChoice,
               .choices = {"level", "azimuth"},
               .required = true,
               .example = "\"level\"",
               .meaning = "level: the larger of α and γ (about N and E); azimuth: β (about U)."});
  r.push_back({.key = "/claims/*/bound_arcsec",
               .type = T::kNumber,
               .required = true,
               .example = "5.0",
               .meaning = "The bound the 3σ must stay below."});
  r.push_back({.key = "/claims/*/by_time_s",
               .type = T::kNumber,
               .nullable = true,
               .example = "480.0",
               .meaning = "Time since t0 by which the bound must hold; judged at the last epoch "
                          "of the phase at or before it; absent or null: the end of the phase."});
  r.push_back({.key = "/claims/*/source",
               .type = T::kString,
               .implicit_default = "\"\"",
               .example = "\"§4.2\"",
               .meaning = "Where the paper says it."});

  // Assumptions ledger.
  r.push_back({.key = "/assumptions",
               .type = T::kList,
               .meaning = "The assumptions ledger: every parameter the paper leaves unstated, "
                          "the value chosen and why; printed verbatim in every report."});
  r.push_back({.key = "/assumptions/*", .meaning = "One entry of the ledger."});
  r.push_back({.key = "/assumptions/*/parameter",
               .type = T::kString,
               .required = true,
               .example = "\"site\"",
               .meaning = "What is assumed."});
  r.push_back({.key = "/assumptions/*/value",
               .type = T::kAny,
               .required = true,
               .example = "\"28.2 N, 112.9 E, 50 m\"",
               .meaning = "The value chosen, any JSON value."});
  r.push_back({.key = "/assumptions/*/reason",
               .type = T::kString,
               .required = true,
               .example = "\"unstated; the authors' institute\"",
               .meaning = "Why this value."});
  return r;
}

const std::vector<CaseKey>& rows() {
  static const std::vector<CaseKey> table = build_rows();
  return table;
}

std::vector<std::string_view> tokens(std::string_view p) {
  std::vector<std::string_view> out;
  while (!p.empty()) {
    p.remove_prefix(1);  // the '/'
    const std::size_t next = p.find('/');
    out.push_back(p.substr(0, next));
    p = next == std::string_view::npos ? std::string_view() : p.substr(next);
  }
  return out;
}

/// `pattern` without its last token ("" for a top-level key).
std::string parent_of(const std::string& pattern) { return pattern.substr(0, pattern.rfind('/')); }

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

/// A value on one line: `[0, 1, 0]`, `{"preset": "static"}`, `16.666666666666668`.
std::string compact(const json& j) {
  if (j.is_array()) {
    std::string s = "[";
    for (std::size_t i = 0; i < j.size(); ++i) s += (i ? ", " : "") + compact(j[i]);
    return s + "]";
  }
  if (j.is_object()) {
    std::string s = "{";
    bool first = true;
    for (auto it = j.begin(); it != j.end(); ++it) {
      s += (first ? "" : ", ") + json(it.key()).dump() + ": " + compact(it.value());
      first = false;
    }
    return s + "}";
  }
  return j.dump();
}

/// `s` with its first letter in upper case.
std::string capitalised(std::string s) {
  if (!s.empty()) s[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(s[0])));
  return s;
}

/// `s` in Markdown code quotes.
std::string code(std::string_view s) {
  std::string out(1, '`');
  out += s;
  out += '`';
  return out;
}

/// A bound of a range as a JSON number: an integer when it is one.
ordered_json bound(double v) {
  if (v == std::trunc(v) && std::abs(v) < 1e15) return static_cast<long long>(v);
  return v;
}

}  // namespace

std::span<const CaseKey> case_keys() { return rows(); }

bool key_pattern_matches(std::string_view pattern, std::string_view pointer) {
  const auto a = tokens(pattern);
  const auto b = tokens(pointer);
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] != b[i] && a[i] != "*" && b[i] != "*") return false;
  return true;
}

const CaseKey* find_case_key(std::string_view pointer) {
  for (const CaseKey& row : rows())
    if (row.key == pointer) return &row;
  for (const CaseKey& row : rows())
    if (key_pattern_matches(row.key, pointer)) return &row;
  return nullptr;
}

std::vector<const CaseKey*> case_key_children(const CaseKey& row) {
  std::vector<const CaseKey*> out;
  if (row.type == T::kList) {
    if (const CaseKey* item = find_case_key(row.key + "/*")) out.push_back(item);
    return out;
  }
  if (row.type != T::kObject) return out;
  const std::size_t depth = tokens(row.key).size();
  for (const CaseKey& c : rows()) {
    const auto t = tokens(c.key);
    if (t.size() == depth + 1 && t.back() != "*" && key_pattern_matches(parent_of(c.key), row.key))
      out.push_back(&c);
  }
  return out;
}

const CaseKey* case_key_form_owner(const CaseKey& row) {
  if (tokens(row.key).size() < 2) return nullptr;
  const CaseKey* owner = find_case_key(parent_of(row.key));
  return owner && case_key_form(row) >= 0 ? owner : nullptr;
}

int case_key_form(const CaseKey& row) {
  if (tokens(row.key).size() < 2) return -1;
  const CaseKey* owner = find_case_key(parent_of(row.key));
  if (!owner) return -1;
  const std::string name(tokens(row.key).back());
  for (std::size_t f = 0; f < owner->forms.size(); ++f)
    if (std::find(owner->forms[f].begin(), owner->forms[f].end(), name) != owner->forms[f].end())
      return static_cast<int>(f);
  return -1;
}

std::string case_key_form_text(const std::vector<std::string>& form) {
  return join(form, " with ");
}

bool case_key_other_form(const CaseKey& row) {
  if (case_key_form(row) < 0 || case_key_in_replaced(row)) return false;
  return !case_defaults().contains(json::json_pointer(row.key));
}

const FieldRange* case_key_range(const CaseKey& row) {
  for (const FieldRange& f : case_ranges())
    if (row.key == f.field) return &f;
  return nullptr;
}

std::string case_key_unit(const CaseKey& row) {
  const FieldRange* f = case_key_range(row);
  return f ? f->unit : row.unit;
}

std::vector<std::string> case_key_presets(const CaseKey& row) {
  for (std::string p = row.key; !p.empty(); p = parent_of(p))
    if (const CaseKey* a = find_case_key(p); a && !a->presets.empty()) return a->presets;
  return {};
}

std::string case_key_list(const CaseKey& row) {
  for (std::string p = parent_of(row.key); !p.empty(); p = parent_of(p))
    if (const CaseKey* a = find_case_key(p); a && a->type == T::kList) return a->key;
  return "";
}

bool case_key_in_replaced(const CaseKey& row) {
  for (std::string p = parent_of(row.key); !p.empty(); p = parent_of(p))
    for (const std::string& k : case_replaced_whole_keys())
      if (key_pattern_matches(p, k)) return true;
  return false;
}

json case_key_default(const CaseKey& row) {
  if (case_key_in_replaced(row) || row.key.find('*') != std::string::npos) return nullptr;
  const json::json_pointer ptr(row.key);
  return case_defaults().contains(ptr) ? case_defaults().at(ptr) : json();
}

std::string case_key_type_text(const CaseKey& row) {
  const std::string n = std::to_string(row.size);
  switch (row.type) {
    case T::kNumber:
      return row.nullable ? "number or null" : "number";
    case T::kInteger:
      return "integer";
    case T::kSeed:
      return "integer";
    case T::kBoolean:
      return "boolean";
    case T::kString:
      return "string";
    case T::kChoice: {
      std::vector<std::string> q;
      for (const std::string& c : row.choices) q.push_back(json(c).dump());
      return "one of " + join(q, ", ") + (row.nullable ? ", or null" : "");
    }
    case T::kVector:
      return n + " numbers, or one number for all";
    case T::kNumberOrVector:
      return "number or " + n + " numbers";
    case T::kTuning:
      return "number or \"from_sensors\"";
    case T::kTuningVector:
      return n + " numbers, one number for all, or \"from_sensors\"";
    case T::kAxis:
      return "axis: \"x\", \"y\", \"z\" or 3 numbers";
    case T::kObject:
      return row.whole_from_sensors ? "object or \"from_sensors\"" : "object";
    case T::kList: {
      const auto items = case_key_children(row);
      const std::string list = row.size == 1  ? std::string("non-empty list of ")
                               : row.size > 1 ? "list of at least " + n + " "
                                              : std::string("list of ");
      const std::string null = row.nullable ? ", or null" : "";
      if (items.empty()) return list + "values" + null;
      if (items[0]->type == T::kObject) return list + "objects" + null;
      if (items[0]->type == T::kAxis) return list + "axes" + null;
      return list + case_key_type_text(*items[0]) + null;
    }
    case T::kAny:
      return "any JSON value";
  }
  return "";
}

std::string case_key_range_text(const CaseKey& row) {
  if (const FieldRange* f = case_key_range(row)) return f->interval();
  if (row.type == T::kSeed) return "[0, 2^64 - 1]";
  return "";
}

std::string case_key_default_text(const CaseKey& row) {
  if (tokens(row.key).back() == "*") return "";  // a list item: the list has the default
  const bool replaced = case_key_in_replaced(row);
  if (replaced) {
    if (row.required) return "required";
    if (!row.implicit_default.empty()) return "absent: " + row.implicit_default;
    return "optional";
  }
  if (case_key_other_form(row)) return "absent (alternative form)";
  const json d = case_key_default(row);
  if (row.required && d.is_null()) return "required";
  if (d.is_object() && !case_replaced_whole_keys().count(row.key)) return "";
  const std::string s = compact(d);
  if (s.size() <= 72) return s;
  return std::to_string(d.size()) + (d.is_array() ? " items" : " keys") + " (see the defaults)";
}

std::string case_key_applies_text(const CaseKey& row) {
  std::vector<std::string> parts;
  if (const auto p = case_key_presets(row); !p.empty())
    parts.push_back((p.size() > 1 ? "presets " : "preset ") + join(p, ", "));
  if (const std::string l = case_key_list(row); !l.empty())
    parts.push_back(row.key == l + "/*" ? "each item of " + l : "in each item of " + l);
  if (const CaseKey* owner = case_key_form_owner(row)) {
    const int f = case_key_form(row);
    std::vector<std::string> others;
    for (std::size_t g = 0; g < owner->forms.size(); ++g)
      if (static_cast<int>(g) != f) others.push_back(case_key_form_text(owner->forms[g]));
    parts.push_back("form " + case_key_form_text(owner->forms[static_cast<std::size_t>(f)]) +
                    " (instead of " + join(others, " or ") + ")");
  }
  return join(parts, "; ");
}

// ---------------------------------------------------------------------------------
// `platalign schema`: plain text.
// ---------------------------------------------------------------------------------

namespace {

/// `text` wrapped at `width` columns, every line indented by `indent`.
std::string wrap(const std::string& text, const std::string& indent, std::size_t width) {
  std::string out, line;
  std::size_t pos = 0;
  auto flush = [&] {
    out += indent + line + "\n";
    line.clear();
  };
  while (pos < text.size()) {
    std::size_t end = text.find(' ', pos);
    if (end == std::string::npos) end = text.size();
    const std::string word = text.substr(pos, end - pos);
    if (!line.empty() && indent.size() + line.size() + 1 + word.size() > width) flush();
    line += (line.empty() ? "" : " ") + word;
    pos = end + 1;
  }
  if (!line.empty()) flush();
  return out;
}

/// "Range: why. Rule: further rules." for a ranged key; "No range: why." for an
/// unranged numeric one; "" otherwise.
std::string range_note(const CaseKey& row) {
  const FieldRange* f = case_key_range(row);
  if (!f) return row.unranged.empty() ? "" : "No range: " + row.unranged + ".";
  std::string s = std::string("Range: ") + f->reason + ".";
  if (*f->rule) s += std::string(" Rule: ") + f->rule + ".";
  return s;
}

}  // namespace

std::string case_reference_text() {
  std::string out =
      "Case keys of platalign-case/1 (docs/case-reference.md; JSON Schema: platalign schema\n"
      "--json-schema). A case file is merged onto the defaults key by key; keys carry their\n"
      "units; `*` is any list index or either schedule phase (coarse, fine); a value outside\n"
      "its range is bad input (exit 2).\n";
  for (const CaseKey& row : rows()) {
    std::vector<std::string> facts = {case_key_type_text(row)};
    if (const std::string u = case_key_unit(row); !u.empty()) facts.push_back("unit " + u);
    if (const std::string r = case_key_range_text(row); !r.empty()) facts.push_back("range " + r);
    if (const std::string d = case_key_default_text(row); !d.empty())
      facts.push_back(
          d == "required" || d == "optional" || d.rfind("absent", 0) == 0 ? d : "default " + d);
    if (const std::string a = case_key_applies_text(row); !a.empty()) facts.push_back(a);
    // The facts on one line (type, unit, range, default), however long; the meaning wrapped.
    out += "\n" + row.key + "\n    " + join(facts, " | ") + "\n" + wrap(row.meaning, "    ", 96);
    if (const std::string note = range_note(row); !note.empty()) out += wrap(note, "    ", 96);
  }
  return out;
}

// ---------------------------------------------------------------------------------
// docs/case-reference.md
// ---------------------------------------------------------------------------------

namespace {

std::string cell(std::string s) {
  std::string out;
  for (const char ch : s) {
    if (ch == '|')
      out += "\\|";
    else
      out += ch;
  }
  return out;
}

std::string md_row(const CaseKey& row) {
  std::string meaning = row.meaning;
  if (const std::string a = case_key_applies_text(row); !a.empty())
    meaning = code(capitalised(a)).append(": ").append(meaning);
  std::string def = case_key_default_text(row);
  if (!def.empty() && def != "required" && def != "optional" && def.rfind("absent", 0) != 0 &&
      def.find("(see the defaults)") == std::string::npos)
    def = code(def);
  if (!row.example.empty() && (case_key_in_replaced(row) || case_key_other_form(row)))
    def += (def.empty() ? "e.g. " : " (e.g. ") + code(row.example) + (def.empty() ? "" : ")");
  return "| `" + row.key + "` | " + cell(case_key_type_text(row)) + " | " +
         cell(case_key_unit(row)) + " | " + case_key_range_text(row) + " | " + cell(def) + " | " +
         cell(meaning) + " |\n";
}

const char* const kTableHead =
    "| key | type | unit | range | default | meaning |\n|---|---|---|---|---|---|\n";

}  // namespace

std::string case_reference_markdown() {
  std::string md =
      "# Case file reference\n\n"
      "Generated from the key table in `src/case_reference.cpp`, the ranges in\n"
      "`src/case_ranges.cpp` and the defaults in `src/case.cpp` (`kDefaultsText`);\n"
      "`platalign schema` prints the same table, `platalign schema --markdown` this page and\n"
      "`platalign schema --json-schema` [`case.schema.json`](case.schema.json).\n"
      "`tests/test_case_reference.cpp` fails when a key of the defaults, a range row or a key\n"
      "the parsers accept has no row here, or when this file or the schema is not current\n"
      "(regenerate both: `PLATALIGN_WRITE_DOCS=1 build/tests/test_case_reference`).\n\n"
      "## How a case is read\n\n"
      "- **Merged onto the defaults.** A case file (`cases/*.json`) gives only what differs\n"
      "  from the defaults (section \"The defaults\" below): objects merge key by key, and a\n"
      "  key that is not in the defaults is rejected (`unknown key`). These keys are replaced\n"
      "  as a whole instead, because their form varies:\n  ";
  {
    std::vector<std::string> q;
    for (const std::string& k : case_replaced_whole_keys()) q.push_back("`" + k + "`");
    md += join(q, ", ");
  }
  md +=
      ".\n"
      "  A case that sets `/schedule/fine` gives the whole schedule, one that sets `/claims`\n"
      "  the whole list.\n"
      "- **Grade presets.** `/grade` (null, or one of ";
  {
    std::vector<std::string> q;
    for (const std::string& g : grade_names()) q.push_back(code(g));
    md += join(q, ", ");
  }
  md +=
      ":\n"
      "  `cases/grades/<grade>.json`, compiled in, each naming its sources) merges the\n"
      "  grade's `accelerometer` and `gyro` sections onto the defaults before the file, so\n"
      "  the file overrides the grade term by term (and a term's form, below).\n"
      "- **Required.** `/name`, `/site/latitude_deg` and `/site/longitude_deg` have no\n"
      "  default (null in the defaults); inside a schedule, a claim or a ledger entry the\n"
      "  keys marked required must be given.\n"
      "- **Vectors.** A key of N numbers takes an array of N numbers or one number for all of\n"
      "  them (`\"mean\": 0.0`). An error term is `{\"enabled\", \"mean\", \"sigma\"}` or\n"
      "  `{\"enabled\", \"mean\", \"three_sigma\"}`, drawn once per run as mean + σ·N(0,1) per\n"
      "  component (three_sigma = 3σ, as data sheets quote a dispersion).\n"
      "- **Alternative forms.** These objects take exactly one of their forms; a file that\n"
      "  gives a key of one form replaces the current form (the defaults' or the grade's),\n"
      "  and must then give every key of that form; keys of two forms together are bad input.\n"
      "  A form's keys that the defaults do not give are marked *absent (alternative form)*.\n";
  for (const CaseKey& row : rows()) {
    if (row.forms.empty()) continue;
    std::vector<std::string> f;
    for (const auto& form : row.forms) {
      std::vector<std::string> q;
      for (const std::string& k : form) q.push_back(code(k));
      f.push_back(join(q, " with "));
    }
    std::string given;
    for (const auto& form : row.forms)
      if (case_defaults().at(json::json_pointer(row.key)).contains(form.front()))
        given = case_key_form_text(form);
    md += "  - `" + row.key + "`: " + join(f, " or ") + " (defaults: " + given + ").\n";
  }
  md +=
      "  The noise forms are a density (ARW in °/√h, VRW in µg/√Hz) or an rms σ in the\n"
      "  noise-equivalent bandwidth B it is quoted in, σ = N √B (docs/conventions.md, Sensor\n"
      "  noise in data-sheet units).\n"
      "- **Filter tuning from the sensors.** Each member of `/fine/P0`, `/fine/Q`, `/fine/R`\n"
      "  is `\"from_sensors\"` (the default) or a number (the two P0 vectors: a number or 3\n"
      "  numbers); `\"P0\": \"from_sensors\"` sets every member of the object. from_sensors\n"
      "  is derived from the case's own sensor model and, for the attitude P0, from the\n"
      "  chosen coarse solver's analytic prediction at the site (docs/conventions.md, Filter\n"
      "  tuning from the sensors).\n"
      "- **Units in key names.** A key's name ends in its unit (`drift_bias_deg_per_h`,\n"
      "  `sigma_ug`, `level_sigma_arcsec`, `_s`, `_m`, `_mps2`): `ug` is µg (1 µg =\n"
      "  9.80665e-6 m/s²), `^2` a square. The loader converts to SI once; everything inside\n"
      "  is SI (docs/conventions.md, Units).\n"
      "- **Ranges.** Every number has a range (below, with its reason): `[a, b]` includes\n"
      "  both ends, `(a, b]` excludes a; for a vector it holds for each component. A value\n"
      "  outside its range, a wrong type, an unknown key or a missing required key is bad\n"
      "  input: `platalign` prints one message naming the file and the key's JSON pointer\n"
      "  and exits 2 before any work.\n"
      "- **Schedule presets.** `/schedule/coarse` and `/schedule/fine` each take a `preset`\n"
      "  that decides their other keys (`*` below is either phase):\n";
  {
    const CaseKey* preset = find_case_key("/schedule/*/preset");
    for (const std::string& p : preset->choices) {
      std::vector<std::string> keys = {"`preset`"};
      for (const CaseKey& row : rows()) {
        const auto ps = case_key_presets(row);
        if (row.key.rfind("/schedule/*/", 0) == 0 && parent_of(row.key) == "/schedule/*" &&
            std::find(ps.begin(), ps.end(), p) != ps.end())
          keys.push_back(code(tokens(row.key).back()) + (row.required ? "" : " (optional)"));
      }
      md += "  - `" + p + "`: " + join(keys, ", ") + ".\n";
    }
  }
  md +=
      "- **Lists.** `*` in `/claims/*/id` is any index of the list.\n\n"
      "## Keys\n";
  // Top-level scalars first, then one section per top-level object or list.
  md += "\n### Top level\n\n" + std::string(kTableHead);
  for (const CaseKey& row : rows())
    if (tokens(row.key).size() == 1 && row.type != T::kObject && row.type != T::kList)
      md += md_row(row);
  for (const CaseKey& head : rows()) {
    if (tokens(head.key).size() != 1 || (head.type != T::kObject && head.type != T::kList))
      continue;
    md += "\n### `" + head.key + "`\n\n" + kTableHead;
    for (const CaseKey& row : rows())
      if (row.key == head.key || row.key.rfind(head.key + "/", 0) == 0) md += md_row(row);
  }

  md +=
      "\n## Ranges\n\n"
      "The loader checks every number against its row of `kRanges` (`src/case_ranges.cpp`).\n"
      "Bounds are generous for any real platform: a value outside is a typo or a unit\n"
      "mistake, never a sensor. Errors are bounded by the coarsest MEMS grade with margin,\n"
      "rates by what a torquer can command, times by one day of alignment.\n\n"
      "| key | range | unit | reason | further rules |\n|---|---|---|---|---|\n";
  for (const CaseKey& row : rows()) {
    if (const FieldRange* f = case_key_range(row))
      md += "| `" + row.key + "` | " + f->interval() + (f->integer ? " integer" : "") + " | " +
            f->unit + " | " + cell(f->reason) + " | " + cell(f->rule) + " |\n";
    else if (!row.unranged.empty())
      md += "| `" + row.key + "` | none | " + row.unit + " | " + cell(row.unranged) + " | |\n";
  }
  md +=
      "\n## Rules that are not intervals\n\n"
      "- `/name`: one safe path component, it names the output folder: 1 to 100 characters\n"
      "  of `A-Z a-z 0-9 . _ -`, not starting with `-`, not `.` or `..`.\n"
      "- `/monte_carlo/seed`: an integer in [0, 2^64 - 1].\n"
      "- `/reference`: `\"none\"` (default) or `\"paper\"`. The claims are the case's own:\n"
      "  each non-null bound of `/requirements` is one claim; an explicit `/claims` list is\n"
      "  the expert form and may not be given together with a requirement bound; with\n"
      "  neither, a `\"paper\"` case is judged on the paper's claims\n"
      "  (`src/data/paper_claims.json`: 10 s and 480 s, so a shorter run is bad input naming\n"
      "  `/reference`) and any other case has none (\"no requirements given\").\n"
      "- `/requirements/*/by_time_s`: null is the end of the phase (the coarse window, the\n"
      "  run); a time is given only with a bound of its phase, inside its phase and not\n"
      "  before its first epoch. A claim's `by_time_s` absent or null is the end of its phase.\n"
      "- `/requirements/accept_inconsistent_filter`: true or false (default false): whether a\n"
      "  fine verdict stands on a filter whose NEES is outside its 95 % band.\n"
      "- Alternative forms: exactly one form per object (a term's `sigma` or `three_sigma`,\n"
      "  a noise's density or its σ); a noise σ needs its `bandwidth_hz`, never silently the\n"
      "  default one: a file that gives `sigma_deg_per_h` or `sigma_ug` without `bandwidth_hz`\n"
      "  is bad input naming the bandwidth.\n"
      "- `\"from_sensors\"`: a derived value that is zero where the key's range excludes zero\n"
      "  (`/fine/R/sigma_ug` with the accelerometer noise off, the attitude P0 with nothing to\n"
      "  predict it), or above the key's range (a coarse azimuth beyond the filter's\n"
      "  small-angle range), is bad input naming the key: give a value. An explicit value more\n"
      "  than a factor ";
  md += format_number(kTuningWarningFactor, 10);
  md +=
      " from the derived one in σ (`kTuningWarningFactor`, src/tuning.hpp), or\n"
      "  zero against non-zero, is a warning on the console and in the report, not an error.\n"
      "- Grade presets: `/grade` is merged before the file, term by term: a file's\n"
      "  `\"noise\": {\"sigma_deg_per_h\": 0.01, \"bandwidth_hz\": 10}` replaces the grade's\n"
      "  ARW, its `\"bias_ug\": {\"enabled\": false}` keeps the grade's dispersion.\n"
      "- Axes (`/schedule/*/axis`, `/schedule/*/axes/*`, `/schedule/*/segments/*/axis`):\n"
      "  `\"x\"`, `\"y\"`, `\"z\"` or 3 finite numbers, not all zero; any magnitude (they are\n"
      "  scaled by their largest component before normalising, so `[1e308, 1e308, 1e308]` is\n"
      "  the diagonal and `[1e-320, 0, 0]` is x).\n"
      "- Memory: `run` (and `bench`) estimate the peak memory of the Monte Carlo: its\n"
      "  statistics, every worker's workspace and the kept run (`monte_carlo_memory()`,\n"
      "  src/montecarlo.hpp; measured against peak RSS in docs/algorithm.md §8) and refuse, exit 2 "
      "naming\n"
      "  `/monte_carlo/runs` or `--runs`, when it exceeds the limit: the machine's physical\n"
      "  memory, or `PLATALIGN_MAX_MEMORY_MB` (MiB) when set.\n"
      "- Work: the truth integration of one run may take at most `/truth/max_steps` CVODE\n"
      "  steps in all (`truth_step_budget()`, src/truth.hpp: every solve of the run together,\n"
      "  so also any one call); a run that needs more fails with the reason \"step budget\n"
      "  exhausted\" and is counted as a failed run. The default, 100000, is 0.5 s of CPU;\n"
      "  the direct integrator takes about 10 steps per torque period, so a direct run of\n"
      "  more than about 10000 periods needs a larger value.\n";

  md +=
      "\n## The defaults\n\n"
      "`kDefaultsText` in `src/case.cpp`, in file form (every report echoes the merged case):\n\n"
      "```json\n";
  std::string defaults = case_defaults_text();
  while (!defaults.empty() && defaults.front() == '\n') defaults.erase(0, 1);
  while (!defaults.empty() && defaults.back() == '\n') defaults.pop_back();
  md += defaults + "\n```\n";

  md +=
      "\n## The JSON Schema in an editor\n\n"
      "[`case.schema.json`](case.schema.json) (JSON Schema draft 2020-12) gives an editor\n"
      "completion, the meaning of each key on hover, and marks unknown keys, wrong types,\n"
      "values out of range, keys of the wrong schedule preset and keys of two alternative\n"
      "forms together. It holds the key table and the ranges, not the rules between keys (a\n"
      "multiple of the torque period, a claim inside the run, `feedback_sign` 1 or -1, a\n"
      "from_sensors value the sensors cannot give): the loader stays the judge. A case file\n"
      "cannot name its schema with `\"$schema\"`, since the loader rejects unknown keys;\n"
      "associate it in the editor instead, e.g. in VS Code's `.vscode/settings.json`:\n\n"
      "```json\n"
      "{\n"
      "  \"json.schemas\": [\n"
      "    {\"fileMatch\": [\"/cases/*.json\", \"/tests/cases/*.json\"],\n"
      "     \"url\": \"./docs/case.schema.json\"}\n"
      "  ]\n"
      "}\n"
      "```\n";
  return md;
}

// ---------------------------------------------------------------------------------
// docs/case.schema.json
// ---------------------------------------------------------------------------------

namespace {

ordered_json number_schema(const CaseKey& row, bool integer) {
  ordered_json s;
  s["type"] = integer ? "integer" : "number";
  if (const FieldRange* f = case_key_range(row)) {
    s[f->lo_open ? "exclusiveMinimum" : "minimum"] = bound(f->lo);
    s["maximum"] = bound(f->hi);
  }
  return s;
}

std::string description(const CaseKey& row) {
  std::string d = row.meaning;
  if (const std::string a = case_key_applies_text(row); !a.empty()) d = capitalised(a) + ". " + d;
  if (const std::string u = case_key_unit(row); !u.empty()) d += " Unit: " + u + ".";
  const FieldRange* f = case_key_range(row);
  if (const std::string r = case_key_range_text(row); !r.empty())
    d += " Range " + r + (f ? std::string(" (") + f->reason + ")" : std::string()) + ".";
  if (f && *f->rule) d += std::string(" Rule: ") + f->rule + ".";
  if (!row.unranged.empty()) d += " No range: " + row.unranged + ".";
  if (row.required) d += " Required.";
  if (!row.implicit_default.empty()) d += " Absent: " + row.implicit_default + ".";
  return d;
}

bool must_appear(const CaseKey& row) {
  if (row.required) return true;
  if (row.type != T::kObject || case_replaced_whole_keys().count(row.key)) return false;
  for (const CaseKey* c : case_key_children(row))
    if (must_appear(*c)) return true;
  return false;
}

ordered_json schema_of(const CaseKey& row);

/// The string "from_sensors" (a tuning value derived from the case's sensors).
ordered_json from_sensors_schema() { return {{"type", "string"}, {"enum", {"from_sensors"}}}; }

/// The properties, required list and additionalProperties of an object with `children`.
ordered_json closed_object(const std::vector<const CaseKey*>& children,
                           const std::string& preset = "") {
  ordered_json s;
  s["type"] = "object";
  ordered_json props = ordered_json::object();
  std::vector<std::string> req;
  for (const CaseKey* c : children) {
    const std::string name(tokens(c->key).back());
    if (!preset.empty() && name == "preset") {
      props[name] = {{"const", preset}};
    } else {
      props[name] = schema_of(*c);
    }
    if (must_appear(*c)) req.push_back(name);
  }
  s["properties"] = props;
  if (!req.empty()) s["required"] = req;
  s["additionalProperties"] = false;
  return s;
}

/// {"anyOf": [{"required": [k]}, ...]}: the object has one of `keys`.
ordered_json any_of_keys(const std::vector<std::string>& keys) {
  ordered_json any = ordered_json::array();
  for (const std::string& k : keys) any.push_back({{"required", {k}}});
  return {{"anyOf", any}};
}

/// The alternative forms of an object: no key of any form (the current form stays), or
/// every key of one form and none of the others.
ordered_json form_branches(const CaseKey& row) {
  std::vector<std::string> all;
  for (const auto& form : row.forms) all.insert(all.end(), form.begin(), form.end());
  ordered_json branches = ordered_json::array();
  ordered_json none;
  none["title"] = "no key of a form: the current form stays (the defaults' or the grade's)";
  none["not"] = any_of_keys(all);
  branches.push_back(none);
  for (const auto& form : row.forms) {
    std::vector<std::string> others;
    for (const std::string& k : all)
      if (std::find(form.begin(), form.end(), k) == form.end()) others.push_back(k);
    ordered_json b;
    b["title"] = "form " + case_key_form_text(form);
    b["required"] = form;
    b["not"] = any_of_keys(others);
    branches.push_back(b);
  }
  return branches;
}

ordered_json object_schema(const CaseKey& row) {
  const auto children = case_key_children(row);
  const auto discriminator =
      std::find_if(children.begin(), children.end(),
                   [](const CaseKey* c) { return !c->presets.empty(); }) != children.end()
          ? std::find_if(children.begin(), children.end(),
                         [](const CaseKey* c) { return tokens(c->key).back() == "preset"; })
          : children.end();
  if (discriminator == children.end()) {
    ordered_json s = closed_object(children);
    if (!row.forms.empty()) s["oneOf"] = form_branches(row);
    return s;
  }
  // Polymorphic by its preset: one closed branch per preset.
  ordered_json s;
  s["type"] = "object";
  s["required"] = {"preset"};
  s["properties"] = {{"preset", schema_of(**discriminator)}};
  ordered_json branches = ordered_json::array();
  for (const std::string& p : (*discriminator)->choices) {
    std::vector<const CaseKey*> in;
    for (const CaseKey* c : children)
      if (c->presets.empty() ||
          std::find(c->presets.begin(), c->presets.end(), p) != c->presets.end())
        in.push_back(c);
    ordered_json b = closed_object(in, p);
    b.erase("type");
    ordered_json titled;
    titled["title"] = "preset " + p;
    for (auto it = b.begin(); it != b.end(); ++it) titled[it.key()] = it.value();
    branches.push_back(titled);
  }
  s["oneOf"] = branches;
  return s;
}

ordered_json schema_of(const CaseKey& row) {
  ordered_json s;
  switch (row.type) {
    case T::kNumber:
      s = number_schema(row, false);
      if (row.nullable) s["type"] = {"number", "null"};
      break;
    case T::kInteger:
      s = number_schema(row, true);
      break;
    case T::kSeed:
      s = {{"type", "integer"},
           {"minimum", 0},
           {"maximum", std::numeric_limits<std::uint64_t>::max()}};
      break;
    case T::kBoolean:
      s = {{"type", "boolean"}};
      break;
    case T::kString:
      s = {{"type", "string"}};
      if (!row.pattern.empty()) s["pattern"] = row.pattern;
      break;
    case T::kChoice: {
      ordered_json values = row.choices;
      if (row.nullable) values.push_back(nullptr);
      s = {{"type", row.nullable ? ordered_json{"string", "null"} : ordered_json("string")},
           {"enum", values}};
      break;
    }
    case T::kTuning:
      s["oneOf"] = {number_schema(row, false), from_sensors_schema()};
      break;
    case T::kTuningVector: {
      const ordered_json one = number_schema(row, false);
      s["oneOf"] = {
          one,
          {{"type", "array"}, {"items", one}, {"minItems", row.size}, {"maxItems", row.size}},
          from_sensors_schema()};
      break;
    }
    case T::kVector:
    case T::kNumberOrVector: {
      const ordered_json one = number_schema(row, false);
      s["oneOf"] = {
          one, {{"type", "array"}, {"items", one}, {"minItems", row.size}, {"maxItems", row.size}}};
      break;
    }
    case T::kAxis:
      s["oneOf"] = {
          {{"type", "string"}, {"enum", {"x", "y", "z"}}},
          {{"type", "array"}, {"items", {{"type", "number"}}}, {"minItems", 3}, {"maxItems", 3}}};
      break;
    case T::kObject:
      s = object_schema(row);
      if (row.whole_from_sensors) s = {{"oneOf", {s, from_sensors_schema()}}};
      break;
    case T::kList: {
      s = {{"type", row.nullable ? ordered_json{"array", "null"} : ordered_json("array")}};
      if (row.size > 0) s["minItems"] = row.size;
      const auto items = case_key_children(row);
      if (!items.empty()) s["items"] = schema_of(*items[0]);
      break;
    }
    case T::kAny:
      s = ordered_json::object();
      break;
  }
  ordered_json out;
  out["description"] = description(row);
  if (const json d = case_key_default(row); !d.is_null() || row.nullable)
    if (!(d.is_object() && !case_replaced_whole_keys().count(row.key))) out["default"] = d;
  if (!row.implicit_default.empty()) out["default"] = json::parse(row.implicit_default);
  for (auto it = s.begin(); it != s.end(); ++it) out[it.key()] = it.value();
  return out;
}

}  // namespace

namespace {

ordered_json case_json_schema_ordered() {
  std::vector<const CaseKey*> top;
  for (const CaseKey& row : rows())
    if (tokens(row.key).size() == 1) top.push_back(&row);
  ordered_json s;
  s["$schema"] = "https://json-schema.org/draft/2020-12/schema";
  s["title"] = "platalign case file (platalign-case/1)";
  s["description"] =
      "A platalign case, merged onto the built-in defaults (docs/case-reference.md). "
      "Generated by `platalign schema --json-schema`; the loader (src/case.cpp) also checks "
      "the rules between keys.";
  const ordered_json body = closed_object(top);
  for (auto it = body.begin(); it != body.end(); ++it) s[it.key()] = it.value();
  return s;
}

}  // namespace

json case_json_schema() { return json::parse(case_json_schema_ordered().dump()); }

std::string case_json_schema_text() { return case_json_schema_ordered().dump(2) + "\n"; }

}  // namespace platalign
