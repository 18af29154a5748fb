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
#include <optional>
#include <string>

#include "case.hpp"
#include "montecarlo.hpp"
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

/// How a sweep was computed (study.json /performance): points at a time, threads per point,
/// MPI ranks, shards merged, wall time so far.
struct SweepLayout {
  int jobs = 1;
  int threads_per_point = 1;
  int mpi_ranks = 1;
  int shards = 1;
  double wall_s = 0.0;
};

/// The study document of evaluated points (results[i]: point i's status and summary, as
/// run_sweep's workers record them).
SweepResult assemble_sweep(const Study& s, const SweepMethod& method,
                           const std::vector<StudyPoint>& points,
                           std::vector<nlohmann::json> results, const std::vector<double>& wall,
                           const SweepLayout& layout);

// --- A Monte Carlo sweep as (point, block) work items: shards and MPI ranks ----------------
// (docs/distributed.md). The same study document as run_sweep with monte_carlo_method(),
// bit for bit but /performance and /generated_utc.

/// The McOptions of every point of a Monte Carlo sweep.
McOptions sweep_point_options(const Study& s, int threads);
/// monte_carlo_method()'s summary of a point's finished Monte Carlo.
nlohmann::json monte_carlo_point_summary(const Case& c, const McData& d, const McOptions& opt,
                                         const std::string& origin);

struct SweepItem {
  int point = 0;  ///< index into the study's points
  int block = 0;  ///< block of that point's Monte Carlo
};

/// The points of a study, their cases, and the work items of the points that have one:
/// item i is block i mod B of the (i div B)-th such point (B blocks a point). A point whose
/// values, case or memory estimate fail is failed before any run, with run_sweep's reason.
struct SweepPlan {
  std::vector<StudyPoint> points;
  std::vector<std::optional<Case>> cases;  ///< [point]; empty: failed, reasons[point] says why
  std::vector<std::string> reasons;
  std::vector<int> valid;  ///< the points with a case, ascending
  int blocks_per_point = 0;
  std::int64_t items() const { return static_cast<std::int64_t>(valid.size()) * blocks_per_point; }
  SweepItem item(std::int64_t i) const;
};
SweepPlan plan_sweep(const Study& s);

/// The items next_item(worker) hands out (ascending: a counter or a range; -1 or >= items()
/// when none is left; called by one worker at a time), on `threads` threads: per point, the
/// part of its Monte Carlo they make (empty for a point none of them belongs to).
std::vector<std::optional<McPart>> run_sweep_items(
    const Study& s, const SweepPlan& plan, int threads,
    const std::function<std::int64_t(int worker)>& next_item);

/// A point's result (as run_sweep records it) from its part holding all its blocks; its
/// Monte Carlo wall time into *wall_s.
nlohmann::json finish_sweep_point(const Study& s, const SweepMethod& method, const SweepPlan& plan,
                                  int point, McPart&& part, double* wall_s = nullptr);
/// The study document from the points' results (finish_sweep_point(); the failed points'
/// reasons are filled in here).
SweepResult finish_sweep(const Study& s, const SweepMethod& method, const SweepPlan& plan,
                         std::vector<nlohmann::json>&& results, const std::vector<double>& wall,
                         const SweepLayout& layout);

/// study.csv of a study document: one header line, one row per point, numbers only
/// (NaN as nan; docs/study-schema.md "study.csv").
std::string build_study_csv(const nlohmann::json& study_doc);

}  // namespace platalign
