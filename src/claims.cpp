#include "claims.hpp"

#include <cmath>

namespace platalign {

PhaseEnvelopes coarse_envelopes(const McData& d) {
  PhaseEnvelopes p;
  Envelope* e[3] = {&p.alpha, &p.beta, &p.gamma};
  for (int k = 0; k < 3; ++k) {
    e[k]->t_s = d.coarse_t_s;
    for (int j = 0; j < d.coarse_epochs; ++j) e[k]->stats.push_back(d.coarse(j, k));
  }
  return p;
}

Envelope fine_series_envelope(const McData& d, int k) {
  Envelope env;
  env.t_s = d.fine_t_s;
  for (int e = 0; e < d.fine_epochs; ++e) env.stats.push_back(d.fine(e, k));
  return env;
}

std::vector<double> fine_series_mean(const McData& d, int k) {
  std::vector<double> m(d.fine_epochs);
  for (int e = 0; e < d.fine_epochs; ++e) m[e] = d.fine(e, k).mean;
  return m;
}

NeesSeries fine_nees(const McData& d) {
  NeesSeries n;
  n.t_s = d.fine_t_s;
  n.dof = d.filter_states;
  for (int e = 0; e < d.fine_epochs; ++e) {
    // Over the successful runs; an infinite NEES is an inconsistent one (mean infinite).
    const Summary& s = d.fine(e, FineSeries::kNees);
    n.mean.push_back(s.mean);
    n.runs.push_back(s.n);
  }
  return n;
}

PhaseEnvelopes fine_envelopes(const McData& d) {
  PhaseEnvelopes p;
  p.alpha = fine_series_envelope(d, FineSeries::kAbg + 0);
  p.beta = fine_series_envelope(d, FineSeries::kAbg + 1);
  p.gamma = fine_series_envelope(d, FineSeries::kAbg + 2);
  return p;
}

namespace {

/// The coarse envelopes with the window-end epoch replaced (or appended) by the final
/// coarse solution of every successful run.
PhaseEnvelopes coarse_with_final(const McData& d, const PhaseEnvelopes& history, double t_end_s) {
  PhaseEnvelopes ce = history;
  Envelope* e[3] = {&ce.alpha, &ce.beta, &ce.gamma};
  for (int k = 0; k < 3; ++k) {
    if (!e[k]->t_s.empty() && std::abs(e[k]->t_s.back() - t_end_s) < 1e-9) {
      e[k]->stats.back() = d.coarse_final(k);
    } else {
      e[k]->t_s.push_back(t_end_s);
      e[k]->stats.push_back(d.coarse_final(k));
    }
  }
  return ce;
}

}  // namespace

std::vector<ClaimResult> evaluate_claims(const Case& c, const McData& d) {
  const PhaseEnvelopes coarse = coarse_envelopes(d);
  const PhaseEnvelopes fine = fine_envelopes(d);
  const double t_coarse_end = c.timeline().coarse_end_s();
  // Every claim's statistics leave out the same failed runs: each verdict counts them.
  RunFailures failures;
  failures.runs = d.runs;
  failures.failed = d.failed();
  failures.allowance = c.monte_carlo.failed_run_allowance;
  const NeesSeries nees = fine_nees(d);
  const ConsistencyRule fine_rule{&nees, c.requirements.accept_inconsistent_filter};
  std::vector<ClaimResult> out;
  for (const auto& cl : c.claims) {
    if (cl.phase == "coarse") {
      const PhaseEnvelopes ce = cl.by_time_s >= c.timing.coarse_duration_s - 1e-9
                                    ? coarse_with_final(d, coarse, t_coarse_end)
                                    : coarse;
      out.push_back(evaluate_claim(cl, ce.alpha, ce.beta, ce.gamma, failures));
    } else {
      out.push_back(evaluate_claim(cl, fine.alpha, fine.beta, fine.gamma, failures, fine_rule));
    }
  }
  return out;
}

}  // namespace platalign
