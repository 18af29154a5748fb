#pragma once
/// \file case.hpp
/// The typed case: every parameter of a run or a Monte Carlo, SI inside.
/// Loaded by load_case() (case.cpp) from cases/*.json, whose keys carry their units
/// (e.g. `drift_bias_deg_per_h`). The loader merges the file onto the defaults below,
/// rejects unknown keys, wrong types and out-of-range values with the key path, and
/// keeps the merged document as the echo written into every report.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "earth.hpp"
#include "io/json_reader.hpp"
#include "timeline.hpp"

namespace platalign {

/// Bad input: the message names the file and key path. CLI exit status 2. The one
/// input error of io/json_reader.hpp, under the name the case code has always used.
using CaseError = InputError;

/// A per-run random error term: value = mean + sigma * N(0,1) per component, drawn once
/// per run; `enabled = false` switches the term off (value 0).
template <int N>
struct RandomTerm {
  bool enabled = false;
  Eigen::Matrix<double, N, 1> mean = Eigen::Matrix<double, N, 1>::Zero();   ///< SI
  Eigen::Matrix<double, N, 1> sigma = Eigen::Matrix<double, N, 1>::Zero();  ///< SI
  bool given_as_three_sigma = false;  ///< the file gave `three_sigma` (= 3 sigma) instead
};

/// How a white-noise term was given in the case file (sensor_noise.hpp has the formulas).
enum class NoiseForm {
  kDensity,         ///< ARW (gyro) or VRW (accelerometer)
  kSigmaBandwidth,  ///< an rms sigma with the noise bandwidth it is quoted in
};

/// How an accelerometer sample is formed over one torque period.
enum class SampleKind { kInstantaneous, kPeriodMean };

/// Eq 8-9 accelerometer model. Misalignment: C_p_sa = I + E, E off-diagonal with
/// (xy, xz, yx, yz, zx, zy) = the 6 components (rad).
struct AccelerometerSpec {
  RandomTerm<3> bias;          ///< K_a0, m/s^2
  RandomTerm<3> scale_factor;  ///< diag K_a1, dimensionless
  RandomTerm<3> asymmetry;     ///< diag K_a1*, dimensionless
  RandomTerm<6> misalignment;  ///< C_p_sa off-diagonals, rad
  bool noise_enabled = true;
  double noise_sigma_mps2 = 0.0;  ///< m/s^2, 1 sigma per sample (what the truth draws)
  NoiseForm noise_form = NoiseForm::kSigmaBandwidth;
  double noise_vrw = 0.0;           ///< (m/s^2)/sqrt(Hz), the same noise as a density
  double noise_bandwidth_hz = 0.0;  ///< Hz, as given (kSigmaBandwidth), else 1/T
  SampleKind sample = SampleKind::kInstantaneous;
};

/// Eq 17 gyro drift, Eq 16 torquer errors.
struct GyroSpec {
  RandomTerm<3> drift_bias;  ///< k_g0, rad/s
  RandomTerm<9>
      g_sensitive;  ///< k_g1 (row-major 3x3: gyro axis x specific-force axis), (rad/s)/(m/s^2)
  RandomTerm<9>
      cross_terms;  ///< k_g3 (row-major 3x3: gyro axis x [fx fy, fx fz, fy fz]), (rad/s)/(m/s^2)^2
  bool noise_enabled = true;
  double noise_sigma_rad_per_s = 0.0;  ///< rad/s, 1 sigma, held over each torque period
  NoiseForm noise_form = NoiseForm::kSigmaBandwidth;
  double noise_arw = 0.0;              ///< rad/sqrt(s), the same noise as an angle random walk
  double noise_bandwidth_hz = 0.0;     ///< Hz, as given (kSigmaBandwidth), else 1/T
  RandomTerm<6> torquer_misalignment;  ///< C_sg_p = I + E (same layout as accelerometer), rad
  RandomTerm<3> torquer_scale_factor;  ///< diag Delta K_G, dimensionless
};

/// One segment of a torque schedule: an inertial rate command held for a duration.
struct Segment {
  double duration_s = 0.0;      ///< s, a multiple of the torque period
  Vec3 w_cmd_p = Vec3::Zero();  ///< rad/s, platform axes
};

/// A torque schedule for one phase; segments play in order and repeat if `repeat`.
struct Schedule {
  std::string preset;  ///< "static", "single_axis", "multi_axis" or "segments"
  std::vector<Segment> segments;
  bool repeat = true;
  /// Command at time tau since the start of the phase (rad/s).
  Vec3 command_at(double tau_s) const;
};

struct CoarseSpec {
  std::string solver = "optimal";  ///< an id of coarse_solvers() (coarse.hpp)
  double epoch_a_s = -1.0;         ///< s; < 0: first sample of the window (paper/triad)
  double epoch_b_s = -1.0;         ///< s; < 0: last sample of the window (paper/triad)
  /// The two epochs the two-epoch solvers use (s): the set ones, else the window's first
  /// sample (T) and last sample (the window's end).
  double epoch_a_or_first(double torque_period_s) const {
    return epoch_a_s > 0 ? epoch_a_s : torque_period_s;
  }
  double epoch_b_or_last(double window_end_s) const {
    return epoch_b_s > 0 ? epoch_b_s : window_end_s;
  }
  int stride = 1;                   ///< optimal: use every stride-th sample
  double min_separation_rad = 0.0;  ///< rad, least angle between the gravity directions
  double history_step_s = 0.5;      ///< s, spacing of the coarse error history
};

/// A sensor error the fine filter estimates beside Eq 20's states, selected by the case's
/// /fine/augment (the model: fine_augmented.hpp): a random constant, as the truth draws it.
enum class AugmentKind {
  kTorquerScaleFactor,   ///< diag Delta K_G (Eq 16), 3
  kTorquerMisalignment,  ///< C_sg_p = I + E, the 6 off-diagonals (Eq 16)
  kGSensitiveDrift,      ///< k_g1, row-major 3x3 (Eq 17)
  kDriftCrossTerms,      ///< k_g3, row-major 3x3 on [fx fy, fx fz, fy fz] (Eq 17)
  kAccScaleFactor,       ///< diag K_a1 (Eq 8)
  kAccAsymmetry,         ///< diag K_a1* (Eq 8)
  kAccMisalignment,      ///< C_p_sa = I + E, the 6 off-diagonals (Eq 9)
};
/// The /fine/augment name of a block ("torquer_scale_factor", ...).
const char* to_string(AugmentKind k);

/// One estimated sensor-error block: its prior comes from the sensor model (/accelerometer,
/// /gyro), so the filter is told what the data sheet says and nothing else.
struct AugmentSpec {
  AugmentKind kind = AugmentKind::kTorquerScaleFactor;
  std::vector<double> x0;     ///< initial estimate: the term's mean, SI
  std::vector<double> sigma;  ///< P0 1-sigma of each component: the term's sigma, SI
  std::string source;  ///< the sensor term it comes from, e.g. /gyro/torquer_scale_factor_ppm
  bool truth_enabled = true;  ///< whether that term is on in the truth model
};

struct FineSpec {
  double P0_level_sigma_rad = 0.0;               ///< rad, about N and E
  double P0_azimuth_sigma_rad = 0.0;             ///< rad, about U
  Vec3 P0_drift_sigma_rad_per_s = Vec3::Zero();  ///< rad/s
  Vec3 P0_acc_bias_sigma_mps2 = Vec3::Zero();    ///< m/s^2
  double Q_gyro_noise_sigma_rad_per_s = 0.0;     ///< rad/s held per torque period
  double Q_drift_rw_psd = 0.0;                   ///< (rad/s)^2/s
  double Q_acc_bias_rw_psd = 0.0;                ///< (m/s^2)^2/s
  double R_sigma_mps2 = 0.0;                     ///< m/s^2 per axis
  bool feedback_drift = false;
  /// +1: Eq 21 in the consistent form; -1 flips it (diagnostic for the convention test).
  int feedback_sign = 1;
  /// The sensor-error blocks estimated beside phi, D_F, K_a0, in state order (empty: the
  /// paper's 9-state filter).
  std::vector<AugmentSpec> augment;
  /// States of the filter: 9 plus the augmented blocks' components.
  int states() const;
  /// Degrees of freedom of its NEES: 9 plus the augmented components with a prior sigma
  /// > 0 (one of sigma 0 stays at its mean with zero variance and zero error).
  int nees_dof() const;
};

/// Initial attitude dispersion: C_p_n(0) = R_U(azimuth) R_E(pitch) R_N(roll),
/// each angle uniform in [center - half_range, center + half_range].
struct InitialAttitudeSpec {
  double roll_center_rad = 0.0, pitch_center_rad = 0.0, azimuth_center_rad = 0.0;
  double level_half_range_rad = 0.0;
  double azimuth_half_range_rad = 0.0;
};

enum class TruthIntegrator { kFactored, kDirect };

struct TruthSpec {
  TruthIntegrator integrator = TruthIntegrator::kFactored;
  double rtol = 1e-12;
  double atol_rad = 1e-14;  ///< rad
  long max_steps = 100000;
};

/// A claim as data: the 3-sigma of `quantity` in `phase` must be below `bound_rad` by
/// `by_time_s` (time since the start of alignment). Made from the user's /requirements,
/// from an explicit /claims list, or -- for a case with "reference": "paper" and neither --
/// the paper's four claims (src/data/paper_claims.json).
struct Claim {
  std::string id;
  std::string phase;       ///< "coarse" or "fine"
  std::string quantity;    ///< "level" (max of alpha, gamma) or "azimuth" (beta)
  double bound_rad = 0.0;  ///< rad
  double by_time_s = 0.0;  ///< s; resolved: a time not given is the end of the phase
  std::string source;      ///< where the claim comes from ("requirements", the paper's text)
};

/// What a case is compared with: its own requirements only ("none"), or also the paper
/// ("paper": the paper's claims when the case states none, and its Table 2 in the report).
enum class Reference { kNone, kPaper };
const char* to_string(Reference r);

/// Where the case's claims come from.
enum class ClaimsFrom { kNone, kRequirements, kClaims, kPaper };
const char* to_string(ClaimsFrom f);

/// How the verdicts treat the fine filter (verdict.hpp): a fine verdict on a filter whose
/// NEES is outside its 95 % band is indeterminate unless the case accepts that.
struct RequirementsSpec {
  bool accept_inconsistent_filter = false;
};

/// The range of /monte_carlo/runs (and of the `--runs` that replaces it).
inline constexpr int kMinMonteCarloRuns = 1;
inline constexpr int kMaxMonteCarloRuns = 10000000;

struct MonteCarloSpec {
  std::uint64_t seed = 1;  ///< any of 0 ... 2^64-1
  int runs = 1000;         ///< kMinMonteCarloRuns ... kMaxMonteCarloRuns
  /// Fraction of failed runs, in [0, 1], with which a claim may still pass (verdict.hpp).
  double failed_run_allowance = 0.0;
};

/// One value of the filter tuning (/fine/P0, /Q, /R): the one used, where it came from,
/// and what the case's own sensor model and coarse solver say it should be (tuning.hpp).
struct TuningEntry {
  std::string key;            ///< JSON pointer of the value, e.g. /fine/P0/azimuth_sigma_arcsec
  std::string unit;           ///< the key's file unit
  double used = 0.0;          ///< in the file unit
  double truth_model = 0.0;   ///< what "from_sensors" gives, in the file unit
  bool from_sensors = false;  ///< true: `used` is `truth_model`
  std::string basis;          ///< where truth_model comes from, in words
  std::string warning;        ///< non-empty: explicit value and truth model disagree
};

struct Case {
  std::string name;
  std::string description;
  Site site;
  GravityModel gravity;
  TimingSpec timing;
  InitialAttitudeSpec initial_attitude;
  AccelerometerSpec accelerometer;
  GyroSpec gyro;
  Schedule coarse_schedule;
  Schedule fine_schedule;
  CoarseSpec coarse;
  FineSpec fine;
  TruthSpec truth;
  MonteCarloSpec monte_carlo;
  Reference reference = Reference::kNone;
  RequirementsSpec requirements;
  ClaimsFrom claims_from = ClaimsFrom::kNone;
  std::vector<Claim> claims;        ///< may be empty: "no requirements given"
  std::string grade;                ///< /grade: a preset of cases/grades/, or empty
  std::vector<TuningEntry> tuning;  ///< every P0, Q, R value (filled by parse_case)
  nlohmann::json assumptions = nlohmann::json::array();  ///< the ledger, echoed verbatim
  nlohmann::json echo;  ///< merged document (file + defaults), in the file's units

  int torque_periods() const;      ///< total number of torque periods (Timeline::periods)
  int coarse_periods() const;      ///< torque periods in the coarse window
  int periods_per_filter() const;  ///< torque periods per filter period
  int filter_epochs() const;       ///< filter epochs in the fine phase
  Timeline timeline() const;       ///< every time grid of a run (timeline.hpp)
  /// Command over torque period k (1-based: covers ((k-1)T, kT]), from the schedules.
  Vec3 command_for_period(int k) const;
  /// command_for_period(k) for k = 1..K at [k-1], filled by parse_case().
  std::vector<Vec3> commands;
};

/// The built-in defaults in file form (units in key names).
const nlohmann::json& case_defaults();
/// The same as written in src/case.cpp (kDefaultsText, key order and layout kept).
const char* case_defaults_text();
/// The keys a case file replaces as a whole instead of merging key by key (polymorphic
/// or list-valued: the schedule phases, /claims, /assumptions, the nullable epochs).
const std::set<std::string>& case_replaced_whole_keys();

/// An object whose keys come in alternative forms, exactly one per object (a file that
/// gives a key of one form replaces the current form): its pointer and each form's keys.
struct CaseAlternativeForms {
  std::string path;
  std::vector<std::vector<std::string>> forms;
};
/// Every such object, as the loader applies them (the error terms, the two noises).
std::vector<CaseAlternativeForms> case_alternative_forms();

/// Parse a case document. `origin` names the file in messages. Throws CaseError.
Case parse_case(const nlohmann::json& doc, const std::string& origin);

/// The sensor grade presets (cases/grades/*.json, compiled in), by name.
std::vector<std::string> grade_names();
/// A grade's document; an unknown name is bad input at /grade of `origin`.
const nlohmann::json& grade_document(const std::string& name, const std::string& origin);

/// Read and parse a case file. Throws CaseError (unreadable, malformed, invalid).
Case load_case(const std::string& path);

const char* to_string(SampleKind s);
const char* to_string(NoiseForm f);

}  // namespace platalign
