#include "trace.hpp"

#include <stdexcept>

#include "fine_augmented.hpp"

namespace platalign {

using nlohmann::json;

namespace {
json vec(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }
json mat(const Mat3& m) {
  json a = json::array();
  for (int i = 0; i < 3; ++i) a.push_back(json::array({m(i, 0), m(i, 1), m(i, 2)}));
  return a;
}
template <typename M>
json matN(const M& m) {
  json a = json::array();
  for (int i = 0; i < m.rows(); ++i) {
    json row = json::array();
    for (int k = 0; k < m.cols(); ++k) row.push_back(m(i, k));
    a.push_back(row);
  }
  return a;
}
}  // namespace

json build_trace(const Case& c, const RunResult& r) {
  if (!r.ok) throw std::runtime_error("cannot export a failed run: " + r.failure);
  const Measurements& meas = r.sim.meas;
  const TruthSamples& tr = r.sim.truth;
  const int K = meas.periods();
  json j;
  j["format"] = kTraceFormat;
  j["case_name"] = c.name;
  j["seed"] = r.seed;
  j["run_index"] = r.run_index;
  j["site"] = {{"latitude_rad", c.site.latitude_rad},
               {"longitude_rad", c.site.longitude_rad},
               {"height_m", c.site.height_m},
               {"omega_ie_rad_per_s", kOmegaIe},
               {"g_mps2", tr.g_mps2},
               {"gravity_model",
                c.gravity.kind == GravityModel::Kind::kConstant ? "constant" : "wgs84_somigliana"}};
  j["timing"] = {{"torque_period_s", c.timing.torque_period_s},
                 {"filter_period_s", c.timing.filter_period_s},
                 {"coarse_duration_s", c.timing.coarse_duration_s},
                 {"total_duration_s", c.timing.total_duration_s}};
  json t = json::array(), w = json::array(), f = json::array(), fc = json::array();
  for (int k = 1; k <= K; ++k) {
    t.push_back(meas.timeline.t(k));
    w.push_back(vec(meas.w_cmd_p[k - 1]));
    f.push_back(vec(meas.f_meas_p[k - 1]));
    fc.push_back(vec(tr.f_true_p[k - 1]));
  }
  j["samples"] = {{"t_s", t}, {"w_cmd_rad_per_s", w}, {"f_p_mps2", f}};
  j["accelerometer"] = {{"sample", to_string(c.accelerometer.sample)},
                        {"noise_sigma_mps2", r.draws.errors.sigma_a_mps2}};
  json hist_t = r.coarse.history_t_s;
  j["coarse_settings"] = {{"solver", c.coarse.solver},
                          {"epoch_a_s", c.coarse.epoch_a_or_first(c.timing.torque_period_s)},
                          {"epoch_b_s", c.coarse.epoch_b_or_last(c.timing.coarse_duration_s)},
                          {"stride", c.coarse.stride},
                          {"min_separation_rad", c.coarse.min_separation_rad},
                          {"history_t_s", hist_t}};
  // P0 as the filter builds it (rotated into c at the start of the fine phase).
  const auto& fs = c.fine;
  const Eigen::MatrixXd P0 = augmented_initial_covariance(
      fs, C_i_n(c.site, meas.timeline.coarse_end_s()) * r.coarse.C_c_i_end);
  // The augmented blocks (docs/algorithm.md §11), in state order after Eq 20's nine; P0
  // above covers them. Empty for the 9-state filter.
  json augment = json::array();
  json aug_truth = json::array();
  for (const AugmentSpec& a : fs.augment) {
    augment.push_back(
        {{"id", to_string(a.kind)}, {"size", a.sigma.size()}, {"x0", a.x0}, {"sigma", a.sigma}});
    std::vector<double> t(a.sigma.size());
    true_augmented_state(a.kind, r.draws.errors, t.data());
    for (double v : t) aug_truth.push_back(v);
  }
  j["fine_settings"] = {
      {"P0", matN(P0)},
      {"P0_n_sigma_rad", {fs.P0_level_sigma_rad, fs.P0_azimuth_sigma_rad, fs.P0_level_sigma_rad}},
      {"sigma_g_rad_per_s", fs.Q_gyro_noise_sigma_rad_per_s},
      {"q_drift", fs.Q_drift_rw_psd},
      {"q_acc_bias", fs.Q_acc_bias_rw_psd},
      {"R", mat(measurement_covariance(fs))},
      {"feedback_drift", fs.feedback_drift},
      {"feedback_sign", fs.feedback_sign},
      {"augment", augment}};
  json ct = json::array(), cC = json::array();
  const std::vector<int> hist_k = meas.timeline.coarse_history_periods();
  for (std::size_t i = 0; i < r.coarse.history_t_s.size(); ++i) {
    ct.push_back(r.coarse.history_t_s[i]);
    cC.push_back(mat(tr.C_p_n[hist_k[i]]));
  }
  json ft = json::array(), fC = json::array(), cft = json::array(), cfC = json::array(),
       cx = json::array(), csig = json::array(), cabg = json::array(), cxa = json::array(),
       csa = json::array();
  for (std::size_t e = 0; e < r.fine.epochs.size(); ++e) {
    const FineEpoch& ep = r.fine.epochs[e];
    const FineEpochScore& sc = r.score.fine[e];
    ft.push_back(ep.t_s);
    fC.push_back(mat(tr.C_p_n[ep.period]));
    cfC.push_back(mat(ep.C_c_n));
    json xs = json::array(), ss = json::array();
    for (int i = 0; i < kStates; ++i) {
      xs.push_back(ep.x(i));
      ss.push_back(sc.sigma(i));
    }
    cx.push_back(xs);
    csig.push_back(ss);
    cabg.push_back(vec(sc.abg));
    json xa = json::array(), sa = json::array();
    for (Eigen::Index i = 0; i < ep.x_aug.size(); ++i) {
      xa.push_back(ep.x_aug(i));
      sa.push_back(sc.aug_sigma(i));
    }
    cxa.push_back(xa);
    csa.push_back(sa);
  }
  j["truth"] = {{"C_p_n_t0", mat(tr.C_p_n[0])},
                {"coarse_t_s", ct},
                {"coarse_C_p_n", cC},
                {"fine_t_s", ft},
                {"fine_C_p_n", fC},
                {"D_F_rad_per_s", vec(r.draws.errors.k_g0)},
                {"K_a0_mps2", vec(r.draws.errors.K_a0)},
                {"augmented", aug_truth},
                {"f_p_clean_mps2", fc}};
  json chabg = json::array();
  for (const auto& a : r.score.coarse_history_abg)
    chabg.push_back(a.allFinite() ? vec(a) : json::array({nullptr, nullptr, nullptr}));
  j["cpp"] = {{"coarse_C_ip0_i", mat(r.coarse.C_ip0_i)},
              {"coarse_C_p_n", mat(r.coarse.C_p_n_end)},
              {"coarse_history_abg_rad", chabg},
              {"fine_t_s", ft},
              {"fine_C_c_n", cfC},
              {"fine_x", cx},
              {"fine_sigma", csig},
              {"fine_abg_rad", cabg},
              {"fine_x_aug", cxa},
              {"fine_sigma_aug", csa}};
  return j;
}

}  // namespace platalign
