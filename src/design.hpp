#pragma once
/// \file design.hpp
/// Torque-schedule design (`platalign design CASE --max-rate-deg-per-s R`): the fine
/// schedule that reaches the case's fine claims soonest at 3 sigma, searched over a
/// parametrised family within the platform's rate limit, ranked by the linear covariance
/// analysis of the true errors (covariance_analysis.hpp: the unmodelled terms of the truth
/// are in it, so a 9-state filter on a realistic platform is designed for what it really
/// achieves), and confirmed by a Monte Carlo of the winner (and of the case's own
/// schedule, for the gain).
///
/// The family (every member a valid /schedule/fine of the case format):
///  * single_axis: axis x, y or z of the platform, at each rate of the ladder;
///  * multi_axis: every ordered sequence of 2 or 3 distinct platform axes, at each rate,
///    dwelling each dwell time on an axis, repeated.
/// Ranking: the largest time-to-bound over the fine claims (the first epoch after which
/// the claim's 3 sigma stays below its bound, covariance_claims); a candidate that never
/// reaches one ranks after every one that does; ties by the smallest relative margin at
/// the claims' times, larger first. Screening on `screen_attitudes` nominal trajectories,
/// the best `finalists` again on `final_attitudes`.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "case.hpp"
#include "io/report_schema.hpp"  // kDesignSchema

namespace platalign {

/// The stated range of --max-rate-deg-per-s (deg/s): the case's schedule rate range.
inline constexpr double kDesignMaxRateLimit_deg_per_s = 1000.0;

struct DesignOptions {
  double max_rate_deg_per_s = 0.0;  ///< the platform's rate limit (required, > 0)
  /// Candidate rates (deg/s), those above the limit dropped; the limit itself is added.
  std::vector<double> rates_deg_per_s = {1, 2, 3, 4, 6, 8, 10, 15, 20, 30};
  std::vector<double> dwells_s = {10, 20, 30, 60, 120};  ///< multi-axis dwell per axis
  int screen_attitudes = 8;
  int final_attitudes = 64;
  int finalists = 8;
  int runner_ups = 5;       ///< reported after the winner
  int confirm_runs = 1000;  ///< Monte Carlo runs of the confirmation
  std::uint64_t seed = 1;   ///< of the confirmation
  int threads = 0;          ///< 0: all cores
  std::string case_file;    ///< as given (echoed)
  /// Progress: stage ("screen", "final", "confirm"), done, total.
  std::function<void(const std::string&, int, int)> progress;
};

/// The design document (docs/design-schema.md). `base_doc` is the case file's JSON (the
/// candidates are it with /schedule/fine replaced, loaded by the case loader). Throws
/// CaseError for a case without fine claims or with period-mean samples (the analysis'
/// limit), std::invalid_argument for options out of range.
nlohmann::json design_schedule(const nlohmann::json& base_doc, const DesignOptions& opt);

/// The designed case: the case file with the winner's /schedule/fine, its name suffixed
/// "_designed" and its description saying where the schedule came from.
nlohmann::json designed_case(const nlohmann::json& base_doc, const nlohmann::json& design);

}  // namespace platalign
