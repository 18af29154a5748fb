#include "budget.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <future>
#include <sstream>
#include <stdexcept>

#include "covariance_analysis.hpp"
#include "io/format.hpp"
#include "io/json_reader.hpp"
#include "io/publish.hpp"  // Interrupted
#include "report.hpp"
#include "tuning.hpp"
#include "units.hpp"
#include "version.hpp"

namespace platalign {

using nlohmann::json;

namespace {

/// A RandomTerm member as a source: on when enabled, off by enabled = false (its draws
/// are still consumed, sensors.cpp, so the other terms keep their values).
template <class Spec, int N>
BudgetSource term(std::string id, std::string title, std::string key, Spec Case::*spec,
                  RandomTerm<N> Spec::*member) {
  return {std::move(id), std::move(title), std::move(key),
          [spec, member](const Case& c) { return (c.*spec.*member).enabled; },
          [spec, member](Case& c) { (c.*spec.*member).enabled = false; }};
}

}  // namespace

const std::vector<BudgetSource>& budget_source_table() {
  static const std::vector<BudgetSource> k = [] {
    using A = AccelerometerSpec;
    using G = GyroSpec;
    const auto acc = &Case::accelerometer;
    const auto gyro = &Case::gyro;
    std::vector<BudgetSource> v;
    v.push_back(term("accelerometer_bias", "accelerometer bias K_a0 (Eq 8)",
                     "/accelerometer/bias_ug", acc, &A::bias));
    v.push_back(term("accelerometer_scale_factor", "accelerometer scale factor K_a1 (Eq 8)",
                     "/accelerometer/scale_factor_ppm", acc, &A::scale_factor));
    v.push_back(term("accelerometer_asymmetry", "accelerometer asymmetry K_a1* (Eq 8)",
                     "/accelerometer/asymmetry_ppm", acc, &A::asymmetry));
    v.push_back(term("accelerometer_misalignment", "accelerometer misalignment C_p_sa (Eq 9)",
                     "/accelerometer/misalignment_arcsec", acc, &A::misalignment));
    v.push_back({"accelerometer_noise", "accelerometer noise (per sample)", "/accelerometer/noise",
                 [](const Case& c) {
                   return c.accelerometer.noise_enabled && c.accelerometer.noise_sigma_mps2 > 0.0;
                 },
                 [](Case& c) { c.accelerometer.noise_enabled = false; }});
    v.push_back(term("gyro_drift_bias", "gyro drift bias k_g0 (Eq 17)",
                     "/gyro/drift_bias_deg_per_h", gyro, &G::drift_bias));
    v.push_back(term("gyro_g_sensitive", "gyro g-sensitive drift K_g1 (Eq 17)",
                     "/gyro/g_sensitive_deg_per_h_per_g", gyro, &G::g_sensitive));
    v.push_back(term("gyro_cross_terms", "gyro g^2 cross terms K_g3 (Eq 17)",
                     "/gyro/cross_terms_deg_per_h_per_g2", gyro, &G::cross_terms));
    v.push_back(
        {"gyro_noise", "gyro rate noise (held per torque period)", "/gyro/noise",
         [](const Case& c) { return c.gyro.noise_enabled && c.gyro.noise_sigma_rad_per_s > 0.0; },
         [](Case& c) { c.gyro.noise_enabled = false; }});
    v.push_back(term("gyro_torquer_misalignment", "torquer misalignment C_sg_p (Eq 16)",
                     "/gyro/torquer_misalignment_arcsec", gyro, &G::torquer_misalignment));
    v.push_back(term("gyro_torquer_scale_factor", "torquer scale factor Delta K_G (Eq 16)",
                     "/gyro/torquer_scale_factor_ppm", gyro, &G::torquer_scale_factor));
    v.push_back({"initial_attitude", "initial attitude dispersion", "/initial_attitude",
                 [](const Case& c) {
                   return c.initial_attitude.level_half_range_rad > 0.0 ||
                          c.initial_attitude.azimuth_half_range_rad > 0.0;
                 },
                 [](Case& c) {
                   // At the centre attitude; the stream's draws are still consumed
                   // (truth.cpp), times a zero half range.
                   c.initial_attitude.level_half_range_rad = 0.0;
                   c.initial_attitude.azimuth_half_range_rad = 0.0;
                 }});
    return v;
  }();
  return k;
}

std::vector<const BudgetSource*> enabled_budget_sources(const Case& c) {
  std::vector<const BudgetSource*> out;
  for (const BudgetSource& s : budget_source_table())
    if (s.enabled(c)) out.push_back(&s);
  return out;
}

std::vector<const BudgetSource*> budget_sources(const Case& c, const std::vector<std::string>& keep,
                                                const std::string& case_file) {
  const std::vector<const BudgetSource*> on = enabled_budget_sources(c);
  for (const std::string& id : keep) {
    std::string ids;
    bool known = false, enabled = false;
    for (const BudgetSource& s : budget_source_table()) {
      ids += (ids.empty() ? "" : ", ") + s.id;
      known = known || s.id == id;
    }
    for (const BudgetSource* s : on) enabled = enabled || s->id == id;
    if (!known)
      throw InputError("--keep: '" + id + "' is not an error source (one of: " + ids + ")");
    if (!enabled)
      throw InputError("--keep: '" + id + "' is not enabled in " + case_file +
                       ": there is nothing to keep on");
  }
  std::vector<const BudgetSource*> out;
  for (const BudgetSource* s : on)
    if (std::find(keep.begin(), keep.end(), s->id) == keep.end()) out.push_back(s);
  if (out.empty())
    throw CaseError(case_file +
                    ": /accelerometer, /gyro, /initial_attitude: no error source is enabled" +
                    (keep.empty() ? std::string(" (every error term, both noises and the initial "
                                                "attitude dispersion are off)")
                                  : std::string(" besides the ones kept on (--keep)")) +
                    ": there is nothing to budget");
  return out;
}

void pin_tuning(Case& variant, const Case& full) {
  // The variant is a copy of the full case, whose tuning was resolved when it was
  // loaded: the values in c.fine are what the filter uses, and they are never resolved
  // again. Written here explicitly so that no future re-resolution of a variant (e.g.
  // from_sensors on its reduced truth) can change the budget's filter unnoticed.
  variant.fine = full.fine;
  variant.tuning = full.tuning;
}

Case budget_variant(const Case& full, const std::vector<const BudgetSource*>& sources,
                    const std::vector<bool>& on) {
  Case v = full;
  for (std::size_t i = 0; i < sources.size(); ++i)
    if (!on.at(i)) sources[i]->switch_off(v);
  pin_tuning(v, full);
  return v;
}

namespace {

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

const char* const kAxes[3] = {"alpha", "beta", "gamma"};

/// Where a budget epoch's statistics sit in report.json.
enum class At {
  kWindowEnd,  ///< /phases/coarse: the final coarse solution (double precision)
  kHistory,    ///< /envelopes/coarse at a history epoch
  kFineEpoch,  ///< /envelopes/fine at a filter epoch
  kRunEnd,     ///< /phases/fine: the end of the run
};
const char* to_string(At a) {
  switch (a) {
    case At::kWindowEnd:
      return "coarse_window_end";
    case At::kHistory:
      return "coarse_history_epoch";
    case At::kFineEpoch:
      return "fine_epoch";
    case At::kRunEnd:
      return "run_end";
  }
  return "";
}

struct Point {
  std::string phase;
  At at = At::kWindowEnd;
  int index = -1;  ///< epoch index of the envelope (kHistory, kFineEpoch)
  double t_s = 0.0;
  std::vector<std::string> claims;
};

/// Index of the last epoch of t at or before by (times as written, tolerance 1e-9 s);
/// -1 if none.
int last_at_or_before(const std::vector<double>& t, double by) {
  int idx = -1;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] <= by + 1e-9) idx = static_cast<int>(i);
  return idx;
}

/// The budget's epochs from the case's claims (the full run's report gives the epoch
/// grids): each phase at the times of its claims, or at its end when it has none.
std::vector<Point> budget_points(const Case& c, const JsonReader& rep) {
  const double window_end = rep.number("/phases/coarse/t_s");
  const std::vector<double> tc = rep.numbers("/envelopes/coarse/t_s");
  const std::vector<double> tf = rep.numbers("/envelopes/fine/t_s");
  std::vector<Point> pts;
  auto add = [&pts](Point p, const std::string& claim) {
    for (Point& q : pts)
      if (q.phase == p.phase && q.at == p.at && q.index == p.index) {
        if (!claim.empty()) q.claims.push_back(claim);
        return;
      }
    if (!claim.empty()) p.claims.push_back(claim);
    pts.push_back(std::move(p));
  };
  auto coarse_point = [&](double by) {
    Point p{"coarse", At::kWindowEnd, -1, window_end, {}};
    if (by < window_end - 1e-9) {
      p.at = At::kHistory;
      p.index = last_at_or_before(tc, by);
      p.t_s = p.index >= 0 ? tc[static_cast<std::size_t>(p.index)] : by;
    }
    return p;
  };
  auto fine_point = [&](double by) {
    Point p{"fine", At::kRunEnd, -1, rep.number("/phases/fine/t_s"), {}};
    const int i = last_at_or_before(tf, by);
    if (i + 1 < static_cast<int>(tf.size())) {
      p.at = At::kFineEpoch;
      p.index = i;
      p.t_s = i >= 0 ? tf[static_cast<std::size_t>(i)] : by;
    }
    return p;
  };
  for (const char* phase : {"coarse", "fine"}) {
    bool any = false;
    for (const Claim& cl : c.claims) {
      if (cl.phase != phase) continue;
      any = true;
      add(cl.phase == "coarse" ? coarse_point(cl.by_time_s) : fine_point(cl.by_time_s), cl.id);
    }
    if (!any)
      add(std::string(phase) == "coarse" ? coarse_point(window_end) : fine_point(1e300), "");
  }
  return pts;
}

/// One axis' statistics at one point of one Monte Carlo (arcsec).
struct Stat {
  double three_sigma = NAN, lo = NAN, hi = NAN, mean = NAN;
};

Stat stat_at(const JsonReader& rep, const Point& p, int axis) {
  const std::string a = std::string(kAxes[axis]) + "_arcsec";
  Stat s;
  if (p.at == At::kWindowEnd || p.at == At::kRunEnd) {
    const std::string b =
        std::string(p.at == At::kWindowEnd ? "/phases/coarse/" : "/phases/fine/") + a;
    s.three_sigma = rep.number_or_nan(b + "/three_sigma");
    s.lo = rep.number_or_nan(b + "/three_sigma_ci95/0");
    s.hi = rep.number_or_nan(b + "/three_sigma_ci95/1");
    s.mean = rep.number_or_nan(b + "/mean");
    return s;
  }
  if (p.index < 0) return s;  // before the first epoch: no statistic
  const std::string b =
      std::string(p.at == At::kHistory ? "/envelopes/coarse/" : "/envelopes/fine/") + a;
  std::string i = "/";  // (not "/" + to_string: a GCC 12 -Wrestrict false positive)
  i += std::to_string(p.index);
  s.three_sigma = rep.number_or_nan(b + "/three_sigma" + i);
  s.lo = rep.number_or_nan(b + "/three_sigma_ci95_lo" + i);
  s.hi = rep.number_or_nan(b + "/three_sigma_ci95_hi" + i);
  s.mean = rep.number_or_nan(b + "/mean" + i);
  return s;
}

/// One Monte Carlo of the budget, reduced to its statistics at the points.
struct Result {
  std::string id;
  std::vector<bool> on;
  int runs = 0;
  int failed = 0;
  double wall_s = 0.0;
  int threads = 0;
  std::vector<std::array<Stat, 3>> stats;  ///< [point][axis]
};

json stat_json(const Stat& s) {
  return {{"three_sigma_arcsec", num(s.three_sigma)},
          {"three_sigma_ci95_arcsec", {num(s.lo), num(s.hi)}},
          {"mean_arcsec", num(s.mean)}};
}

double sq(double v) { return v * v; }

/// The budget of one axis at one point.
json axis_budget(const Stat& full, const std::vector<const BudgetSource*>& sources,
                 const std::vector<const Result*>& alone, const std::vector<const Result*>& all_but,
                 std::size_t point, int axis) {
  double sum_alone2 = 0.0;  // sum of (3 sigma_i)^2
  for (const Result* r : alone) sum_alone2 += sq(r->stats[point][axis].three_sigma);
  const double full9 = sq(full.three_sigma);  // (3 sigma_full)^2
  json terms = json::array();
  double drops = 0.0;
  for (std::size_t i = 0; i < sources.size(); ++i) {
    const Stat& a = alone[i]->stats[point][axis];
    const Stat& b = all_but[i]->stats[point][axis];
    const double drop = (full9 - sq(b.three_sigma)) / 9.0;  // sigma_full^2 - sigma_all-but^2
    drops += drop;
    terms.push_back({{"source", sources[i]->id},
                     {"alone_three_sigma_arcsec", num(a.three_sigma)},
                     {"alone_three_sigma_ci95_arcsec", {num(a.lo), num(a.hi)}},
                     {"alone_mean_arcsec", num(a.mean)},
                     {"share", num(sum_alone2 > 0.0 ? sq(a.three_sigma) / sum_alone2 : NAN)},
                     {"all_but_three_sigma_arcsec", num(b.three_sigma)},
                     {"drop_sigma2_arcsec2", num(drop)},
                     {"drop_share", num(full9 > 0.0 ? 9.0 * drop / full9 : NAN)}});
  }
  const double rss = std::sqrt(sum_alone2);
  const double ratio = full.three_sigma > 0.0 ? rss / full.three_sigma : NAN;
  json j = {{"full", stat_json(full)},
            {"terms", terms},
            {"rss_alone_three_sigma_arcsec", num(rss)},
            {"rss_ratio", num(ratio)},
            {"interaction_share", num(full9 > 0.0 ? 1.0 - sum_alone2 / full9 : NAN)},
            {"drops_sum_share", num(full9 > 0.0 ? 9.0 * drops / full9 : NAN)}};
  if (!std::isfinite(rss) || !std::isfinite(full.lo) || !std::isfinite(full.hi)) {
    j["linear"] = nullptr;
    j["verdict"] = "no statistic at this epoch";
  } else {
    const bool linear = rss >= full.lo && rss <= full.hi;
    j["linear"] = linear;
    j["verdict"] = linear ? "linear within sampling error"
                          : "not linear: the RSS of the sources alone, " + format_number(rss, 4) +
                                "\", lies outside the full run's 3-sigma 95 % interval [" +
                                format_number(full.lo, 4) + ", " + format_number(full.hi, 4) +
                                "]\" (RSS / full = " + format_number(ratio, 4) + ")";
  }
  return j;
}

std::string label_of(const std::vector<const BudgetSource*>& sources, const std::vector<bool>& on) {
  const auto n = static_cast<std::size_t>(std::count(on.begin(), on.end(), true));
  if (n == sources.size()) return "full";
  if (n == 0) return "none";
  for (std::size_t i = 0; i < sources.size(); ++i) {
    if (n == 1 && on[i]) return "alone:" + sources[i]->id;
    if (n + 1 == sources.size() && !on[i]) return "all_but:" + sources[i]->id;
  }
  return "subset";
}

// ---- The covariance budget (/covariance_budget): the filter's belief, the linear
// covariance analysis of the true errors, and both beside the Monte Carlo. ----

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// 3-sigma in arcsec of a variance in rad^2 (the edge: SI inside, arcsec in the document).
double three_sigma_arcsec(double variance_rad2) {
  return 3.0 * std::sqrt(variance_rad2) / units::arcsec;
}

/// The filter's terms (filter_covariance_budget ids) that stand for a physical source in
/// the filter's model: its P0 block and its random walk (the filter's belief about that
/// source); the sources the 9-state model does not have map to none. The P0 attitude
/// term stands for the coarse solution's error, which every source makes.
std::vector<std::string> filter_terms_of(const std::string& source_id) {
  if (source_id == "accelerometer_bias")
    return {"/fine/P0/acc_bias", "/fine/Q/acc_bias_random_walk"};
  if (source_id == "gyro_drift_bias") return {"/fine/P0/drift", "/fine/Q/drift_random_walk"};
  if (source_id == "gyro_noise") return {"/fine/Q/gyro_noise"};
  if (source_id == "accelerometer_noise") return {"/fine/R"};
  return {};
}

/// What a filter term stands for, in words.
std::string filter_term_represents(const std::string& id) {
  if (id == "/fine/P0/attitude")
    return "the coarse solution's error handed to the filter (every source makes it)";
  if (id == "/fine/P0/drift") return "gyro_drift_bias";
  if (id == "/fine/P0/acc_bias") return "accelerometer_bias";
  if (id == "/fine/Q/gyro_noise") return "gyro_noise";
  if (id == "/fine/Q/drift_random_walk")
    return "gyro_drift_bias (a random walk the truth's constant drift does not have)";
  if (id == "/fine/Q/acc_bias_random_walk")
    return "accelerometer_bias (a random walk the truth's constant bias does not have)";
  if (id == "/fine/R") return "accelerometer_noise";
  return "";
}

/// The linear covariance analysis at one budget epoch: the variances of alpha, beta,
/// gamma, in total and by the analysis' sources (rad^2).
struct LinCovEpoch {
  bool ok = false;
  Vec3 total = Vec3::Zero();
  std::vector<Vec3> by_source;
};

LinCovEpoch lincov_at(const CovarianceResult& r, const Point& p) {
  LinCovEpoch e;
  if (p.phase == "coarse") {
    if (p.at == At::kWindowEnd) {
      e.ok = true;
      e.total = r.coarse_end_abg.diagonal();
      e.by_source = r.coarse_end_by_source;
      return e;
    }
    if (p.index < 0) return e;
    for (std::size_t j = 0; j < r.coarse.t_s.size(); ++j)
      if (std::abs(r.coarse.t_s[j] - p.t_s) < 1e-9) {
        e.ok = true;
        e.total = r.coarse.abg[j].diagonal();
        for (const auto& s : r.coarse.abg_by_source) e.by_source.push_back(s[j]);
      }
    return e;
  }
  if (p.at == At::kFineEpoch && p.index < 0) return e;
  const int j = last_at_or_before(r.fine.t_s, p.t_s);
  if (j < 0) return e;
  const auto jj = static_cast<std::size_t>(j);
  // A filter epoch is the analysis' epoch; the end of the run is its last epoch.
  if (p.at == At::kFineEpoch && std::abs(r.fine.t_s[jj] - p.t_s) > 1e-9) return e;
  e.ok = true;
  e.total = r.fine.abg[jj].diagonal();
  for (const auto& s : r.fine.abg_by_source) e.by_source.push_back(s[jj]);
  return e;
}

/// The variance source `key` (a case key) gives in e: the analysis' source of that id;
/// 0 for a sensor term the analysis does not list (a term without a random part, sigma
/// 0); NaN for the initial attitude, which is not an input of the linear analysis.
double lincov_variance(const CovarianceResult& r, const LinCovEpoch& e, const BudgetSource& s,
                       int axis) {
  for (std::size_t k = 0; k < r.sources.size(); ++k)
    if (r.sources[k].id == s.key) return e.by_source.at(k)(axis);
  return s.id == "initial_attitude" ? NAN : 0.0;
}

std::string error_text(const char* what, const std::exception& e) {
  return std::string(what) + ": " + e.what();
}

struct CovarianceBudgetOut {
  json doc;
  double filter_wall_s = 0.0;
  double lincov_wall_s = 0.0;
  double wall_s = 0.0;  ///< both (at the same time unless the budget runs on one thread)
  int filter_attitudes = 0;
  int lincov_attitudes = 0;
};

/// /covariance_budget (docs/budget-schema.md): the filter's budget at the fine epochs, the
/// linear covariance analysis at every epoch, and the comparison with the Monte Carlo's
/// evaluations `mc_evals` (the budget's /evaluations). A case whose analysis cannot run
/// records the reason. `parallel`: the two analyses on two threads.
CovarianceBudgetOut covariance_budget(const Case& c,
                                      const std::vector<const BudgetSource*>& sources,
                                      const std::vector<Point>& points, const json& mc_evals,
                                      bool parallel) {
  CovarianceBudgetOut out;
  const CovarianceOptions co = covariance_options_for(c);
  json& cb = out.doc;
  cb["method"] =
      "the filter's own covariance P on the nominal runs (the filter's recursion, its gains, "
      "from the initial attitudes of the Monte Carlo's first runs, averaged) split by its "
      "sources: each P0 block, each Q term and R, each propagated alone through the filter's "
      "gain sequence (Joseph form); the terms' variances sum to P (PSINS kfstat). It is what "
      "the filter believes, not what its errors are: that is the Monte Carlo's and the linear "
      "covariance analysis' (linear_covariance)";
  cb["note"] =
      "fine epochs only: the coarse phase is a deterministic solve without a covariance of its "
      "own, so the coarse evaluations have no filter budget (the linear covariance analysis "
      "covers them)";

  // The fine epochs with a statistic (a fine claim before the first filter epoch has none).
  std::vector<std::size_t> fine_points;
  std::vector<double> times;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (points[i].phase == "fine" && !(points[i].at == At::kFineEpoch && points[i].index < 0)) {
      fine_points.push_back(i);
      times.push_back(points[i].t_s);
    }
  // [point] -> its index in the filter's budget (-1: none).
  std::vector<int> fine_index(points.size(), -1);
  const BudgetSource* attitude = nullptr;
  for (const BudgetSource* s : sources)
    if (s->id == "initial_attitude") attitude = s;

  // The two analyses, independent of each other (on two threads unless the budget runs on
  // one); a failure is recorded, not thrown.
  FilterCovarianceBudget fb;
  std::string filter_failure;
  auto run_filter = [&] {
    const auto t0 = Clock::now();
    try {
      if (times.empty()) throw std::invalid_argument("the budget has no fine evaluation");
      fb = filter_covariance_budget(c, times, co);
      for (std::size_t i = 0; i < fine_points.size(); ++i)
        if (std::abs(fb.t_s[i] - times[i]) > 1e-9)
          throw std::runtime_error("the filter's epoch " + format_number(fb.t_s[i], 10) +
                                   " s is not the evaluation's, " + format_number(times[i], 10) +
                                   " s");
    } catch (const Interrupted&) {
      throw;
    } catch (const std::invalid_argument& e) {
      filter_failure = error_text("the filter covariance budget cannot be made", e);
    } catch (const std::runtime_error& e) {
      filter_failure = error_text("the filter covariance budget cannot be made", e);
    }
    out.filter_wall_s = seconds_since(t0);
  };
  // The linear covariance analysis of the true errors. Its decomposition is of the full
  // case (over its attitudes); a source alone, as the Monte Carlo runs it, is at the centre
  // attitude when the initial attitude is a budgeted source (switched off in the alone
  // runs), else over the same attitudes.
  CovarianceResult full, centre;
  std::string lincov_failure;
  auto run_lincov = [&] {
    const auto t0 = Clock::now();
    try {
      full = covariance_analysis(c, co);
      out.lincov_attitudes = full.attitude_nodes;
      if (attitude) {
        Case c0 = c;
        attitude->switch_off(c0);
        pin_tuning(c0, c);
        centre = covariance_analysis(c0, covariance_options_for(c0));
        out.lincov_attitudes += centre.attitude_nodes;
      }
    } catch (const Interrupted&) {
      throw;
    } catch (const std::invalid_argument& e) {
      lincov_failure = error_text("the linear covariance analysis cannot be made", e);
    } catch (const std::runtime_error& e) {  // AlignmentError: a degenerate nominal geometry
      lincov_failure = error_text("the linear covariance analysis cannot be made", e);
    }
    out.lincov_wall_s = seconds_since(t0);
  };
  const auto t_both = Clock::now();
  if (parallel) {
    std::future<void> lincov = std::async(std::launch::async, run_lincov);
    try {
      run_filter();
    } catch (...) {
      lincov.wait();
      throw;
    }
    lincov.get();
  } else {
    run_filter();
    run_lincov();
  }
  out.wall_s = seconds_since(t_both);
  const CovarianceResult* alone = attitude ? &centre : &full;

  cb["available"] = filter_failure.empty();
  if (!filter_failure.empty()) cb["reason"] = filter_failure;
  out.filter_attitudes = static_cast<int>(attitude_nodes(c, co).size());
  cb["attitude_samples"] = out.filter_attitudes;
  json fevals = json::array();
  if (cb["available"].get<bool>())
    for (std::size_t i = 0; i < fine_points.size(); ++i) {
      const Point& p = points[fine_points[i]];
      json axes;
      for (int a = 0; a < 3; ++a) {
        const double total = fb.total_abg[i](a);
        double sum = 0.0;
        json terms = json::array();
        for (const FilterBudgetTerm& t : fb.terms) {
          const double v = t.abg[i](a);
          sum += v;
          terms.push_back({{"id", t.id},
                           {"title", t.title},
                           {"represents", filter_term_represents(t.id)},
                           {"three_sigma_arcsec", num(three_sigma_arcsec(v))},
                           {"share", num(total > 0.0 ? v / total : NAN)}});
        }
        axes[kAxes[a]] = {{"total_three_sigma_arcsec", num(three_sigma_arcsec(total))},
                          {"terms_rss_three_sigma_arcsec", num(three_sigma_arcsec(sum))},
                          {"terms", terms}};
      }
      fevals.push_back({{"phase", p.phase}, {"t_s", p.t_s}, {"claims", p.claims}, {"axes", axes}});
    }
  cb["evaluations"] = fevals;
  for (std::size_t i = 0; i < fevals.size(); ++i) fine_index[fine_points[i]] = static_cast<int>(i);

  json& lc = cb["linear_covariance"];
  lc["method"] =
      "linear covariance analysis (docs/algorithm.md section 9): the covariance of the true "
      "errors propagated through the linearised closed loop on the nominal runs, by physical "
      "source (each sensor term's random constants, each noise); the sources' variances sum "
      "to the total";
  lc["alone_attitudes"] = attitude ? "centre" : "as_full";
  lc["note"] =
      "the initial attitude dispersion is not an input of the linear analysis (it sets the "
      "nominal runs, over which the analysis averages; without sensor errors it gives no "
      "error to first order): null; a sensor term enabled without a random part (sigma 0) "
      "gives 0";
  lc["available"] = lincov_failure.empty();
  if (!lincov_failure.empty()) lc["reason"] = lincov_failure;
  const bool lc_ok = lc["available"].get<bool>();
  lc["attitude_samples"] = lc_ok ? json(full.attitude_nodes) : json(nullptr);
  lc["assumptions"] = lc_ok ? json(full.assumptions) : json::array();
  const std::vector<const BudgetSource*> enabled = enabled_budget_sources(c);
  auto budgeted = [&sources](const BudgetSource* s) {
    return std::find(sources.begin(), sources.end(), s) != sources.end();
  };

  json levals = json::array(), comparison = json::array();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Point& p = points[i];
    const json& mc = mc_evals.at(i);
    const LinCovEpoch ef = lc_ok ? lincov_at(full, p) : LinCovEpoch{};
    const LinCovEpoch ea = lc_ok ? lincov_at(*alone, p) : LinCovEpoch{};
    const int fi = fine_index[i];
    json laxes, caxes;
    for (int a = 0; a < 3; ++a) {
      const json& mca = mc.at("axes").at(kAxes[a]);
      const double total = ef.ok ? ef.total(a) : NAN;
      json lterms = json::array(), csrc = json::array();
      // A source whose alone 3 sigma is below kNegligible of the full Monte Carlo's by
      // both methods is negligible: the analysis' first-order zero beside a second-order
      // 1e-8" of the Monte Carlo is no disagreement.
      constexpr double kNegligible = 1e-6;
      const json& full_3s = mca.at("full").at("three_sigma_arcsec");
      const double negligible = kNegligible * (full_3s.is_number() ? full_3s.get<double>() : 0.0);
      for (const BudgetSource* s : enabled) {
        const double v = ef.ok ? lincov_variance(full, ef, *s, a) : NAN;
        const double va = ea.ok ? lincov_variance(*alone, ea, *s, a) : NAN;
        const double l3 = three_sigma_arcsec(va);
        lterms.push_back({{"source", s->id},
                          {"key", s->key},
                          {"title", s->title},
                          {"kept", !budgeted(s)},
                          {"three_sigma_arcsec", num(three_sigma_arcsec(v))},
                          {"share", num(total > 0.0 ? v / total : NAN)},
                          {"alone_three_sigma_arcsec", num(l3)}});
        // Beside the Monte Carlo's alone run and the filter's belief about the source.
        json row = {{"source", s->id}, {"kept", !budgeted(s)}};
        double lo = NAN, hi = NAN;
        if (budgeted(s)) {
          for (const json& t : mca.at("terms"))
            if (t.at("source") == s->id) {
              row["monte_carlo_alone_three_sigma_arcsec"] = t.at("alone_three_sigma_arcsec");
              row["monte_carlo_alone_three_sigma_ci95_arcsec"] =
                  t.at("alone_three_sigma_ci95_arcsec");
              const json& ci = t.at("alone_three_sigma_ci95_arcsec");
              if (ci.at(0).is_number() && ci.at(1).is_number()) {
                lo = ci.at(0).get<double>();
                hi = ci.at(1).get<double>();
              }
            }
        } else {
          row["monte_carlo_alone_three_sigma_arcsec"] = nullptr;
          row["monte_carlo_alone_three_sigma_ci95_arcsec"] = {nullptr, nullptr};
        }
        row["lincov_alone_three_sigma_arcsec"] = num(l3);
        const bool tiny =
            std::isfinite(l3) && std::isfinite(hi) && l3 < negligible && hi < negligible;
        row["negligible"] = tiny;
        row["lincov_within_ci95"] =
            std::isfinite(l3) && std::isfinite(lo) && std::isfinite(hi) && !tiny
                ? json(l3 >= lo && l3 <= hi)
                : json(nullptr);
        row["lincov_share"] = num(total > 0.0 ? v / total : NAN);
        const std::vector<std::string> fterms = filter_terms_of(s->id);
        row["filter_terms"] = fterms;
        double fv = NAN;  // the filter's variance of its terms for the source (rad^2)
        if (fi >= 0 && !fterms.empty()) {
          fv = 0.0;
          for (const FilterBudgetTerm& t : fb.terms)
            if (std::find(fterms.begin(), fterms.end(), t.id) != fterms.end())
              fv += t.abg[static_cast<std::size_t>(fi)](a);
        }
        row["filter_three_sigma_arcsec"] = num(three_sigma_arcsec(fv));
        csrc.push_back(row);
      }
      if (lc_ok)
        laxes[kAxes[a]] = {{"total_three_sigma_arcsec", num(three_sigma_arcsec(total))},
                           {"terms", lterms}};
      const json& full_mc = mca.at("full");
      const double m3 = full_mc.at("three_sigma_arcsec").is_number()
                            ? full_mc.at("three_sigma_arcsec").get<double>()
                            : NAN;
      const json& ci = full_mc.at("three_sigma_ci95_arcsec");
      const double l3 = three_sigma_arcsec(total);
      const double f3 =
          fi >= 0 ? three_sigma_arcsec(fb.total_abg[static_cast<std::size_t>(fi)](a)) : NAN;
      caxes[kAxes[a]] = {{"monte_carlo_three_sigma_arcsec", full_mc.at("three_sigma_arcsec")},
                         {"monte_carlo_three_sigma_ci95_arcsec", ci},
                         {"lincov_three_sigma_arcsec", num(l3)},
                         {"lincov_within_ci95",
                          std::isfinite(l3) && ci.at(0).is_number() && ci.at(1).is_number()
                              ? json(l3 >= ci.at(0).get<double>() && l3 <= ci.at(1).get<double>())
                              : json(nullptr)},
                         {"filter_three_sigma_arcsec", num(f3)},
                         {"filter_over_monte_carlo", num(f3 / m3)},
                         {"lincov_over_monte_carlo", num(l3 / m3)},
                         {"sources", csrc}};
    }
    if (lc_ok && ef.ok)
      levals.push_back({{"phase", p.phase}, {"t_s", p.t_s}, {"claims", p.claims}, {"axes", laxes}});
    comparison.push_back(
        {{"phase", p.phase}, {"t_s", p.t_s}, {"claims", p.claims}, {"axes", caxes}});
  }
  lc["evaluations"] = levals;
  cb["comparison"] = comparison;
  return out;
}

}  // namespace

json build_budget(const Case& c, const BudgetOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<const BudgetSource*> sources = budget_sources(c, opt.keep, opt.case_file);
  const std::size_t n = sources.size();
  // The Monte Carlos: the full case, each source alone, all but each; a set of sources
  // that two of them share (e.g. with two sources, one alone = all but the other) is run
  // once.
  std::vector<std::vector<bool>> masks = {std::vector<bool>(n, true)};
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<bool> alone(n, false), all_but(n, true);
    alone[i] = true;
    all_but[i] = false;
    for (const auto& m : {alone, all_but})
      if (std::find(masks.begin(), masks.end(), m) == masks.end()) masks.push_back(m);
  }
  McOptions mo;
  mo.runs = opt.runs;
  mo.seed = opt.seed;
  mo.threads = opt.threads;
  mo.keep_per_run = false;  // a budget reads the statistics only
  std::vector<Result> results;
  std::vector<Point> points;
  for (std::size_t m = 0; m < masks.size(); ++m) {
    Case v = budget_variant(c, sources, masks[m]);
    const McData d = run_monte_carlo(v, mo);
    ReportContext ctx;
    ctx.case_file = opt.case_file;
    ctx.covariance_analysis = false;  // the budget's own analyses are the covariance budget
    const JsonReader rep(build_report(v, d, mo, ctx),
                         "report.json of " + label_of(sources, masks[m]));
    if (m == 0) points = budget_points(c, rep);
    Result r;
    r.id = label_of(sources, masks[m]);
    r.on = masks[m];
    r.runs = d.runs;
    r.failed = d.failed();
    r.wall_s = d.wall_s;
    r.threads = d.threads;
    for (const Point& p : points)
      r.stats.push_back({stat_at(rep, p, 0), stat_at(rep, p, 1), stat_at(rep, p, 2)});
    results.push_back(std::move(r));
    if (opt.progress)
      opt.progress(static_cast<int>(m + 1), static_cast<int>(masks.size()), results.back().id,
                   d.wall_s);
  }
  auto find = [&results](const std::vector<bool>& on) -> const Result* {
    for (const Result& r : results)
      if (r.on == on) return &r;
    return nullptr;
  };
  std::vector<const Result*> alone(n), all_but(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<bool> a(n, false), b(n, true);
    a[i] = true;
    b[i] = false;
    alone[i] = find(a);
    all_but[i] = find(b);
  }

  json j;
  j["schema"] = kBudgetSchema;
  j["tool"] = tool_json();
  j["generated_utc"] = utc_now();
  j["units"] = {{"angles", "arcsec"}, {"variance", "arcsec^2"}, {"time", "s"}};
  j["case"] = {
      {"name", c.name}, {"file", opt.case_file}, {"description", c.description}, {"echo", c.echo}};
  j["seed"] = opt.seed;
  j["runs"] = opt.runs;
  j["conventions"] = {
      {"tuning",
       "pinned: every budget run uses the full case's filter tuning (/fine/P0, /Q, /R as "
       "resolved from the full case, from_sensors included); only the truth's sources change"},
      {"kept_sources",
       "the sources of kept_sources (--keep) are on in every run, the full case's as they "
       "are: conditions of the budget, not budgeted; every other enabled source is"},
      {"random_numbers",
       "common random numbers: every Monte Carlo has the same seed and runs; run r draws "
       "from the streams (seed, r, source), and a term switched off leaves the other terms' "
       "draws unchanged"},
      {"statistic",
       "3-sigma = 3 x the sample standard deviation over the successful runs at the epoch, "
       "as report.json (docs/report-schema.md); share = (3 sigma_i alone)^2 / sum_j (3 "
       "sigma_j alone)^2"},
      {"linearity",
       "linear within sampling error when the RSS of the sources alone lies inside the 95 % "
       "chi-square interval of the full run's 3-sigma; with common random numbers the "
       "difference between them is the sample cross-covariance of the sources' errors (and "
       "any non-linear interaction), so the interval is a conservative test"}};
  json tuning = json::array();
  for (const TuningEntry& e : c.tuning)
    tuning.push_back({{"key", e.key},
                      {"unit", e.unit},
                      {"used", e.used},
                      {"source", e.from_sensors ? "from_sensors" : "explicit"}});
  j["tuning"] = {{"pinned", true}, {"entries", tuning}};
  const std::vector<std::string> unmodelled = unmodelled_terms(c);
  json src = json::array();
  for (const BudgetSource* s : sources)
    src.push_back({{"id", s->id},
                   {"title", s->title},
                   {"key", s->key},
                   {"modelled_by_filter",
                    std::find(unmodelled.begin(), unmodelled.end(), s->key) == unmodelled.end()}});
  j["sources"] = src;
  json kept = json::array();
  for (const BudgetSource* s : enabled_budget_sources(c))
    if (std::find(sources.begin(), sources.end(), s) == sources.end())
      kept.push_back({{"id", s->id}, {"title", s->title}, {"key", s->key}});
  j["kept_sources"] = kept;
  json mcs = json::array();
  int failed_any = 0;
  for (const Result& r : results) {
    json on = json::array();
    for (std::size_t i = 0; i < n; ++i)
      if (r.on[i]) on.push_back(sources[i]->id);
    mcs.push_back({{"id", r.id}, {"sources_on", on}, {"runs", r.runs}, {"failed", r.failed}});
    failed_any += r.failed;
  }
  j["monte_carlos"] = mcs;
  j["failed_runs_total"] = failed_any;
  json evals = json::array();
  const Result& full = results.front();
  for (std::size_t p = 0; p < points.size(); ++p) {
    json axes;
    for (int k = 0; k < 3; ++k)
      axes[kAxes[k]] = axis_budget(full.stats[p][k], sources, alone, all_but, p, k);
    evals.push_back({{"phase", points[p].phase},
                     {"t_s", points[p].t_s},
                     {"at", to_string(points[p].at)},
                     {"claims", points[p].claims},
                     {"axes", axes}});
  }
  j["evaluations"] = evals;
  const CovarianceBudgetOut cov = covariance_budget(c, sources, points, evals, opt.threads != 1);
  if (opt.covariance_progress) {
    opt.covariance_progress(
        "filter covariance budget (" + std::to_string(cov.filter_attitudes) + " nominal runs)",
        cov.filter_wall_s);
    opt.covariance_progress(
        "linear covariance analysis (" + std::to_string(cov.lincov_attitudes) + " nominal runs)",
        cov.lincov_wall_s);
    opt.covariance_progress(std::string("covariance budget in all") +
                                (opt.threads != 1 ? " (the two on two threads)" : ""),
                            cov.wall_s);
  }
  j["covariance_budget"] = cov.doc;
  json walls = json::array();
  double mc_wall = 0.0;
  for (const Result& r : results) {
    walls.push_back({{"id", r.id}, {"wall_s", r.wall_s}});
    mc_wall += r.wall_s;
  }
  j["performance"] = {
      {"wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()},
      {"monte_carlo_wall_s", mc_wall},
      {"covariance_wall_s",
       {{"filter_budget", cov.filter_wall_s},
        {"linear_covariance", cov.lincov_wall_s},
        {"total", cov.wall_s}}},
      {"threads", full.threads},
      {"monte_carlos", walls}};
  return j;
}

std::string budget_csv(const json& b) {
  std::ostringstream o;
  o << "phase,t_s,axis,source,alone_three_sigma_arcsec,share,all_but_three_sigma_arcsec,"
       "drop_sigma2_arcsec2,drop_share,full_three_sigma_arcsec,full_three_sigma_ci95_lo_arcsec,"
       "full_three_sigma_ci95_hi_arcsec,rss_alone_three_sigma_arcsec,rss_ratio,linear,"
       "lincov_alone_three_sigma_arcsec,lincov_share,filter_three_sigma_arcsec,"
       "lincov_three_sigma_arcsec,filter_total_three_sigma_arcsec\n";
  auto cell = [](const json& v) {
    return v.is_number() ? format_number(v.get<double>(), 10) : std::string("nan");
  };
  // The comparison of /covariance_budget, one entry per evaluation in its order.
  const json none;
  const json* comparison = nullptr;
  if (b.contains("covariance_budget") && b.at("covariance_budget").is_object() &&
      b.at("covariance_budget").contains("comparison"))
    comparison = &b.at("covariance_budget").at("comparison");
  const json& evals = b.at("evaluations");
  for (std::size_t i = 0; i < evals.size(); ++i)
    for (const char* a : kAxes) {
      const json& e = evals.at(i);
      const json& ax = e.at("axes").at(a);
      const json* cmp =
          comparison && i < comparison->size() ? &comparison->at(i).at("axes").at(a) : nullptr;
      auto cmp_of = [&](const json& source, const char* key) -> const json& {
        if (!cmp) return none;
        for (const json& r : cmp->at("sources"))
          if (r.at("source") == source) return r.at(key);
        return none;
      };
      for (const json& t : ax.at("terms"))
        o << e.at("phase").get<std::string>() << ',' << cell(e.at("t_s")) << ',' << a << ','
          << t.at("source").get<std::string>() << ',' << cell(t.at("alone_three_sigma_arcsec"))
          << ',' << cell(t.at("share")) << ',' << cell(t.at("all_but_three_sigma_arcsec")) << ','
          << cell(t.at("drop_sigma2_arcsec2")) << ',' << cell(t.at("drop_share")) << ','
          << cell(ax.at("full").at("three_sigma_arcsec")) << ','
          << cell(ax.at("full").at("three_sigma_ci95_arcsec").at(0)) << ','
          << cell(ax.at("full").at("three_sigma_ci95_arcsec").at(1)) << ','
          << cell(ax.at("rss_alone_three_sigma_arcsec")) << ',' << cell(ax.at("rss_ratio")) << ','
          << (ax.at("linear").is_boolean() ? (ax.at("linear").get<bool>() ? "1" : "0") : "nan")
          << ',' << cell(cmp_of(t.at("source"), "lincov_alone_three_sigma_arcsec")) << ','
          << cell(cmp_of(t.at("source"), "lincov_share")) << ','
          << cell(cmp_of(t.at("source"), "filter_three_sigma_arcsec")) << ','
          << cell(cmp ? cmp->at("lincov_three_sigma_arcsec") : none) << ','
          << cell(cmp ? cmp->at("filter_three_sigma_arcsec") : none) << '\n';
    }
  return o.str();
}

}  // namespace platalign
