#pragma once
/// \file timeline.hpp
/// The time grids of a run, defined once: torque periods k = 1..K cover ((k-1)T, kT];
/// the coarse window is periods 1..Kc; fine epoch j = 1..E ends at period Kc + j P
/// (P torque periods per filter period); the coarse error history is sampled every
/// `history_step` periods inside the window. Every module that needs an epoch time or
/// its period index asks this struct.
#include <vector>

namespace platalign {

/// The case's timing (the `timing` section): what the grids are built from.
struct TimingSpec {
  double torque_period_s = 0.1;     ///< s
  double filter_period_s = 1.0;     ///< s
  double coarse_duration_s = 10.0;  ///< s
  double total_duration_s = 480.0;  ///< s
};

struct Timeline {
  double torque_period_s = 0.1;  ///< T, s
  int periods = 0;               ///< K: torque periods in the run
  int coarse_periods = 0;        ///< Kc: torque periods in the coarse window
  int periods_per_filter = 1;    ///< P: torque periods per filter period
  int fine_epochs = 0;           ///< E: filter epochs in the fine phase
  int history_step = 1;          ///< torque periods between coarse history epochs

  static Timeline of(const TimingSpec& timing, double coarse_history_step_s);

  double t(int k) const { return k * torque_period_s; }  ///< end of period k, s
  double coarse_end_s() const { return t(coarse_periods); }
  /// Period whose end is fine epoch j (1-based).
  int fine_epoch_period(int j) const { return coarse_periods + j * periods_per_filter; }
  double fine_epoch_time(int j) const { return t(fine_epoch_period(j)); }
  std::vector<double> fine_epoch_times() const;      ///< [j-1]: fine epoch j, s
  std::vector<int> coarse_history_periods() const;   ///< k = step, 2 step, ... <= Kc
  std::vector<double> coarse_history_times() const;  ///< t(k) of the above, s
  /// Whether sample k (1..K) is read by the alignment: every sample of the coarse window
  /// (its solvers and history) and the sample of each fine epoch. The Monte Carlo's
  /// streamed engine forms only these (truth.hpp, Sampling::kRead).
  bool sample_read(int k) const {
    return k <= coarse_periods || (k - coarse_periods) % periods_per_filter == 0;
  }
  bool operator==(const Timeline&) const = default;
};

}  // namespace platalign
