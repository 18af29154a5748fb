#pragma once
/// \file tuning.hpp
/// The fine filter's tuning, /fine/P0, /fine/Q and /fine/R. Each value is explicit in the
/// case or "from_sensors" (the default): derived from the case's own sensor model, and the
/// attitude P0 from the chosen coarse solver's analytic prediction at the site
/// (predictions.hpp). Every explicit value is compared with the derived one; beyond
/// kTuningWarningFactor either way (in sigma) it is a warning in the console and the
/// report. docs/conventions.md, "Filter tuning from the sensors", has the formulas.
#include <string>
#include <vector>

#include "case.hpp"
#include "io/json_reader.hpp"

namespace platalign {

/// The value of a /fine/P0, /Q or /R member (or of the whole object) that asks for it to
/// be derived from the sensors.
inline constexpr const char* kFromSensors = "from_sensors";

/// An explicit sigma more than this factor above or below the truth model's is flagged.
inline constexpr double kTuningWarningFactor = 2.0;

/// Read /fine/P0, /Q, /R of the merged case document into c.fine and c.tuning. c's site,
/// gravity, timing, sensors and coarse spec must be parsed already. Throws InputError
/// naming the key when a derived value is unusable (e.g. R = 0 with the noise off).
void resolve_tuning(const JsonReader& r, Case& c);

/// The truth-model error terms the filter's state does not model, enabled in the case
/// (e.g. "/gyro/torquer_scale_factor_ppm"): the filter cannot be consistent with them.
std::vector<std::string> unmodelled_terms(const Case& c);

/// The warnings of c.tuning and the unmodelled terms, one sentence each.
std::vector<std::string> tuning_warnings(const Case& c);

}  // namespace platalign
