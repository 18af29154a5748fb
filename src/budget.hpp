#pragma once
/// \file budget.hpp
/// The Monte Carlo error budget of a case (`platalign budget`, schema docs/budget-schema.md,
/// "platalign-budget/1"): every truth-model error source enabled in the case, each alone
/// and all but it, beside the full case, per axis (alpha, beta, gamma) and phase at the
/// claim times, with the root-sum-square check of linearity.
///
/// Conventions (stated in budget.json as well):
///  * the filter is the full case's: its tuning (/fine/P0, /Q, /R, resolved once from the
///    full case, `from_sensors` included) is pinned for every budget run; only the truth's
///    sources change (pin_tuning);
///  * every Monte Carlo has the case's seed and run count, so run r of each draws from the
///    same streams (rng.hpp) and a term switched off leaves every other term's draws as
///    they were (sensors.cpp consumes the draws of a disabled term): common random numbers;
///  * the statistics are those of report.json (build_report): 3-sigma = 3 x the sample
///    standard deviation over the successful runs at the epoch.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "case.hpp"
#include "io/report_schema.hpp"  // kBudgetSchema
#include "montecarlo.hpp"

namespace platalign {

/// One error source of the truth model: how to tell it is on in a case and how to
/// switch it off (the rest of the case unchanged).
struct BudgetSource {
  std::string id;     ///< e.g. "accelerometer_bias"
  std::string title;  ///< e.g. "accelerometer bias K_a0 (Eq 8)"
  std::string key;    ///< the case key (JSON pointer) of the term, e.g. "/accelerometer/bias_ug"
  std::function<bool(const Case&)> enabled;
  std::function<void(Case&)> switch_off;
};

/// Every source the truth model has, in case-file order: the nine RandomTerms of the
/// accelerometer and gyro, the two noises and the initial attitude dispersion. The one
/// table of sources.
const std::vector<BudgetSource>& budget_source_table();

/// The sources enabled in c (a RandomTerm with enabled = true; a noise enabled with a
/// non-zero sigma; an initial attitude dispersion with a non-zero half range), in table
/// order.
std::vector<const BudgetSource*> enabled_budget_sources(const Case& c);

/// The sources a budget of c decomposes: the enabled ones except those kept on in every
/// run (`keep`, ids: conditions of the budget rather than sources, e.g. the initial
/// attitude dispersion, so that each sensor term alone is seen over the attitudes).
/// Throws InputError naming --keep for an id that is not a source of the table or not
/// enabled in c, and CaseError naming `case_file` when no source is left (nothing to
/// budget).
std::vector<const BudgetSource*> budget_sources(const Case& c, const std::vector<std::string>& keep,
                                                const std::string& case_file);

/// The full case's filter tuning (c.fine, c.tuning) written into variant: the budget's
/// filter is the same in every run, whatever sources the variant's truth has.
void pin_tuning(Case& variant, const Case& full);

/// The full case with only the sources in `on` (indices into `sources`) left on, its
/// tuning pinned to the full case's.
Case budget_variant(const Case& full, const std::vector<const BudgetSource*>& sources,
                    const std::vector<bool>& on);

struct BudgetOptions {
  int runs = 1000;
  int threads = 0;  ///< 0: all cores
  std::uint64_t seed = 1;
  std::string case_file;  ///< for the document
  /// Ids of enabled sources kept on in every run, not budgeted (budget_sources).
  std::vector<std::string> keep;
  /// Called once per Monte Carlo when it has finished: its index (1-based), the total, its
  /// label, its wall time in s. Empty: none.
  std::function<void(int done, int total, const std::string& label, double wall_s)> progress;
  /// Called after the covariance analyses of the covariance budget (the filter's budget,
  /// the linear covariance analysis, run on two threads unless threads = 1; then both
  /// together): a label and the wall time in s. Empty: none.
  std::function<void(const std::string& label, double wall_s)> covariance_progress;
};

/// The budget document (docs/budget-schema.md) of case c: 1 + 2 n Monte Carlos for n
/// enabled sources (a variant whose set of sources equals another's is run once), each
/// reduced to the statistics it needs through build_report() before the next runs.
/// `covariance_budget`: the filter's covariance split by P0, Q and R at the fine
/// evaluations, the linear covariance analysis of the true errors by physical source at
/// every evaluation, and both beside the Monte Carlo (docs/budget-schema.md); a case the
/// analyses cannot linearise records the reason there. Throws CaseError for a case
/// without any enabled source.
nlohmann::json build_budget(const Case& c, const BudgetOptions& opt);

/// budget.csv: one row per evaluation epoch, axis and source (docs/budget-schema.md).
std::string budget_csv(const nlohmann::json& budget);

}  // namespace platalign
