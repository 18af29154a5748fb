#pragma once
/// \file run_record.hpp
/// The file formats of one alignment run (`platalign run-one`): run.json
/// ("platalign-run/1": the case echo, the run's draws, its final errors) and
/// history.csv (one row per coarse history epoch and per filter epoch). The CSV columns
/// come from kStateLayout: adding a state block adds its columns here by itself.
/// history.csv is all numbers (one header line, then rows of numbers, NaN as `nan`), so
/// `numpy.loadtxt(f, delimiter=",", skiprows=1)` and Octave `csvread(f, 1, 0)` load it;
/// its first column `phase_id` codes the phase (kHistoryPhaseCoarse, kHistoryPhaseFine).
/// Columns and coding: docs/report-schema.md "history.csv".
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "alignment.hpp"
#include "fine_augmented.hpp"

namespace platalign {

inline constexpr const char* kRunSchema = "platalign-run/1";

/// history.csv `phase_id`: a coarse history epoch (the coarse solution from the samples so
/// far; no filter columns, they are nan) or a fine filter epoch.
inline constexpr int kHistoryPhaseCoarse = 0;
inline constexpr int kHistoryPhaseFine = 1;

/// run.json of one run.
nlohmann::json build_run_json(const Case& c, const RunResult& r);

/// The header of history.csv, in column order.
std::vector<std::string> history_columns();
/// The same, then for an augmented filter (fine_augmented.hpp) each block's estimates,
/// sigmas and errors (<id>_hat_<component>_<unit>, sigma_<id>_..., <id>_error_...).
std::vector<std::string> history_columns(const FilterLayout& layout);
/// history.csv of one run (header line, then the rows).
std::string build_history_csv(const RunResult& r);

}  // namespace platalign
