#define BOOST_TEST_MODULE fine
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <cstring>
#include <iterator>

#include "alignment.hpp"
#include "support/cases.hpp"
#include "units.hpp"

using namespace platalign;
using nlohmann::json;
namespace u = units;

namespace {

/// Baseline physics on a level platform (p = n at t0) with chosen D_F, K_a0; no noise.
json deterministic(const Vec3& drift_deg_per_h, const Vec3& bias_ug, const json& fine_schedule) {
  json o = test::errors_off();
  o["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 310.0}};
  o["accelerometer"]["bias_ug"] = {
      {"enabled", true}, {"mean", {bias_ug(0), bias_ug(1), bias_ug(2)}}, {"sigma", 0.0}};
  o["gyro"]["drift_bias_deg_per_h"] = {
      {"enabled", true},
      {"mean", {drift_deg_per_h(0), drift_deg_per_h(1), drift_deg_per_h(2)}},
      {"sigma", 0.0}};
  o["schedule"]["fine"] = fine_schedule;
  o["initial_attitude"] = {{"level_half_range_deg", 0.0}, {"azimuth_half_range_deg", 0.0}};
  o["coarse"] = {{"solver", "triad"}};
  return o;
}

}  // namespace

// The Joseph update equals the textbook update for the optimal gain (x, P and the NIS),
// for an instantaneous H (H_D = 0) and a period-mean one (H_D != 0), and keeps P exactly
// symmetric.
BOOST_AUTO_TEST_CASE(joseph_update_equals_standard_form) {
  Rng rng(8);
  Eigen::Matrix<double, 9, 9> L = Eigen::Matrix<double, 9, 9>::Zero();
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j <= i; ++j) L(i, j) = rng.normal() + (i == j ? 3.0 : 0.0);
  StateMat P0 = L * L.transpose();
  P0 = 0.5 * (P0 + P0.transpose()).eval();  // exactly symmetric, as the filter keeps it
  const Vec3 f_n(0.0, 9.7, 0.0);
  const MeasJacobian H_inst = measurement_jacobian(Vec3(0.5, 9.7, 0.3));
  const MeasJacobian H_mean = period_mean_measurement(C_e_n(Site{}), exp_so3(Vec3(0.1, 0.2, 0.3)),
                                                      Vec3(0.0, 0.1, 0.0), 30.0, 0.1, f_n)
                                  .H;
  const Mat3 H_D = H_mean.block<3, 3>(0, kDrift);
  BOOST_REQUIRE(H_D.cwiseAbs().maxCoeff() > 1e-3);
  const Mat3 R = 0.04 * Mat3::Identity();
  const Vec3 z(0.1, -0.2, 0.05);
  StateVec x0;
  for (int i = 0; i < 9; ++i) x0(i) = 0.1 * rng.normal();
  for (const MeasJacobian& H : {H_inst, H_mean}) {
    const Mat3 S = H * P0 * H.transpose() + R;
    const Eigen::Matrix<double, 9, 3> K = P0 * H.transpose() * S.inverse();
    const StateMat P_std = (StateMat::Identity() - K * H) * P0;
    const Vec3 innovation = z - H * x0;
    const StateVec x_std = x0 + K * innovation;
    const double nis_std = innovation.dot(S.inverse() * innovation);
    StateMat P = P0;
    StateVec x = x0;
    double nis = -1.0;
    BOOST_REQUIRE(ekf_update(x, P, z, H, R, &nis));
    BOOST_TEST((P - P_std).cwiseAbs().maxCoeff() < 1e-10 * P_std.cwiseAbs().maxCoeff());
    BOOST_TEST((x - x_std).cwiseAbs().maxCoeff() < 1e-12 * x_std.cwiseAbs().maxCoeff());
    BOOST_TEST(nis == nis_std, boost::test_tools::tolerance(1e-10));
    BOOST_TEST((P - P.transpose()).cwiseAbs().maxCoeff() == 0.0);
  }
}

// An innovation covariance that is not positive definite: false, x and P untouched bit for
// bit; an H whose bias block is not I is refused.
BOOST_AUTO_TEST_CASE(failed_update_changes_nothing) {
  StateMat P = StateMat::Identity() * 1e-6;
  P(0, 1) = P(1, 0) = 3e-7;
  StateVec x = StateVec::Constant(0.25);
  const StateMat P_before = P;
  const StateVec x_before = x;
  const MeasJacobian H = measurement_jacobian(Vec3(0.5, 9.7, 0.3));
  BOOST_TEST(!ekf_update(x, P, Vec3(1.0, 2.0, 3.0), H, -10.0 * Mat3::Identity()));
  BOOST_TEST(std::memcmp(P.data(), P_before.data(), sizeof(double) * 81) == 0);
  BOOST_TEST(std::memcmp(x.data(), x_before.data(), sizeof(double) * 9) == 0);
  MeasJacobian H_bad = H;
  H_bad(0, kAccBias) = 0.5;
  BOOST_CHECK_THROW(ekf_update(x, P, Vec3::Zero(), H_bad, Mat3::Identity()), std::invalid_argument);
}

// Predict is Phi P Phi^T + Qd with Phi, Qd of the composed filter period.
BOOST_AUTO_TEST_CASE(predict_is_phi_p_phi_t_plus_qd) {
  FilterTransition ft;
  for (int k = 0; k < 10; ++k)
    ft.append(period_transition(Vec3(0.01 * k, 0.1, -0.02), 0.1), 1e-8, 1e-14, 1e-12, 0.1);
  Rng rng(4);
  Eigen::Matrix<double, 9, 9> L;
  for (int i = 0; i < 81; ++i) L(i) = rng.normal();
  StateMat P = L * L.transpose();
  P = 0.5 * (P + P.transpose()).eval();  // exactly symmetric, as the filter keeps it
  StateVec x;
  for (int i = 0; i < 9; ++i) x(i) = rng.normal();
  const StateMat P_dense = ft.Phi() * P * ft.Phi().transpose() + ft.Qd();
  const StateVec x_dense = ft.Phi() * x;
  ekf_predict(x, P, ft);
  BOOST_TEST((P - P_dense).cwiseAbs().maxCoeff() < 1e-12 * P_dense.cwiseAbs().maxCoeff());
  BOOST_TEST((x - x_dense).cwiseAbs().maxCoeff() < 1e-14);
  BOOST_TEST((P - P.transpose()).cwiseAbs().maxCoeff() == 0.0);
}

// A static fine phase leaves the azimuth at the drift limit; torquing
// drives it below 20".
BOOST_AUTO_TEST_CASE(static_schedule_is_drift_limited_rotation_is_not) {
  const double L = 28.2 * u::deg;
  const Vec3 drift(0.0, 0.0, 0.01);                                      // east drift (p = n)
  const double limit = -0.01 * u::deg_per_h / (kOmegaIe * std::cos(L));  // -155.6"
  const Case cs = test::make_case(deterministic(drift, Vec3(20, 0, -20), {{"preset", "static"}}));
  const RunResult rs = run_alignment(cs, 1, 0);
  BOOST_REQUIRE(rs.ok);
  const double beta_static = rs.score.fine.back().abg(1);
  BOOST_TEST_MESSAGE("static: beta coarse " << rs.score.coarse_abg(1) / u::arcsec << "\", fine end "
                                            << beta_static / u::arcsec << "\", drift limit "
                                            << limit / u::arcsec << "\"");
  // The filter cannot separate the drift from the azimuth: the error stays at the limit
  // (within 10 %: the slow earth-rate modulation over 300 s barely helps).
  BOOST_TEST(std::abs(beta_static / limit - 1.0) < 0.10);

  const Case cr = test::make_case(
      deterministic(drift, Vec3(20, 0, -20),
                    {{"preset", "single_axis"}, {"axis", "y"}, {"rate_deg_per_s", 6.0}}));
  const RunResult rr = run_alignment(cr, 1, 0);
  BOOST_REQUIRE(rr.ok);
  const double beta_rot = rr.score.fine.back().abg(1);
  BOOST_TEST_MESSAGE("rotating: beta fine end " << beta_rot / u::arcsec << "\"");
  BOOST_TEST(std::abs(beta_rot) < 20.0 * u::arcsec);
  BOOST_TEST(std::abs(beta_rot) < 0.05 * std::abs(beta_static));
  // Rotation about (near) up leaves the horizontal drift unobservable: in steady state it
  // holds a constant phi = -(w x D)/|w|^2 in p axes (0.1" here), which the accelerometer
  // bias state mimics exactly. Its attitude effect stays bounded by |D|/|w|.
  const double dz_single = rr.score.fine.back().error(kDrift + 2);
  BOOST_TEST_MESSAGE("single axis y: east drift error " << dz_single / u::deg_per_h
                                                        << " deg/h of 0.01");
  BOOST_TEST(std::abs(dz_single) > 0.5 * 0.01 * u::deg_per_h);
  BOOST_TEST(rr.score.fine.back().abg.norm() < 2.0 * 0.01 * u::deg_per_h / (6.0 * u::deg_per_s));
  // A three-axis sequence modulates every component: the drift becomes observable.
  const Case cm = test::make_case(deterministic(drift, Vec3(20, 0, -20),
                                                {{"preset", "multi_axis"},
                                                 {"axes", {"y", "x", "z"}},
                                                 {"rate_deg_per_s", 6.0},
                                                 {"segment_s", 60.0}}));
  const RunResult rm = run_alignment(cm, 1, 0);
  BOOST_REQUIRE(rm.ok);
  const double dz_multi = rm.score.fine.back().error(kDrift + 2);
  BOOST_TEST_MESSAGE("multi axis: east drift error " << dz_multi / u::deg_per_h
                                                     << " deg/h of 0.01");
  BOOST_TEST(std::abs(dz_multi) < 0.1 * 0.01 * u::deg_per_h);
}

// Feedback sign convention (docs/conventions.md, Eq 21): the consistent feedback (Eq 21 on
// the p side) shrinks the truth error; the flipped sign makes it grow.
BOOST_AUTO_TEST_CASE(feedback_sign_convention) {
  json o = deterministic(Vec3(0.003, -0.002, 0.004), Vec3(10, -5, 8),
                         {{"preset", "single_axis"}, {"axis", "y"}, {"rate_deg_per_s", 6.0}});
  o["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 70.0}};
  const Case good = test::make_case(o);
  o["fine"] = {{"feedback_sign", -1}};
  const Case flipped = test::make_case(o);
  const RunResult rg = run_alignment(good, 1, 0);
  const RunResult rf = run_alignment(flipped, 1, 0);
  BOOST_REQUIRE(rg.ok);
  const double e0 = rg.score.coarse_abg.norm();
  const double eg = rg.score.fine.back().abg.norm();
  // The flipped loop diverges (recorded as a failed run) or ends far worse.
  const double ef = rf.score.fine.empty() ? 1.0 : rf.score.fine.back().abg.norm();
  BOOST_TEST_MESSAGE("coarse " << e0 / u::arcsec << "\"; consistent feedback " << eg / u::arcsec
                               << "\"; flipped " << ef / u::arcsec << "\" ("
                               << (rf.ok ? "ran" : rf.failure) << ")");
  BOOST_TEST(eg < 0.1 * e0);
  BOOST_TEST(ef > e0);
}

// Drift feedback into the computed frame is equivalent to keeping it in the state.
BOOST_AUTO_TEST_CASE(drift_feedback_equivalent) {
  json o = deterministic(Vec3(0.003, -0.002, 0.004), Vec3(10, -5, 8),
                         {{"preset", "single_axis"}, {"axis", "y"}, {"rate_deg_per_s", 6.0}});
  const Case a = test::make_case(o);
  o["fine"] = {{"feedback_drift", true}};
  const Case b = test::make_case(o);
  const RunResult ra = run_alignment(a, 1, 0), rb = run_alignment(b, 1, 0);
  BOOST_REQUIRE(ra.ok);
  BOOST_REQUIRE(rb.ok);
  const Vec3 da = ra.score.fine.back().abg, db = rb.score.fine.back().abg;
  BOOST_TEST_MESSAGE("final error, drift kept " << (da / u::arcsec).transpose() << "\", fed back "
                                                << (db / u::arcsec).transpose() << "\"");
  // Equivalent to first order; both small. Differences of second order (< 0.05").
  BOOST_TEST((da - db).norm() < 0.05 * u::arcsec);
}

// The period-mean measurement model: H against central differences of the nonlinear
// mean of exp(-[phi(tau) x]) g_c(tau) over the last torque period.
BOOST_AUTO_TEST_CASE(period_mean_measurement_consistent) {
  json o = deterministic(Vec3(0.003, -0.002, 0.004), Vec3(10, -5, 8),
                         {{"preset", "single_axis"}, {"axis", "y"}, {"rate_deg_per_s", 20.0}});
  o["accelerometer"]["sample"] = "period_mean";
  const Case c = test::make_case(o);
  const RunResult r = run_alignment(c, 1, 0);
  BOOST_REQUIRE(r.ok);
  // Noise-free with a fast rotation: the filter still converges as with instantaneous
  // samples (a wrong H for the mean would leave errors of (w T)^2/24 g ~ 1e-5 rad).
  const Vec3 e = r.score.fine.back().abg;
  BOOST_TEST_MESSAGE("period_mean, 20 deg/s: final error " << (e / u::arcsec).transpose() << "\"");
  BOOST_TEST(e.norm() < 1.0 * u::arcsec);
}

// The filter runs on measurements alone: hand-made samples of an inertially fixed
// platform of exactly known attitude (no simulator, no truth object) keep a correct
// start exact, and a start off by a few arcsec converges in level towards the attitude
// the samples imply. (Not to zero: on a still platform the level error and the
// horizontal accelerometer bias are one observable combination, and the filter splits
// the 17" between them by their P0 of 10" and 16.7 ug = 3.4".)
BOOST_AUTO_TEST_CASE(filter_needs_only_measurements) {
  const Case c = test::make_case(test::errors_off());
  const FineSetup setup = FineSetup::of(c);
  const Timeline tl = c.timeline();
  const Mat3 C_p_i = exp_so3(Vec3(0.01, 1.0, -0.02));  // fixed: zero commanded rate
  Measurements m;
  m.timeline = tl;
  m.w_cmd_p.assign(tl.periods, Vec3::Zero());
  for (int k = 1; k <= tl.periods; ++k)
    m.f_meas_p.push_back(C_p_i.transpose() * C_i_n(c.site, tl.t(k)).transpose() *
                         f_static_n(setup.nav.g_mps2));
  const Mat3 C_p_n_end = C_i_n(c.site, tl.t(tl.periods)) * C_p_i;
  const FineResult exact = fine_align(setup, m, C_p_i);
  BOOST_REQUIRE(!exact.diverged);
  BOOST_REQUIRE(exact.epochs.size() == static_cast<std::size_t>(tl.fine_epochs));
  const double e_exact = attitude_error_n(exact.epochs.back().C_c_n, C_p_n_end).norm();
  BOOST_TEST_MESSAGE("exact start: final error " << e_exact / u::arcsec << "\"");
  BOOST_TEST(e_exact < 1e-3 * u::arcsec);
  const Mat3 C_c_i_off = C_p_i * exp_so3(Vec3(20, -10, 15) * u::arcsec);
  const FineResult off = fine_align(setup, m, C_c_i_off);
  BOOST_REQUIRE(!off.diverged);
  const Vec3 e0 = attitude_error_n(C_i_n(c.site, tl.coarse_end_s()) * C_c_i_off,
                                   C_i_n(c.site, tl.coarse_end_s()) * C_p_i);
  const Vec3 e1 = attitude_error_n(off.epochs.back().C_c_n, C_p_n_end);
  BOOST_TEST_MESSAGE("start off by " << (e0 / u::arcsec).transpose() << "\": final "
                                     << (e1 / u::arcsec).transpose() << "\"");
  BOOST_TEST(std::hypot(e1(0), e1(2)) < 0.2 * std::hypot(e0(0), e0(2)));
}

namespace {

/// n doubles equal bit for bit, a NaN matching any NaN (which of two NaN operands an
/// instruction passes on depends on operand order, not on the arithmetic).
bool same_bits(const double* a, const double* b, int n) {
  for (int i = 0; i < n; ++i)
    if (!(std::isnan(a[i]) && std::isnan(b[i])) && std::memcmp(a + i, b + i, sizeof(double)) != 0)
      return false;
  return true;
}

/// Every epoch's numbers, and the verdict, of two filter results compared bit for bit.
void require_same_bits(const FineResult& a, const FineResult& b) {
  BOOST_TEST(a.diverged == b.diverged);
  BOOST_TEST(a.reason == b.reason);
  BOOST_REQUIRE_EQUAL(a.epochs.size(), b.epochs.size());
  for (std::size_t j = 0; j < a.epochs.size(); ++j) {
    const FineEpoch &x = a.epochs[j], &y = b.epochs[j];
    BOOST_TEST(x.t_s == y.t_s);
    BOOST_TEST(x.period == y.period);
    BOOST_TEST(same_bits(x.x.data(), y.x.data(), kStates));
    BOOST_TEST(same_bits(x.P.data(), y.P.data(), kStates * kStates));
    BOOST_TEST(same_bits(x.C_c_i.data(), y.C_c_i.data(), 9));
    BOOST_TEST(same_bits(x.C_c_n.data(), y.C_c_n.data(), 9));
  }
}

}  // namespace

// The runs filtered side by side (the Monte Carlo's path) give each run's filter bit for
// bit: instantaneous and period-mean samples (and one of each side by side, updated lane
// by lane), the paper's schedule and a multi-axis one whose 2.5 s segments change the rate
// within filter periods and between them (a lane's cached transition stored anew and
// packed again), drift feedback, and lanes that die (a non-finite state; an innovation
// covariance that is not positive at the first update): either lane while the other goes
// on, in either update path, and both at different epochs.
BOOST_AUTO_TEST_CASE(lanes_are_each_runs_filter_bit_for_bit) {
  static_assert(kFineLanes >= 2);
  for (const bool multi_axis : {false, true})
    for (const char* sample : {"instantaneous", "period_mean"})
      for (const bool drift : {false, true}) {
        json o = json::object();
        if (multi_axis)
          o["schedule"]["fine"] = {{"preset", "multi_axis"},
                                   {"axes", {"y", "x", "z"}},
                                   {"rate_deg_per_s", 6.0},
                                   {"segment_s", 2.5}};
        o["accelerometer"]["sample"] = sample;
        o["fine"]["feedback_drift"] = drift;
        o["timing"] = {{"coarse_duration_s", 10.0}, {"total_duration_s", 60.0}};
        const Case c = test::make_case(o);
        const FineSetup setup = FineSetup::of(c);
        o["accelerometer"]["sample"] =
            std::string(sample) == "instantaneous" ? "period_mean" : "instantaneous";
        const Case other = test::make_case(o);
        // How each lane dies in a variant: at the NaN sample of a filter epoch (its state is
        // then not finite), or from a NaN start (S is not positive at the first update).
        struct Death {
          int nan_sample_epoch = 0;  // 0: none
          bool nan_start = false;
        };
        struct Variant {
          bool mixed;  // lane 1 samples the other way: the update goes lane by lane
          Death lane[2];
        };
        const Variant variants[] = {
            {false, {{}, {}}},
            {false, {{}, {5, false}}},
            {false, {{}, {0, true}}},
            {true, {{}, {}}},
            {true, {{}, {0, true}}},
            {true, {{}, {4, false}}},
            {false, {{3, false}, {8, false}}},  // both die, at different epochs
            {false, {{0, true}, {}}},           // lane 0 dies, lane 1 goes on
            {false, {{6, false}, {}}},
        };
        // The outputs are reused from variant to variant, as the Monte Carlo's workspaces
        // are: a lane's epochs are overwritten, grown or cut to the new run's.
        FineResult lanes[kFineLanes];
        for (std::size_t variant = 0; variant < std::size(variants); ++variant) {
          const Variant& v = variants[variant];
          RunResult runs[kFineLanes];
          const Measurements* meas[kFineLanes];
          Mat3 start[kFineLanes];
          FineResult* out[kFineLanes];
          for (int l = 0; l < kFineLanes; ++l) {
            // the other case for lane 1 of a mixed variant (the same timeline)
            runs[l] =
                run_alignment(v.mixed && l == 1 ? other : c, 7, static_cast<std::uint64_t>(l));
            BOOST_REQUIRE(runs[l].ok);
            start[l] = runs[l].coarse.C_c_i_end;
            out[l] = &lanes[l];
            const Death& d = v.lane[l < 2 ? l : 0];
            const Timeline& tl = runs[l].sim.meas.timeline;
            if (l < 2 && d.nan_sample_epoch > 0)
              runs[l].sim.meas.f_meas_p[tl.fine_epoch_period(d.nan_sample_epoch) - 1].setConstant(
                  std::nan(""));
            if (l < 2 && d.nan_start) start[l](0, 0) = std::nan("");
          }
          for (int l = 0; l < kFineLanes; ++l) meas[l] = &runs[l].sim.meas;
          fine_align_lanes(setup, meas, start, out);
          for (int l = 0; l < kFineLanes; ++l) {
            BOOST_TEST_CONTEXT((multi_axis ? "multi-axis, " : "single axis, ")
                               << sample << ", drift feedback " << drift << ", variant " << variant
                               << ", lane " << l) {
              const FineResult alone = fine_align(setup, *meas[l], start[l]);
              const bool dies = l < 2 && (v.lane[l].nan_sample_epoch > 0 || v.lane[l].nan_start);
              BOOST_TEST(alone.diverged == dies);
              if (dies && v.lane[l].nan_sample_epoch > 0)  // that epoch is recorded, then it stops
                BOOST_TEST(alone.epochs.size() ==
                           static_cast<std::size_t>(v.lane[l].nan_sample_epoch));
              if (dies && v.lane[l].nan_start) BOOST_TEST(alone.epochs.empty());
              require_same_bits(lanes[l], alone);
            }
          }
        }
      }
}
