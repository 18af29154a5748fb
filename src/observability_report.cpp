#include "observability_report.hpp"

#include <cmath>

#include "fine_augmented.hpp"
#include "io/format.hpp"
#include "report.hpp"  // tool_json, utc_now

namespace platalign {

using nlohmann::json;

namespace {

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

/// "<block>_<axis>": the state's id, e.g. "drift_y".
std::string state_id(const StateBlock& b, int i) {
  return std::string(b.id) + "_" + component_name(b.size, i);
}

}  // namespace

json observability_case_json(const ObservabilityCase& oc) {
  const Case& c = *oc.c;
  const ObservabilityModel& m = oc.model;
  const ObservabilityResult& r = oc.result;
  json states = json::array();
  for (const StateBlock& b : m.blocks)
    for (int i = 0; i < b.size; ++i) {
      const int k = b.offset + i;
      states.push_back(
          {{"id", state_id(b, i)},
           {"block", b.id},
           {"title", std::string(b.title) + " " + component_name(b.size, i)},
           {"unit", b.unit},
           {"prior_sigma", std::sqrt(m.P0(k, k)) / b.unit_si},
           {"degree_end", r.degree.empty() ? json(nullptr) : json(r.degree.back()(k))},
           {"sigma_ratio_end",
            r.degree.empty() ? json(nullptr) : json(std::sqrt(1.0 - r.degree.back()(k)))},
           {"t_observable_s", num(r.t_observable_s[k])}});
    }
  json degree = json::array(), lambda = json::array();
  for (std::size_t j = 0; j < r.t_s.size(); ++j) {
    json d = json::array(), l = json::array();
    for (int k = 0; k < m.states(); ++k) {
      d.push_back(r.degree[j](k));
      l.push_back(r.lambda[j](k));
    }
    degree.push_back(d);
    lambda.push_back(l);
  }
  json directions = json::array();
  for (const ObservabilityDirection& dir : r.directions) {
    json u = json::object();
    for (const StateBlock& b : m.blocks)
      for (int i = 0; i < b.size; ++i) u[state_id(b, i)] = dir.u(b.offset + i);
    directions.push_back({{"lambda", dir.lambda},
                          {"sigma_ratio", dir.sigma_ratio},
                          {"observable", dir.lambda >= kObservableInformationRatio},
                          {"name", dir.name},
                          {"u", u}});
  }
  json axes = json::array();
  for (const NamedAxis& a : m.axes)
    axes.push_back({{"name", a.name}, {"u_p", {a.u_p.x(), a.u_p.y(), a.u_p.z()}}});
  return {{"case", {{"name", c.name}, {"file", oc.file}, {"description", c.description}}},
          {"schedule",
           {{"fine", describe_schedule(c.fine_schedule)},
            {"fine_echo",
             c.echo.contains("schedule") ? c.echo["schedule"].value("fine", json()) : json()}}},
          {"site", {{"latitude_deg", c.site.latitude_rad / units::deg}}},
          {"attitude",
           "the centre of the initial-attitude dispersion (nominal run: no sensor "
           "error, no noise)"},
          {"fine_start_s", m.t0_s},
          {"epochs", m.t_s.size()},
          {"axes", axes},
          {"states", states},
          {"rank",
           {{"states", m.states()},
            {"structural", r.structural_rank},
            {"tolerance", kRankTolerance},
            {"observable_directions", r.observable_directions},
            {"information_ratio_threshold", kObservableInformationRatio}}},
          {"unobservable", r.unobservable},
          {"directions", directions},
          {"series", {{"t_s", r.t_s}, {"degree", degree}, {"lambda", lambda}}},
          {"wall_s", oc.wall_s}};
}

json observability_document(const std::vector<ObservabilityCase>& cases) {
  json j;
  j["schema"] = kObservabilitySchema;
  j["tool"] = tool_json();
  j["generated_utc"] = utc_now();
  j["definitions"] = {
      {"state",
       "the fine filter's error state at the start of the fine phase (x_0), its "
       "attitude block in computed (= platform) axes"},
      {"lambda",
       "generalised eigenvalue of the observability Gramian against the prior information "
       "(W v = lambda P0^-1 v): the measurements' information along v relative to the prior's"},
      {"sigma_ratio",
       "1/sqrt(1 + lambda): posterior / prior standard deviation along a direction in the "
       "prior's whitened metric (the plain ratio when the prior is uncorrelated)"},
      {"degree", "1 - posterior / prior variance of one state, without process noise"},
      {"t_observable_s",
       "first filter epoch (case time, s) at which degree >= 0.5; null: not within the phase"},
      {"observable", "lambda >= 1: the alignment learns at least as much as it knew"}};
  json list = json::array();
  for (const auto& oc : cases) list.push_back(observability_case_json(oc));
  j["cases"] = list;
  return j;
}

std::string observability_csv(const json& doc) {
  std::string s = "case_index,case,t_s,state,degree,sigma_ratio\n";
  for (std::size_t ci = 0; ci < doc.at("cases").size(); ++ci) {
    const json& c = doc.at("cases")[ci];
    const std::string name = c.at("case").at("name").get<std::string>();
    const json& t = c.at("series").at("t_s");
    const json& d = c.at("series").at("degree");
    const json& states = c.at("states");
    for (std::size_t j = 0; j < t.size(); ++j)
      for (std::size_t k = 0; k < states.size(); ++k) {
        const double dk = d[j][k].get<double>();
        s += std::to_string(ci) + "," + name + "," + format_number(t[j].get<double>(), 10) + "," +
             states[k].at("id").get<std::string>() + "," + format_number(dk, 10) + "," +
             format_number(std::sqrt(std::max(0.0, 1.0 - dk)), 10) + "\n";
      }
  }
  return s;
}

}  // namespace platalign
