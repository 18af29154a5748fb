#define BOOST_TEST_MODULE scoring
// Unit tests of src/scoring.hpp: estimates with known errors against a known truth.
#include <boost/test/unit_test.hpp>
#include <cmath>

#include "alignment.hpp"
#include "support/cases.hpp"
#include "units.hpp"

using namespace platalign;
namespace u = units;

namespace {
/// A noise-free run of the default physics, short.
RunResult a_run() {
  nlohmann::json o = test::errors_off();
  o["accelerometer"]["bias_ug"] = {{"enabled", true}, {"mean", {5.0, -3.0, 2.0}}, {"sigma", 0.0}};
  o["gyro"]["drift_bias_deg_per_h"] = {
      {"enabled", true}, {"mean", {0.002, 0.001, -0.003}}, {"sigma", 0.0}};
  return run_alignment(test::make_case(o), 1, 0);
}
}  // namespace

// An estimate perturbed by a known small rotation about U, a known drift and bias
// offset: the score reads them back with the sign convention "truth - estimate", and
// the NEES with P = I is the squared norm of the error.
BOOST_AUTO_TEST_CASE(known_errors_are_read_back) {
  const RunResult r = a_run();
  BOOST_REQUIRE(r.ok);
  const Case c = test::make_case(test::errors_off());
  FineResult fine;
  const FineEpoch& last = r.fine.epochs.back();
  FineEpoch ep = last;
  const Mat3& C_p_n_true = r.sim.truth.C_p_n[ep.period];
  const Vec3 delta_n(0.0, 5.0 * u::arcsec, 0.0);
  ep.C_c_n = exp_so3(delta_n) * C_p_n_true;  // estimate turned by +5" about U
  ep.C_c_i = (C_e_n(c.site) * C_i_e(ep.t_s)).transpose() * ep.C_c_n;
  ep.x.setZero();
  ep.x.segment<3>(kDrift) = r.draws.errors.k_g0 - Vec3(1e-9, 0.0, 0.0);
  ep.x.segment<3>(kAccBias) = r.draws.errors.K_a0 + Vec3(0.0, 0.0, 2e-6);
  ep.P = StateMat::Identity();
  fine.epochs = {ep};
  RunScore s;
  BOOST_TEST(score_fine(r.sim, r.draws, fine, s).empty());
  BOOST_REQUIRE(s.fine.size() == 1u);
  BOOST_TEST(s.fine[0].abg(1) / u::arcsec == 5.0, boost::test_tools::tolerance(1e-9));
  BOOST_TEST(std::abs(s.fine[0].abg(0)) < 1e-12);
  BOOST_TEST(s.fine[0].error(kDrift) == 1e-9, boost::test_tools::tolerance(1e-6));
  BOOST_TEST(s.fine[0].error(kAccBias + 2) == -2e-6, boost::test_tools::tolerance(1e-9));
  // phi (p axes) = -C_n_p delta_n: the estimate is ahead, the truth behind.
  const Vec3 phi = s.fine[0].error.segment<3>(kPhi);
  BOOST_TEST(phi.norm() / u::arcsec == 5.0, boost::test_tools::tolerance(1e-9));
  BOOST_TEST(s.fine[0].nees == s.fine[0].error.squaredNorm(), boost::test_tools::tolerance(1e-12));
  BOOST_TEST(s.fine[0].abg_sigma.norm() == std::sqrt(3.0), boost::test_tools::tolerance(1e-12));
}

// An attitude beyond the small-angle model is a divergence named with its epoch.
BOOST_AUTO_TEST_CASE(large_error_is_a_divergence) {
  const RunResult r = a_run();
  BOOST_REQUIRE(r.ok);
  const Case c = test::make_case(test::errors_off());
  FineResult fine = r.fine;
  fine.epochs[3].C_c_n = exp_so3(Vec3(0.0, 0.2, 0.0)) * fine.epochs[3].C_c_n;
  RunScore s;
  const std::string why = score_fine(r.sim, r.draws, fine, s);
  BOOST_TEST(why.find("beyond 0.1 rad") != std::string::npos);
  BOOST_TEST(why.find(std::to_string(fine.epochs[3].t_s)) != std::string::npos);
  BOOST_TEST(s.fine.size() == 4u);
}

// Every coarse solver is scored on the same pairs; the case's own equals the final one;
// without sensor errors every solver is exact (< 1e-3").
BOOST_AUTO_TEST_CASE(every_solver_scored) {
  const RunResult r = a_run();
  BOOST_REQUIRE(r.ok);
  BOOST_REQUIRE(r.score.coarse_abg_by_solver.size() == coarse_solvers().size());
  const int own = coarse_solver_index("optimal");
  BOOST_TEST((r.score.coarse_abg_by_solver[own] - r.score.coarse_abg).norm() == 0.0);
  const RunResult clean = run_alignment(test::make_case(test::errors_off()), 1, 0);
  BOOST_REQUIRE(clean.ok);
  for (const Vec3& e : clean.score.coarse_abg_by_solver) BOOST_TEST(e.norm() < 1e-3 * u::arcsec);
}

// Every non-attitude block of the layout has a true value to be scored against, read
// from the sensor errors it is named after.
BOOST_AUTO_TEST_CASE(every_state_block_has_a_true_value) {
  SensorErrors e;
  e.k_g0 = Vec3(1, 2, 3);
  e.K_a0 = Vec3(4, 5, 6);
  double v[kStates];
  for (const StateBlock& b : kStateLayout)
    if (!b.attitude) BOOST_CHECK_NO_THROW(true_state(b, e, v));
  true_state(kStateLayout[1], e, v);
  BOOST_TEST(v[2] == 3.0);
  true_state(kStateLayout[2], e, v);
  BOOST_TEST(v[0] == 4.0);
  const StateBlock unknown{
      "torquer_scale", "dK_G", "torquer scale factor", 9, 3, "ppm", "ppm", 1e-6, false};
  BOOST_CHECK_THROW(true_state(unknown, e, v), std::logic_error);
}
