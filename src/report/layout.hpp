#pragma once
/// \file layout.hpp
/// What the report document says about its own shape, so the pages iterate it instead
/// of hard-coding it: the attitude error angles (α, β, γ), the fine filter's state
/// blocks (/state_layout) and the coarse solvers compared (/coarse_solvers). A report
/// written before those keys existed reads as today's fixed lists.
#include <string>
#include <vector>

#include "io/json_reader.hpp"

namespace platalign::report {

/// One attitude error angle of the n frame, as the report names it.
struct Angle {
  const char* key;     ///< "alpha": report keys alpha_arcsec, filter_sigma_alpha_arcsec_mean
  const char* symbol;  ///< α
  const char* about;   ///< the n axis it turns about
  const char* color;
};
inline constexpr Angle kAngles[] = {{"alpha", "\u03B1", "about N, level", "#1f77b4"},
                                    {"beta", "\u03B2", "about U, azimuth", "#ff7f0e"},
                                    {"gamma", "\u03B3", "about E, level", "#2ca02c"}};

/// One block of the fine filter's state (an entry of /state_layout). For a
/// non-attitude block B with unit U and component c the report has
/// /phases/fine/B_error_c_U (a summary), /phases/fine/filter_sigma_B_c_U_{mean,rms} and
/// /envelopes/fine/B_error_c_U (an envelope with filter_sigma_mean). The attitude block
/// is reported as the angles α, β, γ instead.
struct StateBlock {
  std::string id;                       ///< "drift"; [A-Za-z0-9_] (it names keys and plot files)
  std::string title;                    ///< "gyro drift"
  std::string symbol;                   ///< "D_F"
  std::string unit;                     ///< key suffix: "deg_per_h"
  std::string unit_label;               ///< printed: "deg/h"
  std::vector<std::string> components;  ///< "x", "y", "z"
  bool attitude = false;

  std::string summary_key(const std::string& c) const { return id + "_error_" + c + "_" + unit; }
  std::string sigma_key(const std::string& c, const std::string& stat) const {
    return "filter_sigma_" + id + "_" + c + "_" + unit + "_" + stat;
  }
};

/// The layout of today's 9-state filter (φ, D_F, K_a0): reports without /state_layout.
std::vector<StateBlock> default_state_layout();
/// /state_layout, or default_state_layout() when the report has none.
std::vector<StateBlock> state_layout(const JsonReader& d);
/// The non-attitude blocks, in order.
std::vector<StateBlock> estimated_blocks(const std::vector<StateBlock>& layout);

/// One coarse solver of /coarse_solver_comparison (an entry of /coarse_solvers).
struct CoarseSolverRef {
  std::string id;          ///< key under /coarse_solver_comparison
  std::string title;       ///< printed
  bool two_epoch = false;  ///< uses two epochs of the window, not all its samples
};
/// /coarse_solvers, or today's paper, triad, optimal when the report has none.
std::vector<CoarseSolverRef> coarse_solvers(const JsonReader& d);

}  // namespace platalign::report
