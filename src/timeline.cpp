#include "timeline.hpp"

#include <cmath>

namespace platalign {

Timeline Timeline::of(const TimingSpec& timing, double coarse_history_step_s) {
  Timeline tl;
  const double T = timing.torque_period_s;
  tl.torque_period_s = T;
  tl.periods = static_cast<int>(std::lround(timing.total_duration_s / T));
  tl.coarse_periods = static_cast<int>(std::lround(timing.coarse_duration_s / T));
  tl.periods_per_filter = static_cast<int>(std::lround(timing.filter_period_s / T));
  tl.fine_epochs = static_cast<int>(
      std::lround((timing.total_duration_s - timing.coarse_duration_s) / timing.filter_period_s));
  tl.history_step = static_cast<int>(std::lround(coarse_history_step_s / T));
  return tl;
}

std::vector<double> Timeline::fine_epoch_times() const {
  std::vector<double> t_s;
  t_s.reserve(fine_epochs);
  for (int j = 1; j <= fine_epochs; ++j) t_s.push_back(fine_epoch_time(j));
  return t_s;
}

std::vector<int> Timeline::coarse_history_periods() const {
  std::vector<int> k;
  for (int i = history_step; history_step > 0 && i <= coarse_periods; i += history_step)
    k.push_back(i);
  return k;
}

std::vector<double> Timeline::coarse_history_times() const {
  std::vector<double> t_s;
  for (int k : coarse_history_periods()) t_s.push_back(t(k));
  return t_s;
}

}  // namespace platalign
