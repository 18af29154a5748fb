#define BOOST_TEST_MODULE recording_consistency
// Unit tests of src/recording_consistency.hpp: the chi2 band in closed form, consistent
// simulated recordings pass, and each class of self-contradictory recording (negated
// commands, swapped axes, rad under a deg_per_s header) fails with its reason.
#include <boost/test/unit_test.hpp>
#include <cmath>

#include "recording.hpp"
#include "recording_consistency.hpp"
#include "support/recording_cases.hpp"
#include "support/temp_dir.hpp"

using namespace platalign;
using namespace platalign::test;

BOOST_AUTO_TEST_CASE(the_chi2_band_has_its_closed_form) {
  // chi2(2) has the CDF 1 - exp(-x / 2): its q-quantile is -2 ln(1 - q).
  for (const double p : {0.5, 0.75, 0.9375, 0.998046875}) {  // 1 - p exact: 2^-1 ... 2^-9
    double lo = 0.0, hi = 0.0;
    chi2_mean_band(2, 1, p, &lo, &hi);
    BOOST_TEST(lo == -2.0 * std::log(1.0 - 0.5 * (1.0 - p)), boost::test_tools::tolerance(1e-12));
    BOOST_TEST(hi == -2.0 * std::log(0.5 * (1.0 - p)), boost::test_tools::tolerance(1e-12));
    // The mean of two chi2(1) is chi2(2) / 2.
    double lo2 = 0.0, hi2 = 0.0;
    chi2_mean_band(1, 2, p, &lo2, &hi2);
    BOOST_TEST(lo2 == lo / 2, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(hi2 == hi / 2, boost::test_tools::tolerance(1e-12));
  }
}

// On a consistent run each of the whole test's parts raises a false alarm with probability
// at most 1e-3 (NIS, Bonferroni over its windows) + 9 x 3.9e-9 (prior, 9 states); the
// correction test is not reached by an arcminute prior. Over these 6 runs the chance that
// this test fails on a correct filter is at most 6 x 1.0e-3 = 0.6 %.
BOOST_AUTO_TEST_CASE(consistent_simulated_runs_pass) {
  const Case c = parse_case(tiny_baseline_doc(120.0), "tiny");
  for (int run = 0; run < 6; ++run) {
    const RunResult r = run_alignment(c, c.monte_carlo.seed, run);
    BOOST_REQUIRE(r.ok);
    const RecordingConsistency k = check_recording_consistency(c.fine, r.fine);
    BOOST_TEST(k.checked);
    BOOST_TEST(k.windows == 11);
    BOOST_TEST(k.consistent(), "run " << run << ": " << k.reason());
    // The NIS windows of a consistent filter scatter about 3 (chi2(3) per epoch).
    BOOST_TEST(k.nis_min_window_mean > 0.5);
    BOOST_TEST(k.nis_max_window_mean < 8.0);
    BOOST_TEST(k.max_correction_rad < kMaxCorrection_rad / 10);
    BOOST_TEST(k.max_prior_ratio < kPriorSigmas);
  }
}

namespace {

/// The run's samples written as `how`, read and aligned with the case.
AlignedRecording align_as(const Case& c, const RunResult& r, Contradiction how) {
  TempDir tmp;
  const Recording rec = load_recording(tmp.write("rec.csv", recording_csv(r, how)),
                                       c.timing.torque_period_s, c.gravity.magnitude(c.site));
  return align_recording(c, rec);
}

}  // namespace

BOOST_AUTO_TEST_CASE(each_contradictory_recording_fails_with_its_reason) {
  const Case c = parse_case(tiny_baseline_doc(), "tiny");
  const RunResult r = run_alignment(c, c.monte_carlo.seed, 0);
  BOOST_REQUIRE(r.ok);
  const AlignedRecording good = align_as(c, r, Contradiction::kNone);
  BOOST_TEST(good.ok, good.failure);
  BOOST_TEST(good.consistency.consistent());
  for (const Contradiction how :
       {Contradiction::kNegatedCommand, Contradiction::kSwappedAxes, Contradiction::kRadUnderDeg}) {
    const AlignedRecording a = align_as(c, r, how);
    const int id = static_cast<int>(how);
    BOOST_TEST(!a.ok, "class " << id);
    BOOST_TEST(!a.consistency.consistent(), "class " << id);
    BOOST_REQUIRE(!a.consistency.failures.empty());
    // Every class breaks the innovations from the first window on.
    const ConsistencyFailure& f = a.consistency.failures.front();
    BOOST_TEST(f.test == "nis", "class " << id << ": " << f.message);
    BOOST_TEST(f.window_first == 1, "class " << id << ": " << f.message);
    BOOST_TEST(f.value > f.hi, "class " << id << ": " << f.message);
    BOOST_TEST(
        a.failure.rfind("filter inconsistent with the data: mean normalised innovation", 0) == 0,
        a.failure);
    BOOST_TEST(a.failure.find("epochs 1-10") != std::string::npos, a.failure);
  }
}

BOOST_AUTO_TEST_CASE(corrections_and_estimates_beyond_the_model_are_named) {
  FineResult fine;
  FineSpec tuning;
  tuning.P0_level_sigma_rad = 10 * units::arcsec;
  tuning.P0_azimuth_sigma_rad = 100 * units::arcsec;
  tuning.P0_drift_sigma_rad_per_s = Vec3::Constant(0.01 * units::deg_per_h);
  tuning.P0_acc_bias_sigma_mps2 = Vec3::Constant(50 * units::micro_g);
  for (int j = 1; j <= 20; ++j) {
    FineEpoch& ep = fine.epochs.emplace_back();
    ep.t_s = 10.0 + j;
    ep.period = 10 * ep.t_s;
    ep.nis = 3.0;
  }
  BOOST_TEST(check_recording_consistency(tuning, fine).consistent());
  // (b) a correction of 0.02 rad at epoch 5;
  fine.epochs[4].x(kPhi + 1) = 0.02;
  RecordingConsistency k = check_recording_consistency(tuning, fine);
  BOOST_REQUIRE(!k.consistent());
  BOOST_TEST(k.failures.front().test == "correction");
  BOOST_TEST(k.failures.front().epoch == 5);
  BOOST_TEST(k.failures.front().hi == 0.01 / units::arcsec, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(k.failures.size() == 1u);
  fine.epochs[4].x.setZero();
  // (c) the first correction, the coarse solution's error, 1031" in azimuth: 10 prior sigmas.
  fine.epochs[0].x(kPhi + 1) = 0.005;
  k = check_recording_consistency(tuning, fine);
  BOOST_REQUIRE(k.failures.size() == 1u);
  BOOST_TEST(k.failures.front().test == "prior");
  BOOST_TEST(k.failures.front().quantity == "attitude_first_correction_U_arcsec");
  BOOST_TEST(k.failures.front().epoch == 1);
  fine.epochs[0].x.setZero();
  // (c) a drift of 7 prior sigmas at epoch 12.
  for (int j = 11; j < 20; ++j) fine.epochs[j].x(kDrift + 2) = 0.07 * units::deg_per_h;
  k = check_recording_consistency(tuning, fine);
  BOOST_REQUIRE(k.failures.size() == 1u);
  BOOST_TEST(k.failures.front().test == "prior");
  BOOST_TEST(k.failures.front().quantity == "drift_hat_z_deg_per_h");
  BOOST_TEST(k.failures.front().epoch == 12);
  BOOST_TEST(k.failures.front().value == 0.07, boost::test_tools::tolerance(1e-9));
  // (a) NIS too small (a filter told of far more noise than the data have) fails too.
  for (FineEpoch& ep : fine.epochs) {
    ep.x.setZero();
    ep.nis = 0.01;
  }
  k = check_recording_consistency(tuning, fine);
  BOOST_REQUIRE(k.failures.size() == 1u);
  BOOST_TEST(k.failures.front().test == "nis");
  BOOST_TEST(k.failures.front().value < k.failures.front().lo);
  BOOST_TEST(k.to_json().at("consistent") == false);
  BOOST_TEST(k.to_json().at("failures").at(0).at("window").at("first_epoch") == 1);
}
