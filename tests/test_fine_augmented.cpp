#define BOOST_TEST_MODULE fine_augmented
#include <Eigen/Dense>
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <limits>

#include "alignment.hpp"
#include "earth.hpp"
#include "fine_augmented.hpp"
#include "montecarlo.hpp"
#include "sensors.hpp"
#include "stats.hpp"
#include "support/cases.hpp"
#include "units.hpp"

using namespace platalign;
using nlohmann::json;
namespace u = units;

namespace {

const std::vector<std::string> kAllBlocks = {
    "torquer_scale_factor", "torquer_misalignment", "g_sensitive_drift", "drift_cross_terms",
    "acc_scale_factor",     "acc_asymmetry",        "acc_misalignment"};

/// exp(F T) by its Taylor series, summed until the terms vanish (F T small): independent of
/// the closed forms (Rodrigues, Gamma) the filter uses.
Eigen::MatrixXd expm_series(const Eigen::MatrixXd& F, double T) {
  Eigen::MatrixXd sum = Eigen::MatrixXd::Identity(F.rows(), F.cols());
  Eigen::MatrixXd term = sum;
  for (int k = 1; k < 60; ++k) {
    term = (term * F * (T / k)).eval();
    sum += term;
    if (term.cwiseAbs().maxCoeff() < 1e-300) break;
  }
  return sum;
}

/// A layout of the named blocks (priors 1: only the structure is used).
FilterLayout layout_of(const std::vector<std::string>& names) {
  std::vector<AugmentKind> kinds;
  for (const std::string& n : names)
    for (const AugmentBlockInfo& b : augment_blocks())
      if (n == b.id) kinds.push_back(b.kind);
  BOOST_REQUIRE(kinds.size() == names.size());
  return FilterLayout::of_kinds(kinds);
}

/// Every error term of Eq 8, 9, 16 and 17 on at its full-error-model size, except noise.
json full_errors() {
  json d = test::all_error_terms_off("augmented");
  auto on = [](double mean, double sigma, int n) {
    return json{{"enabled", true},
                {"mean", std::vector<double>(n, mean)},
                {"sigma", std::vector<double>(n, sigma)}};
  };
  d["accelerometer"]["bias_ug"] = on(0.0, 50.0 / 3.0, 3);
  d["accelerometer"]["scale_factor_ppm"] = on(0.0, 20.0, 3);
  d["accelerometer"]["asymmetry_ppm"] = on(0.0, 5.0, 3);
  d["accelerometer"]["misalignment_arcsec"] = on(0.0, 5.0, 6);
  d["gyro"]["drift_bias_deg_per_h"] = on(0.0, 0.01 / 3.0, 3);
  d["gyro"]["g_sensitive_deg_per_h_per_g"] = on(0.0, 0.002, 9);
  d["gyro"]["cross_terms_deg_per_h_per_g2"] = on(0.0, 0.0005, 9);
  d["gyro"]["torquer_misalignment_arcsec"] = on(0.0, 5.0, 6);
  d["gyro"]["torquer_scale_factor_ppm"] = on(0.0, 10.0, 3);
  d["accelerometer"]["noise"] = {{"enabled", true}, {"sigma_ug", 0.1}, {"bandwidth_hz", 10.0}};
  d["gyro"]["noise"] = {{"enabled", true}, {"sigma_deg_per_h", 0.001}, {"bandwidth_hz", 10.0}};
  d["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 190.0}};
  d["schedule"] = {{"coarse", {{"preset", "static"}}},
                   {"fine",
                    {{"preset", "multi_axis"},
                     {"axes", {"y", "x", "z"}},
                     {"rate_deg_per_s", 6.0},
                     {"segment_s", 60.0}}}};
  d["claims"] = json::array();
  return d;
}

}  // namespace

// The torquer blocks' discretisation over one torque period is exact: the phi <- theta
// block of exp(F T) of the continuous augmented system [phi; D_F; theta]' =
// [[-[w x], I, b], 0, 0] equals Gamma b (Gamma the closed form of fine_model.hpp).
BOOST_AUTO_TEST_CASE(torquer_blocks_are_discretised_exactly) {
  const FilterLayout layout = layout_of({"torquer_scale_factor", "torquer_misalignment"});
  const Vec3 w_cmd(0.02, -0.1, 0.05);  // rad/s: 6 deg/s about a tilted axis
  const Vec3 w = w_cmd + Vec3(1e-7, -2e-7, 3e-7);
  const double T = 0.1;
  const PeriodTransition pt = period_transition(w, T);
  const Eigen::MatrixXd B = period_coupling(layout, pt, C_e_n(Site{}), Mat3::Identity(), w, w_cmd,
                                            5.0, T, f_static_n(9.79));
  const int m = layout.augmented();
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(6 + m, 6 + m);
  F.block<3, 3>(0, 0) = -skew(w);
  F.block<3, 3>(0, 3) = Mat3::Identity();
  F.block(0, 6, 3, m) = rate_coupling(layout, w_cmd, Vec3::Zero());
  const Eigen::MatrixXd E = expm_series(F, T);
  const double scale = E.block(0, 6, 3, m).cwiseAbs().maxCoeff();
  BOOST_TEST(scale > 1e-3 * T);
  // The series adds ~20 rounded terms: agreement to ~50 ulp of the entries.
  BOOST_TEST((B - E.block(0, 6, 3, m)).cwiseAbs().maxCoeff() <= 1e-14 * scale);
  BOOST_TEST((pt.Gamma - E.block<3, 3>(0, 3)).cwiseAbs().maxCoeff() <= 1e-14 * T);
}

// The specific-force blocks' integral over a period (5-point Gauss-Legendre) equals a
// composite Simpson rule on 2000 panels (error ~ h^4: below 1e-16 relative here) of the
// same integrand, the frame turning at 6 deg/s on the rotating earth.
BOOST_AUTO_TEST_CASE(specific_force_blocks_integrate_the_turning_frame) {
  const FilterLayout layout = layout_of({"g_sensitive_drift", "drift_cross_terms"});
  const Site site{28.2 * u::deg, 112.9 * u::deg, 50.0};
  const Mat3 Cen = C_e_n(site);
  const Vec3 w_cmd(0.0, 0.1047, 0.0), w = w_cmd;
  const Mat3 C0 = exp_so3(Vec3(0.3, -1.1, 0.4));
  const double T = 0.1, t0 = 37.0;
  const Vec3 f_n = f_static_n(9.79);
  const Eigen::MatrixXd B =
      period_coupling(layout, period_transition(w, T), Cen, C0, w, w_cmd, t0, T, f_n);
  const int panels = 2000;
  Eigen::MatrixXd simpson = Eigen::MatrixXd::Zero(3, layout.augmented());
  for (int i = 0; i <= panels; ++i) {
    const double s = T * i / panels;
    const double weight = (i == 0 || i == panels) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    const Vec3 f_c = ((Cen * C_i_e(t0 + s)) * C0 * exp_so3(w * s)).transpose() * f_n;
    simpson += weight * exp_so3(-w * (T - s)) * rate_coupling(layout, w_cmd, f_c);
  }
  simpson *= T / (3.0 * panels);
  const double scale = simpson.cwiseAbs().maxCoeff();
  BOOST_TEST(scale > 0.5 * T);  // f_c ~ g: each column of order g T
  BOOST_TEST((B - simpson).cwiseAbs().maxCoeff() <= 1e-13 * scale);
}

// The couplings are the truth's own error terms, component by component: the torquer's
// rate error (torquer_matrix() - I) w_cmd plus the specific-force drift equal the rate
// coupling times the true block values (linear: to the rounding of the torquer's diagonal
// 1 + dK_G, an ulp of 1 times |w_cmd|), and the accelerometer's output minus f equals K_a0
// plus the measurement columns times the true values to first order: what remains are the
// products of two error terms, K_a1 E_a f and K_a1* (|(I + E_a) f| - |f|), each bounded
// by max|K| |E_a f| per axis.
BOOST_AUTO_TEST_CASE(couplings_are_the_truth_error_terms_in_the_true_state_order) {
  const Case c = parse_case(full_errors(), "test");
  json doc = full_errors();
  doc["fine"]["augment"] = kAllBlocks;
  const Case ca = parse_case(doc, "test");
  const FilterLayout all = FilterLayout::of(ca.fine);
  BOOST_TEST(all.n == 48);
  BOOST_TEST(FilterLayout::of(c.fine).n == 9);
  Rng rng(4);
  const SensorErrors e = draw_sensor_errors(ca, rng);
  Eigen::VectorXd theta(all.augmented());
  int i = 0;
  for (AugmentKind k : all.kinds) {
    true_augmented_state(k, e, theta.data() + i);
    i += augment_info(k).size;
  }
  const Vec3 w_cmd(0.05, -0.08, 0.1), f(1.2, 9.6, -0.7);
  const Vec3 rate_error = (e.torquer_matrix() - Mat3::Identity()) * w_cmd + drift_f_dependent(e, f);
  const Vec3 modelled = rate_coupling(all, w_cmd, f) * theta;
  const double eps = std::numeric_limits<double>::epsilon();
  BOOST_TEST((rate_error - modelled).norm() <= 4 * eps * w_cmd.norm());
  BOOST_TEST(rate_error.norm() > 1e-9);
  const Vec3 acc_error = accelerometer_output(e, f) - f - e.K_a0;
  const Vec3 acc_modelled = measurement_columns(all, f) * theta;
  BOOST_TEST(acc_error.norm() > 1e-5);
  const double second_order = std::sqrt(3.0) *
                              (e.K_a1.cwiseAbs().maxCoeff() + e.K_a1s.cwiseAbs().maxCoeff()) *
                              ((e.C_p_sa - Mat3::Identity()) * f).norm();
  // The first order dominates, so that the check below tests the model to 0.1 % of the
  // error it models: second_order / |acc error| is about sqrt(3) (max|K_a1| + max|K_a1s|),
  // 2e-5 to 1.6e-4 for the 20 and 5 ppm scale errors of this case (1.0e-4 for this draw;
  // measured over 20 draws).
  BOOST_TEST_MESSAGE("second order / first order: " << second_order / acc_error.norm());
  BOOST_TEST(second_order < 1e-3 * acc_error.norm());
  BOOST_TEST((acc_error - acc_modelled).norm() <= second_order + 16 * eps * f.norm());
}

// With one block of prior 0 the augmented filter is the 9-state filter in another
// implementation (dense Eigen against fine_kernel.hpp's loops): the same attitudes,
// estimates and sigmas to rounding amplified by the filter's conditioning (the bound of the
// Octave cross-check, reference/README.md: attitudes 1e-6 arcsec, sigmas 1e-9 relative).
BOOST_AUTO_TEST_CASE(with_a_zero_prior_block_it_is_the_nine_state_filter) {
  json doc = full_errors();
  doc["gyro"]["torquer_scale_factor_ppm"]["sigma"] = {0.0, 0.0, 0.0};
  doc["fine"]["augment"] = {"torquer_scale_factor"};
  const Case aug = parse_case(doc, "test");
  doc["fine"]["augment"] = json::array();
  const Case nine = parse_case(doc, "test");
  BOOST_TEST(aug.fine.states() == 12);
  BOOST_TEST(aug.fine.nees_dof() == 9);
  const RunResult a = run_alignment(aug, 5, 0), b = run_alignment(nine, 5, 0);
  BOOST_REQUIRE(a.ok);
  BOOST_REQUIRE(b.ok);
  BOOST_REQUIRE(a.fine.epochs.size() == b.fine.epochs.size());
  double att = 0, sig = 0, est = 0, nees = 0;
  for (std::size_t j = 0; j < a.fine.epochs.size(); ++j) {
    const FineEpoch &x = a.fine.epochs[j], &y = b.fine.epochs[j];
    att = std::max(att, log_so3(x.C_c_n * y.C_c_n.transpose()).norm() / u::arcsec);
    const StateVec sy = y.P.diagonal().cwiseSqrt();
    sig = std::max(sig, ((x.P.diagonal().cwiseSqrt() - sy).array() / sy.array()).abs().maxCoeff());
    est = std::max(est, ((x.x - y.x).tail<6>().array() / sy.tail<6>().array()).abs().maxCoeff());
    nees = std::max(nees,
                    std::abs(a.score.fine[j].nees - b.score.fine[j].nees) / b.score.fine[j].nees);
    BOOST_TEST(x.x_aug.cwiseAbs().maxCoeff() == 0.0);  // held at its mean, exactly
    BOOST_TEST(x.P_full.rightCols(3).cwiseAbs().maxCoeff() == 0.0);
  }
  BOOST_TEST_MESSAGE("dense vs kernel: attitude " << att << " arcsec, sigma " << sig
                                                  << " relative, estimates " << est
                                                  << " sigma, NEES " << nees << " relative");
  BOOST_TEST(att <= 1e-6);
  BOOST_TEST(sig <= 1e-9);
  BOOST_TEST(est <= 1e-6);
  BOOST_TEST(nees <= 1e-6);
}

// The point of the augmented filter: on a platform with every error term of Eq 8, 9, 16
// and 17 the 9-state filter's NEES is far outside its band (more than 100 times its dof),
// the augmented filter's within 5 % of its dof, and it estimates the torquer scale
// factors: their sigma falls well below the prior and the Monte Carlo scatter matches it.
// Within 5 %, not inside the 95 % band of a consistent filter: its model is first order,
// and on this case it is mildly overconfident at the end. Measured (200 runs at each of
// seeds 1-60, with either random-number scheme): mean NEES 48.63 and 48.83 (+1.3 % and
// +1.7 %, standard errors 0.09), above the 95 % band [46.65, 49.37] at 10 and 14 of the 60
// seeds; the seed-to-seed spread, 0.68-0.71, is a chi-square's (0.69). README Finding 14.
BOOST_AUTO_TEST_CASE(augmented_filter_is_consistent_where_the_nine_state_is_not) {
  json doc = full_errors();
  const Case nine = parse_case(doc, "test");
  doc["fine"]["augment"] = kAllBlocks;
  const Case aug = parse_case(doc, "test");
  McOptions o;
  o.runs = 200;
  o.seed = 11;
  o.threads = 2;
  const McData da = run_monte_carlo(aug, o), dn = run_monte_carlo(nine, o);
  BOOST_REQUIRE(da.failed() == 0);
  BOOST_TEST(da.filter_states == 48);
  double lo = 0, hi = 0;
  chi2_mean_band95(48, o.runs, &lo, &hi);
  const double nees_a = da.final_fine(FineSeries::kNees).mean;
  const double nees_n = dn.final_fine(FineSeries::kNees).mean;
  BOOST_TEST_MESSAGE("NEES: augmented " << nees_a << " in [" << lo << ", " << hi << "], 9-state "
                                        << nees_n << " (dof 9)");
  BOOST_TEST(std::abs(nees_a / 48.0 - 1.0) <= 0.05);
  BOOST_TEST(nees_n > 100.0 * 9);
  for (const StateBlock& b : da.filter_layout.blocks) {
    if (std::string(b.id) != "torquer_scale_factor") continue;
    for (int i = 0; i < 3; ++i) {
      const double sigma = da.final_fine(FineSeries::sigma(b) + i).rms;
      const Summary& err = da.final_fine(FineSeries::error(b) + i);
      BOOST_TEST(sigma < 0.1 * 10.0 * u::ppm);  // prior 10 ppm
      // The scatter against the filter's sigma: the sample std of 200 runs is within
      // +-15 % of the true one at 95 % (chi2 with 199 dof: [0.90, 1.10] of sigma, widened
      // for the sigma's own spread across runs).
      BOOST_TEST(err.std / sigma > 0.8);
      BOOST_TEST(err.std / sigma < 1.2);
    }
  }
}
