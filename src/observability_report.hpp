#pragma once
/// \file observability_report.hpp
/// The document of `platalign observability` (docs/observability-schema.md,
/// "platalign-observability/1"): for each case analysed, its schedule, the states with
/// their prior sigma (report units), degree of observability over time and the epoch it
/// becomes observable, the Gramian's generalised eigenvalues over time, and the named
/// eigen-directions at the end of the fine phase. observability.csv: one row per case,
/// epoch and state.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "case.hpp"
#include "io/report_schema.hpp"  // kObservabilitySchema
#include "observability.hpp"

namespace platalign {

struct ObservabilityCase {
  const Case* c = nullptr;
  std::string file;  ///< the case file as given
  ObservabilityModel model;
  ObservabilityResult result;
  double wall_s = 0.0;
};

/// One entry of /cases.
nlohmann::json observability_case_json(const ObservabilityCase& oc);
/// The whole document.
nlohmann::json observability_document(const std::vector<ObservabilityCase>& cases);
/// observability.csv of the document: case_index (the position in /cases), case, t_s,
/// state, degree, sigma_ratio.
std::string observability_csv(const nlohmann::json& doc);

}  // namespace platalign
