#pragma once
/// \file claims.hpp
/// From the Monte Carlo data to envelopes (statistics per epoch) and to the verdicts on
/// the case's claims (verdict.hpp decides one claim from its envelopes).
#include <vector>

#include "montecarlo.hpp"
#include "verdict.hpp"

namespace platalign {

/// Envelopes of alpha, beta, gamma over the phase's epochs, from the MC data.
struct PhaseEnvelopes {
  Envelope alpha, beta, gamma;
};
/// Coarse history epochs, successful runs only.
PhaseEnvelopes coarse_envelopes(const McData& d);
/// Fine epochs.
PhaseEnvelopes fine_envelopes(const McData& d);
/// Envelope of fine series component k (a FineSeries offset).
Envelope fine_series_envelope(const McData& d, int k);
/// Mean over the successful runs of fine series component k at each epoch.
std::vector<double> fine_series_mean(const McData& d, int k);

/// The mean NEES over the successful runs at each fine epoch, with the runs behind it (the
/// last epoch is the report's /phases/fine/nees).
NeesSeries fine_nees(const McData& d);

/// All verdicts of the case's claims. Coarse claims are judged on the final coarse
/// solution (double precision, the window end) when by_time_s reaches it, on the
/// history otherwise; fine claims on the fine envelopes. Every verdict counts the failed
/// runs against /monte_carlo/failed_run_allowance, and every fine verdict the filter's
/// consistency at its evaluation epoch (fine_nees; verdict.hpp `judge`) unless
/// /requirements/accept_inconsistent_filter. Coarse verdicts do not rest on the filter.
std::vector<ClaimResult> evaluate_claims(const Case& c, const McData& d);

}  // namespace platalign
