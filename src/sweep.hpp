#pragma once
/// \file sweep.hpp
/// `platalign sweep`: every point of a study (study.hpp) evaluated by a method, points in
/// parallel, into the study document (study.json, docs/study-schema.md).
///
/// A method turns one point's case into the point's summary: a small JSON object (the
/// phases' 3σ with their 95 % intervals, the verdicts with time-to-bound and margin, the
/// NEES, the failed runs, the fine 3σ envelope over time; docs/study-schema.md "point").
/// The Monte Carlo method (monte_carlo_method()) runs run_monte_carlo and keeps only
/// that summary of its report, so a finished point costs a few kB whatever its run
/// count. The linear covariance method (covariance_method()) returns the same summary
/// from the analysis of the point's case. Every point runs the study's runs with the
/// study's one seed: run r of every point draws from the streams of (seed, r, source)
/// (rng.hpp), the common random numbers that make differences between points differences
/// of the case, not of sampling.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "case.hpp"
#include "study.hpp"

namespace platalign {

/// What a method is asked to do for one point.
struct PointRequest {
  int runs = 1;
  std::uint64_t seed = 0;
  int threads = 1;     ///< worker threads for this point
  int concurrent = 1;  ///< points evaluated at the same time (for a memory estimate)
  std::string origin;  ///< names the point in messages
};

/// A point evaluator. `evaluate` returns the point summary or throws: an InputError or
/// any std::exception but Interrupted makes the point a failed point with that reason.
struct SweepMethod {
  std::string id;     ///< "monte_carlo" or "covariance": study.json /study/method, /points/i/method
  std::string title;  ///< in words, for the pages
  std::function<nlohmann::json(const Case&, const PointRequest&)> evaluate;
};

/// The Monte Carlo method: run_monte_carlo with the request's runs, seed and threads,
/// build_report, point_summary() of it.
SweepMethod monte_carlo_method();

/// The linear covariance method (src/sweep_covariance.cpp): covariance_analysis(c,
/// covariance_options_for(c)) of the point's case, summarised by point_summary() of the
/// `run --method covariance` report with the /phases and /envelopes/fine of the analysis:
/// no runs (runs 0, no failed run), no mean, each 3-sigma's interval the attitude sample's
/// (covariance_envelopes), the fine NEES the expected NEES against the band of the study's
/// run count. The study's runs set the attitude sample (at most 64) and that band. A point
/// runs on one thread (`--jobs` spreads the points). An analysis that throws (degenerate
/// nominal coarse geometry, period-mean samples, a filter failure) fails the point.
SweepMethod covariance_method();

/// The point summary of a report document (docs/report-schema.md), read by JSON pointer:
/// /runs, the first failed runs, /phases (α β γ Summaries' mean, std, 3σ and its CI, the
/// fine NEES), /verdicts (each with time_to_bound_s, margin and its consistency) and the
/// fine 3σ envelope of α β γ.
nlohmann::json point_summary(const nlohmann::json& report);

struct SweepOptions {
  int jobs = 0;     ///< points at a time (at most points and threads); 0: min(points, threads)
  int threads = 0;  ///< worker threads in all, 0: all cores; each point gets threads / jobs
  /// Called after every finished point (one call at a time): points done, points in all,
  /// the finished point's index and whether it failed.
  std::function<void(int done, int total, int index, bool failed)> progress;
};

struct SweepResult {
  nlohmann::json doc;  ///< study.json
  int points = 0;
  int failed = 0;
  double wall_s = 0.0;
  int jobs = 1;
  int threads_per_point = 1;
};

/// Evaluate every point of `s` with `method`. Throws Interrupted (SIGINT/SIGTERM), and
/// std::runtime_error if a worker thread cannot be created; a point that fails is
/// recorded in the document with its reason.
SweepResult run_sweep(const Study& s, const SweepMethod& method, const SweepOptions& opt);

/// study.csv of a study document: one header line, one row per point, numbers only
/// (NaN as nan; docs/study-schema.md "study.csv").
std::string build_study_csv(const nlohmann::json& study_doc);

}  // namespace platalign
