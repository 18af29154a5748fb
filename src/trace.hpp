#pragma once
/// \file trace.hpp
/// Trace export (docs/algorithm.md §7, format "platalign-trace/1"): one run's complete
/// inputs to the alignment, its truth, and the C++ alignment results, for the
/// independent Octave reference (reference/crosscheck.m).
#include <nlohmann/json.hpp>

#include "alignment.hpp"

namespace platalign {

inline constexpr const char* kTraceFormat = "platalign-trace/1";

/// Build the trace of one completed run (throws std::runtime_error if the run failed).
nlohmann::json build_trace(const Case& c, const RunResult& r);

}  // namespace platalign
