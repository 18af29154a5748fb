#define BOOST_TEST_MODULE observability
// Unit tests of src/observability.hpp: the Gramian analysis against the analytic cases of
// a platform without earth rotation (static: 4 unobservable directions including the
// azimuth and the azimuth drift; rotation about the vertical: the attitude and drift along
// the axis, and the drift across it against the bias; multi-axis: only the azimuth), and on
// the rotating earth (multi-axis: full rank), against an independent brute-force Gramian and the
// Kalman covariance recursion, and on the shipped cases (the rotating earth).
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "case.hpp"
#include "fine.hpp"
#include "observability.hpp"
#include "support/run_cli.hpp"
#include "support/temp_dir.hpp"
#include "units.hpp"

using namespace platalign;
using namespace platalign::test;
namespace u = units;

namespace {

constexpr double kG = 9.8;
constexpr double kT = 0.1;      // torque period, s
constexpr int kPerFilter = 10;  // torque periods per 1 s filter epoch
constexpr double kRate = 6.0 * u::deg_per_s;

const Vec3 kUp_n(0, 1, 0);  // n is N-U-E

/// P0 and R of the paper baseline's tuning (diagonal: 10" level, 100" azimuth with the
/// platform y up, 0.01/3 deg/h, 50/3 ug; R 0.1 ug).
MatX baseline_P0() {
  VecX s(9);
  s << 10 * u::arcsec, 100 * u::arcsec, 10 * u::arcsec, Vec3::Constant(0.01 / 3 * u::deg_per_h),
      Vec3::Constant(50.0 / 3 * u::micro_g);
  return s.cwiseAbs2().asDiagonal();
}

/// A platform without earth rotation: the computed frame turns at w_c(t) (c axes) from
/// C_c_n = I, gravity fixed in n. Epochs every second for `epochs` s.
template <class Rate>
ObservabilityModel flat_earth_model(int epochs, Rate w_at) {
  ObservabilityModel m;
  m.P0 = baseline_P0();
  m.R = (0.1 * u::micro_g) * (0.1 * u::micro_g) * MatX::Identity(3, 3);
  m.blocks.assign(kStateLayout.begin(), kStateLayout.end());
  Mat3 C_n_c = Mat3::Identity();  // c -> n
  const ProcessNoise none{};
  for (int j = 1; j <= epochs; ++j) {
    FilterTransition ft;
    for (int k = 0; k < kPerFilter; ++k) {
      const double t = (j - 1) + k * kT;
      const Vec3 w = w_at(t + 0.5 * kT);
      ft.append(period_transition(w, kT), none, kT);
      C_n_c = C_n_c * exp_so3(w * kT);
    }
    const Vec3 g_c = C_n_c.transpose() * (kG * kUp_n);  // the specific force, up
    m.t_s.push_back(j);
    m.Phi.emplace_back(ft.Phi());
    m.H.emplace_back(measurement_jacobian(g_c));
  }
  m.axes = {{"the vertical", Vec3::UnitY()},
            {"platform x", Vec3::UnitX()},
            {"platform y", Vec3::UnitY()},
            {"platform z", Vec3::UnitZ()}};
  return m;
}

/// The model in prior-sigma units (x = S x_n, S = sqrt diag P0), where the dense
/// algebra below is well conditioned.
ObservabilityModel normalised(const ObservabilityModel& m) {
  ObservabilityModel n = m;
  const VecX S = m.P0.diagonal().cwiseSqrt();
  const MatX D = S.asDiagonal(), Di = S.cwiseInverse().asDiagonal();
  n.P0 = Di * m.P0 * Di;
  for (std::size_t j = 0; j < m.Phi.size(); ++j) {
    n.Phi[j] = Di * m.Phi[j] * D;
    n.H[j] = m.H[j] * D;
  }
  return n;
}

/// The Gramian and the posterior of x_0 written out directly in prior-sigma units:
/// W = sum Psi^T H^T R^-1 H Psi, P_post = (P0^-1 + W)^-1, with dense inverses (the
/// analysis uses a Cholesky-whitened eigen-decomposition instead).
struct BruteForce {
  MatX W, P_post;
};
BruteForce brute_force(const ObservabilityModel& m_si) {
  const ObservabilityModel m = normalised(m_si);
  BruteForce b;
  const int n = m.states();
  b.W = MatX::Zero(n, n);
  MatX Psi = MatX::Identity(n, n);
  const MatX Ri = m.R.inverse();
  for (std::size_t j = 0; j < m.Phi.size(); ++j) {
    Psi = m.Phi[j] * Psi;
    b.W += Psi.transpose() * m.H[j].transpose() * Ri * m.H[j] * Psi;
  }
  b.P_post = (m.P0.inverse() + b.W).inverse();
  return b;
}

/// The Kalman filter's covariance recursion without process noise (Joseph form, prior-sigma
/// units), mapped back to x_0: P(x_0 | z_1..z_E) = Psi^-1 P_E Psi^-T.
MatX kalman_x0_posterior(const ObservabilityModel& m_si) {
  const ObservabilityModel m = normalised(m_si);
  const int n = m.states();
  MatX P = m.P0, Psi = MatX::Identity(n, n);
  for (std::size_t j = 0; j < m.Phi.size(); ++j) {
    P = m.Phi[j] * P * m.Phi[j].transpose();
    Psi = m.Phi[j] * Psi;
    const MatX S = m.H[j] * P * m.H[j].transpose() + m.R;
    const MatX K = P * m.H[j].transpose() * S.inverse();
    const MatX IKH = MatX::Identity(n, n) - K * m.H[j];
    P = IKH * P * IKH.transpose() + K * m.R * K.transpose();
  }
  const MatX Pi = Psi.inverse();
  return Pi * P * Pi.transpose();
}

int state(int block, int axis) { return kStateLayout[block].offset + axis; }
const int kPhiY = state(0, 1), kDriftX = state(1, 0), kDriftY = state(1, 1), kDriftZ = state(1, 2),
          kBiasX = state(2, 0), kBiasZ = state(2, 2);

bool lists(const ObservabilityResult& r, const std::string& name) {
  return std::find(r.unobservable.begin(), r.unobservable.end(), name) != r.unobservable.end();
}

std::string case_path(const char* name) {
  return std::string(PLATALIGN_SOURCE_DIR) + "/cases/" + name + ".json";
}

}  // namespace

BOOST_AUTO_TEST_CASE(
    static_flat_earth_loses_the_azimuth_the_azimuth_drift_and_two_tilt_bias_pairs) {
  // z = [g x](phi_0 + D t) + b with g fixed: phi_y, D_y invisible, b_x + g phi_z and
  // b_z - g phi_x seen only as sums: rank 9 - 4 = 5.
  const ObservabilityModel m = flat_earth_model(200, [](double) { return Vec3::Zero(); });
  const ObservabilityResult r = analyse_observability(m);
  BOOST_TEST(r.structural_rank == 5);
  // Zero but for rounding: lambda_max ~ 1e8 in the eigen-decomposition.
  BOOST_TEST(r.degree.back()(kPhiY) < 1e-7);
  BOOST_TEST(r.degree.back()(kDriftY) < 1e-7);
  BOOST_TEST(r.degree.back()(kDriftX) > 0.99);  // the tilt grows as D t
  BOOST_TEST(r.degree.back()(kDriftZ) > 0.99);
  BOOST_TEST(std::isnan(r.t_observable_s[kDriftY]));
  BOOST_TEST(lists(r, "gyro drift along the vertical"));
  BOOST_TEST(lists(r, "attitude error along the vertical"));
  // Every null direction is a null vector of the brute-force Gramian (prior-sigma units).
  const BruteForce b = brute_force(m);
  int nulls = 0;
  for (const auto& d : r.directions)
    if (d.lambda <= kRankTolerance * r.directions.front().lambda) {
      ++nulls;
      BOOST_TEST(d.u.dot(b.W * d.u) <= 1e-9 * r.directions.front().lambda);
    }
  BOOST_TEST(nulls == 4);
}

BOOST_AUTO_TEST_CASE(rotation_about_the_vertical_loses_the_attitude_and_drift_along_it) {
  // phi_y' = D_y whatever the rate about y, and g_c stays on y: both stay unseen. The
  // rotation separates the bias from the tilt, but a horizontal drift D_h now holds the
  // tilt at the constant (D_h x w)/|w|^2, which the bias b_h mimics: two more null
  // directions, mostly drift (its prior is the tighter in bias units): rank 9 - 4 = 5.
  ObservabilityModel m = flat_earth_model(200, [](double) { return Vec3(0, kRate, 0); });
  m.axes.insert(m.axes.begin(), {"the rotation axis (platform y)", Vec3::UnitY()});
  const ObservabilityResult r = analyse_observability(m);
  BOOST_TEST(r.structural_rank == 5);
  BOOST_TEST(r.degree.back()(kPhiY) < 1e-7);
  BOOST_TEST(r.degree.back()(kDriftY) < 1e-7);
  BOOST_TEST(r.degree.back()(kDriftX) < 0.01);
  BOOST_TEST(r.degree.back()(kDriftZ) < 0.01);
  BOOST_TEST(r.degree.back()(kBiasX) > 0.999);
  BOOST_TEST(r.degree.back()(kBiasZ) > 0.999);
  BOOST_TEST(lists(r, "gyro drift along the rotation axis (platform y) = the vertical"));
  BOOST_TEST(lists(r, "attitude error along the rotation axis (platform y) = the vertical"));
  BOOST_TEST(r.unobservable.size() == 4u);
}

BOOST_AUTO_TEST_CASE(multi_axis_rotation_leaves_only_the_azimuth_to_the_earth_rate) {
  // 60 s about y, then x, then z, repeated: every drift and bias is modulated, every tilt
  // seen; only the attitude about gravity stays unseen by accelerometers on a
  // non-rotating earth (rank 8). The rotating earth's cases below reach full rank.
  const ObservabilityModel m = flat_earth_model(360, [](double t) {
    const int seg = static_cast<int>(t / 60.0) % 3;
    return Vec3(seg == 1 ? kRate : 0, seg == 0 ? kRate : 0, seg == 2 ? kRate : 0);
  });
  const ObservabilityResult r = analyse_observability(m);
  BOOST_TEST(r.structural_rank == 8);
  BOOST_REQUIRE(r.unobservable.size() == 1u);
  BOOST_TEST(r.unobservable.front() == "attitude error along the vertical");
  for (int i = 0; i < 9; ++i)
    if (i != kPhiY) BOOST_TEST(r.degree.back()(i) > 0.9, "state " << i);
}

BOOST_AUTO_TEST_CASE(degrees_equal_the_dense_posterior_and_the_kalman_recursion) {
  for (bool rotating : {false, true}) {
    const ObservabilityModel m = flat_earth_model(
        120, [rotating](double) { return rotating ? Vec3(0, kRate, 0) : Vec3::Zero(); });
    const ObservabilityResult r = analyse_observability(m);
    const MatX dense = brute_force(m).P_post;
    const MatX kalman = kalman_x0_posterior(m);
    for (int i = 0; i < 9; ++i) {
      // Prior-sigma units: the prior variance is 1. Degrees are in [0, 1]; absolute 1e-7.
      BOOST_TEST(std::abs(r.degree.back()(i) - (1.0 - dense(i, i))) <= 1e-7);
      BOOST_TEST(std::abs(r.degree.back()(i) - (1.0 - kalman(i, i))) <= 1e-7);
    }
  }
}

BOOST_AUTO_TEST_CASE(eigenvalues_are_independent_of_the_state_units) {
  // lambda is the ratio of two informations: rescaling a state (its unit) changes nothing.
  const ObservabilityModel m = flat_earth_model(100, [](double) { return Vec3(0, kRate, 0); });
  ObservabilityModel scaled = m;
  VecX s = VecX::Ones(9);
  s.segment<3>(3).setConstant(3600.0 / u::deg);  // drift in deg/h instead of rad/s
  const MatX D = s.asDiagonal(), Di = s.cwiseInverse().asDiagonal();
  scaled.P0 = D * m.P0 * D;
  for (std::size_t j = 0; j < m.Phi.size(); ++j) {
    scaled.Phi[j] = D * m.Phi[j] * Di;
    scaled.H[j] = m.H[j] * Di;
  }
  const ObservabilityResult a = analyse_observability(m), b = analyse_observability(scaled);
  for (int k = 0; k < 9; ++k)
    BOOST_TEST(std::abs(a.directions[k].lambda - b.directions[k].lambda) <=
               1e-7 * a.directions[k].lambda + 1e-9 * a.directions[0].lambda);
}

BOOST_AUTO_TEST_CASE(directions_are_named_by_block_and_axis) {
  const std::vector<StateBlock> blocks(kStateLayout.begin(), kStateLayout.end());
  const std::vector<NamedAxis> axes = {{"the rotation axis (platform y)", Vec3::UnitY()},
                                       {"the vertical", Vec3::UnitY()},
                                       {"platform x", Vec3::UnitX()},
                                       {"platform z", Vec3::UnitZ()}};
  VecX e = VecX::Zero(9);
  e(kDriftY) = -1.0;  // the sign of a direction does not matter
  BOOST_TEST(name_direction(e, blocks, axes) ==
             "gyro drift along the rotation axis (platform y) = the vertical");
  e.setZero();
  e(kBiasX) = 1.0;
  BOOST_TEST(name_direction(e, blocks, axes) == "accelerometer bias along platform x");
  e.setZero();
  e(kDriftX) = 0.6;
  e(kDriftZ) = 0.8;
  BOOST_TEST(name_direction(e, blocks, axes) ==
             "gyro drift across the rotation axis (platform y), direction platform (0.6, 0, 0.8)");
  e.setZero();
  e(kPhiY) = std::sqrt(0.7);
  e(kBiasX) = std::sqrt(0.3);
  BOOST_TEST(name_direction(e, blocks, axes) ==
             "attitude error along the rotation axis (platform y) = the vertical 70 % + "
             "accelerometer bias along platform x 30 %");
}

BOOST_AUTO_TEST_CASE(bad_models_are_refused) {
  ObservabilityModel m = flat_earth_model(5, [](double) { return Vec3::Zero(); });
  ObservabilityModel no_prior = m;
  no_prior.P0(4, 4) = 0.0;
  BOOST_CHECK_THROW(analyse_observability(no_prior), std::invalid_argument);
  ObservabilityModel short_H = m;
  short_H.H.pop_back();
  BOOST_CHECK_THROW(analyse_observability(short_H), std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(the_rotating_earth_cases) {
  // On the rotating earth gravity sweeps through the inertially held platform, so the
  // azimuth is seen even on a static base; what the schedules still cannot see:
  const ObservabilityResult baseline =
      analyse_observability(observability_model(load_case(case_path("paper_baseline"))));
  BOOST_TEST(baseline.structural_rank == 9);
  BOOST_REQUIRE(baseline.unobservable.size() == 2u);  // the drift across the rotation axis
  for (const auto& n : baseline.unobservable)
    BOOST_TEST(n.rfind("gyro drift across the rotation axis (platform y)", 0) == 0, n);
  BOOST_TEST(baseline.degree.back()(kDriftY) > 0.9);  // along it: the azimuth's growth
  // Full rank on the rotating earth: gravity sweeps through the platform and shows the
  // azimuth a flat earth hides.

  const ObservabilityResult multi =
      analyse_observability(observability_model(load_case(case_path("multi_axis"))));
  BOOST_TEST(multi.structural_rank == 9);
  BOOST_TEST(multi.unobservable.empty());

  const ObservabilityModel sm = observability_model(load_case(case_path("static_fine")));
  const ObservabilityResult st = analyse_observability(sm);
  BOOST_TEST(lists(st, "accelerometer bias along platform x"));  // north bias = east tilt
  BOOST_TEST(st.degree.back()(kBiasX) < 0.2);
  // The analysis of a case model agrees with the Kalman recursion on it too.
  const MatX kalman = kalman_x0_posterior(sm);
  for (int i = 0; i < 9; ++i)
    BOOST_TEST(std::abs(st.degree.back()(i) - (1.0 - kalman(i, i))) <= 1e-6);
}

BOOST_AUTO_TEST_CASE(command_writes_the_document_csv_and_pages_and_refuses_bad_input) {
  TempDir tmp;
  const std::string out = (tmp.path / "obs").string();
  const CliResult r = run_cli("observability " + case_path("static_fine") + " " +
                              case_path("paper_baseline") + " --out " + out);
  BOOST_REQUIRE_MESSAGE(r.status == 0, r.output);
  BOOST_TEST(r.output.find("paper_baseline (single-axis about platform y") != std::string::npos);
  std::ifstream in(out + "/observability.json");
  const nlohmann::json doc = nlohmann::json::parse(in);
  BOOST_TEST(doc.at("schema") == "platalign-observability/1");
  BOOST_REQUIRE(doc.at("cases").size() == 2u);
  const auto& c1 = doc.at("cases").at(1);
  BOOST_TEST(c1.at("rank").at("structural") == 9);
  BOOST_TEST(c1.at("series").at("degree").size() == 470u);
  BOOST_TEST(c1.at("states").size() == 9u);
  BOOST_TEST(std::filesystem::exists(out + "/plots/observability_sigma_1.svg"));
  BOOST_TEST(std::filesystem::exists(out + "/index.html"));
  std::ifstream csv(out + "/observability.csv");
  std::size_t lines = 0;
  for (std::string l; std::getline(csv, l);) ++lines;
  BOOST_TEST(lines == 1 + 2 * 470 * 9u);  // case_index,case,t_s,state,degree,sigma_ratio

  // A case the linearisation does not cover and a bad case: exit 2, file named, nothing written.
  const std::string text = [] {
    std::ifstream f(case_path("paper_baseline"));
    return std::string(std::istreambuf_iterator<char>(f), {});
  }();
  nlohmann::json pm = nlohmann::json::parse(text);
  pm["accelerometer"]["sample"] = "period_mean";
  const std::string pm_file = tmp.write("period_mean.json", pm.dump());
  const std::string out2 = (tmp.path / "obs2").string();
  const CliResult bad = run_cli("observability " + pm_file + " --out " + out2);
  BOOST_TEST(bad.status == 2, bad.output);
  BOOST_TEST(bad.output.find("period_mean.json") != std::string::npos, bad.output);
  BOOST_TEST(!std::filesystem::exists(out2));
  nlohmann::json neg = nlohmann::json::parse(text);
  neg["fine"]["R"]["sigma_ug"] = -1.0;
  const std::string neg_file = tmp.write("negative.json", neg.dump());
  const CliResult bad2 = run_cli("observability " + neg_file + " --out " + out2);
  BOOST_TEST(bad2.status == 2, bad2.output);
  BOOST_TEST(bad2.output.find("/fine/R/sigma_ug") != std::string::npos, bad2.output);
  BOOST_TEST(!std::filesystem::exists(out2));
}

BOOST_AUTO_TEST_CASE(a_zero_prior_is_bad_input_naming_the_case) {
  // A state known exactly (P0 sigma 0) cannot be weighed against its prior: exit 2, the
  // case file and /fine/P0 named, nothing written.
  TempDir tmp;
  std::ifstream in(case_path("paper_baseline"));
  nlohmann::json doc = nlohmann::json::parse(in);
  doc["fine"]["P0"]["drift_sigma_deg_per_h"] = 0.0;
  const std::string file = tmp.write("zero_p0.json", doc.dump());
  const std::string out = (tmp.path / "out").string();
  const CliResult r = run_cli("observability " + file + " --out " + out);
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(r.output.find("zero_p0.json: /fine/P0: ") != std::string::npos, r.output);
  BOOST_TEST(!std::filesystem::exists(out));
}

// The augmented filter's model (docs/algorithm.md §11) on the rotating earth, y, x, z at
// 6 deg/s: two symmetries of the sensors make exact null directions of its Gramian.
//  1. A common rotation delta of the accelerometer triad and the torquer axes: E_a = [d x],
//     E_G = -[d x] and phi = d is a perfect platform in the frame the sensors define.
//  2. A drift along axis a and, in every segment, the torquer error that adds a constant
//     rate about a: dK_a about a itself, E_ab about each other axis b (E_G w_cmd), all
//     -D_a / w: the rate about a is unchanged in every segment.
// Both are checked as W v = 0 with W = sum Psi^T H^T R^-1 H Psi built here from the
// model's Phi and H (not the analysis' eigensolver), against W's own scale; a wrong sign of
// either part leaves v far from the null space.
BOOST_AUTO_TEST_CASE(augmented_model_has_the_two_symmetries_of_the_sensors) {
  nlohmann::json d = nlohmann::json::parse(
      R"({"name": "aug", "site": {"latitude_deg": 28.2, "longitude_deg": 112.9},
    "timing": {"coarse_duration_s": 10.0, "total_duration_s": 190.0},
    "accelerometer": {"misalignment_arcsec": {"enabled": true, "mean": 0.0, "sigma": 5.0}},
    "gyro": {"torquer_misalignment_arcsec": {"enabled": true, "mean": 0.0, "sigma": 5.0},
             "torquer_scale_factor_ppm": {"enabled": true, "mean": 0.0, "sigma": 10.0}},
    "schedule": {"coarse": {"preset": "static"},
                 "fine": {"preset": "multi_axis", "axes": ["y", "x", "z"], "rate_deg_per_s": 6.0,
                          "segment_s": 60.0}},
    "fine": {"augment": ["torquer_scale_factor", "torquer_misalignment", "acc_misalignment"]},
    "claims": []})");
  const Case c = parse_case(d, "aug.json");
  const ObservabilityModel m = observability_model(c);
  const int n = m.states();
  BOOST_REQUIRE(n == 9 + 3 + 6 + 6);
  const MatX Rinv = m.R.inverse();
  MatX Psi = MatX::Identity(n, n), W = MatX::Zero(n, n);
  for (std::size_t j = 0; j < m.Phi.size(); ++j) {
    Psi = (m.Phi[j] * Psi).eval();
    const MatX HP = m.H[j] * Psi;
    W += HP.transpose() * Rinv * HP;
  }
  // The scale: W in the prior's units (so that every state counts alike).
  const VecX s = m.P0.diagonal().cwiseSqrt();
  const MatX Ws = s.asDiagonal() * W * s.asDiagonal();
  const double lmax = Eigen::SelfAdjointEigenSolver<MatX>(Ws).eigenvalues().maxCoeff();
  auto rayleigh = [&](const VecX& v) {  // of v in physical units, relative to lambda_max
    const VecX vs = v.cwiseQuotient(s);
    return (v.transpose() * W * v).value() / (lmax * vs.squaredNorm());
  };
  const int kG = 9 + 3, kA = 9 + 3 + 6;  // torquer misalignment, accelerometer misalignment
  const auto skew_components = [](const Vec3& dl) {  // (xy, xz, yx, yz, zx, zy) of [d x]
    return Eigen::Matrix<double, 6, 1>(-dl.z(), dl.y(), dl.z(), -dl.x(), -dl.y(), dl.x());
  };
  for (int a = 0; a < 3; ++a) {
    const Vec3 dl = 5.0 * u::arcsec * Vec3::Unit(a);
    VecX v = VecX::Zero(n);
    v.segment<3>(kPhi) = dl;
    v.segment<6>(kG) = -skew_components(dl);
    v.segment<6>(kA) = skew_components(dl);
    VecX wrong = v;
    wrong.segment<6>(kG) = skew_components(dl);
    BOOST_TEST_MESSAGE("rotation about " << a << ": " << rayleigh(v) << " (wrong sign "
                                         << rayleigh(wrong) << ")");
    BOOST_TEST(rayleigh(v) < 1e-9);
    BOOST_TEST(rayleigh(wrong) > 1e-7);  // nine orders above the null
  }
  const double w = 6.0 * u::deg_per_s;
  // E_ab index in (xy, xz, yx, yz, zx, zy): row a, column b.
  const int idx[3][3] = {{-1, 0, 1}, {2, -1, 3}, {4, 5, -1}};
  for (int a = 0; a < 3; ++a) {
    VecX v = VecX::Zero(n);
    const double D = 0.003 * u::deg_per_h;
    v(kDrift + a) = D;
    v(9 + a) = -D / w;  // dK_a
    for (int b = 0; b < 3; ++b)
      if (b != a) v(kG + idx[a][b]) = -D / w;
    VecX drift_only = VecX::Zero(n);
    drift_only(kDrift + a) = D;
    BOOST_TEST_MESSAGE("drift about " << a << ": " << rayleigh(v) << " (drift alone "
                                      << rayleigh(drift_only) << ")");
    BOOST_TEST(rayleigh(v) < 1e-9);
    BOOST_TEST(rayleigh(drift_only) > 1e-7);
  }
}
