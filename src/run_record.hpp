#pragma once
/// \file run_record.hpp
/// The file formats of one alignment run (`platalign run-one`): run.json
/// ("platalign-run/1": the case echo, the run's draws, its final errors) and
/// history.csv (one row per coarse history epoch and per filter epoch). The CSV columns
/// come from kStateLayout: adding a state block adds its columns here by itself.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "alignment.hpp"

namespace platalign {

inline constexpr const char* kRunSchema = "platalign-run/1";

/// run.json of one run.
nlohmann::json build_run_json(const Case& c, const RunResult& r);

/// The header of history.csv, in column order.
std::vector<std::string> history_columns();
/// history.csv of one run (header line, then the rows).
std::string build_history_csv(const RunResult& r);

}  // namespace platalign
