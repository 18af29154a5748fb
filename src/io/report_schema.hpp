#pragma once
/// \file report_schema.hpp
/// The report document's schema name (docs/report-schema.md), shared by its writer
/// (src/report.cpp) and its readers (src/report/, `platalign check`), and the one way
/// to open a report for reading.
#include <filesystem>

#include "io/json_reader.hpp"

namespace platalign {

inline constexpr const char* kReportSchema = "platalign-report/1";
/// The error budget's document, budget.json of `platalign budget` (docs/budget-schema.md).
inline constexpr const char* kBudgetSchema = "platalign-budget/1";
/// The observability analysis' document, observability.json of `platalign observability`
/// (docs/observability-schema.md).
inline constexpr const char* kObservabilitySchema = "platalign-observability/1";
/// The schedule design's document, design.json of `platalign design` (docs/design-schema.md).
inline constexpr const char* kDesignSchema = "platalign-design/1";

/// Read and parse a report.json and check that it is a JSON object whose /schema is
/// kReportSchema. Throws InputError naming the file (and the key).
JsonReader load_report_json(const std::filesystem::path& file);
/// The same for a budget.json (/schema kBudgetSchema).
JsonReader load_budget_json(const std::filesystem::path& file);
/// The same for an observability.json (/schema kObservabilitySchema).
JsonReader load_observability_json(const std::filesystem::path& file);
/// The same for a design.json (/schema kDesignSchema).
JsonReader load_design_json(const std::filesystem::path& file);

}  // namespace platalign
