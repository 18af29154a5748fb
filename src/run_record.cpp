#include "run_record.hpp"

#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "fine_augmented.hpp"
#include "report.hpp"  // tool_json
#include "units.hpp"
#include "version.hpp"

namespace platalign {

using nlohmann::json;

namespace {

const char* const kAbg[3] = {"alpha", "beta", "gamma"};

json abg_json(const Vec3& v) {
  return json{{"alpha_arcsec", v(0) / units::arcsec},
              {"beta_arcsec", v(1) / units::arcsec},
              {"gamma_arcsec", v(2) / units::arcsec}};
}

/// One CSV cell: every value a number that numpy.loadtxt and Octave csvread read (NaN
/// as `nan`, never glibc's `-nan`; infinities as `inf`/`-inf`).
struct Cell {
  double v;
};
std::ostream& operator<<(std::ostream& o, Cell c) {
  if (std::isnan(c.v)) return o << "nan";
  if (std::isinf(c.v)) return o << (c.v > 0 ? "inf" : "-inf");
  return o << c.v;
}

json scaled3(const Vec3& v, double unit) {
  return json::array({v(0) / unit, v(1) / unit, v(2) / unit});
}

}  // namespace

json build_run_json(const Case& c, const RunResult& r) {
  json j;
  j["schema"] = kRunSchema;
  j["tool"] = tool_json();
  j["case"] = c.echo;
  j["seed"] = r.seed;
  j["run_index"] = r.run_index;
  j["ok"] = r.ok;
  j["failure"] = r.failure;
  const CvodeStats& cv = r.sim.truth.cvode;
  j["cvode"] = {{"steps", cv.steps},
                {"rhs_evals", cv.rhs_evals},
                {"error_test_failures", cv.error_test_failures},
                {"solves", cv.solves}};
  j["truth_draws"] = {{"drift_bias_deg_per_h", scaled3(r.draws.errors.k_g0, units::deg_per_h)},
                      {"acc_bias_ug", scaled3(r.draws.errors.K_a0, units::micro_g)}};
  if (!r.coarse.history_t_s.empty() || r.ok)
    j["coarse"] = {{"t_s", c.timing.coarse_duration_s},
                   {"error", abg_json(r.score.coarse_abg)},
                   {"separation_arcsec", r.coarse.separation_rad / units::arcsec}};
  if (!r.score.fine.empty()) {
    const FineEpochScore& last = r.score.fine.back();
    json fine = {{"t_s", last.t_s},
                 {"error", abg_json(last.abg)},
                 {"filter_sigma", abg_json(last.abg_sigma)},
                 {"nees", last.nees}};
    for (const StateBlock& b : kStateLayout) {
      if (b.attitude) continue;
      json e = json::array();
      for (int i = 0; i < b.size; ++i) e.push_back(last.error(b.offset + i) / b.unit_si);
      fine[std::string(b.id) + "_error_" + b.unit] = e;
    }
    // The augmented filter's blocks (fine_augmented.hpp): errors and the filter's sigmas.
    const FilterLayout layout = FilterLayout::of_kinds(r.fine.augmented_kinds);
    for (std::size_t bi = kStateLayout.size(); bi < layout.blocks.size(); ++bi) {
      const StateBlock& b = layout.blocks[bi];
      json e = json::array(), sg = json::array();
      for (int i = 0; i < b.size; ++i) {
        e.push_back(last.aug_error(b.offset - kStates + i) / b.unit_si);
        sg.push_back(last.aug_sigma(b.offset - kStates + i) / b.unit_si);
      }
      fine[std::string(b.id) + "_error_" + b.unit] = e;
      fine[std::string("filter_sigma_") + b.id + "_" + b.unit] = sg;
    }
    j["fine"] = fine;
  }
  return j;
}

namespace {
/// The report unit of augmented state i (0-based after Eq 20's nine).
double aug_unit(const FilterLayout& layout, int i) {
  for (const StateBlock& b : layout.blocks)
    if (kStates + i >= b.offset && kStates + i < b.offset + b.size) return b.unit_si;
  return 1.0;
}
}  // namespace

std::vector<std::string> history_columns() {
  std::vector<std::string> cols = {"phase_id", "t_s"};
  for (const char* a : kAbg) cols.push_back(std::string(a) + "_arcsec");
  for (const StateBlock& b : kStateLayout)
    for (int i = 0; i < b.size; ++i)
      cols.push_back(std::string(b.id) + "_hat_" + kAxisNames[i] + "_" + b.unit);
  for (const char* a : kAbg) cols.push_back(std::string("sigma_") + a + "_arcsec");
  for (const StateBlock& b : kStateLayout)
    if (!b.attitude)
      for (int i = 0; i < b.size; ++i)
        cols.push_back(std::string("sigma_") + b.id + "_" + kAxisNames[i] + "_" + b.unit);
  for (const StateBlock& b : kStateLayout)
    if (!b.attitude)
      for (int i = 0; i < b.size; ++i)
        cols.push_back(std::string(b.id) + "_error_" + kAxisNames[i] + "_" + b.unit);
  cols.push_back("nees");
  return cols;
}

std::vector<std::string> history_columns(const FilterLayout& layout) {
  std::vector<std::string> cols = history_columns();
  for (const char* what : {"_hat_", "sigma_", "_error_"})
    for (std::size_t bi = kStateLayout.size(); bi < layout.blocks.size(); ++bi) {
      const StateBlock& b = layout.blocks[bi];
      for (int i = 0; i < b.size; ++i) {
        const std::string comp = std::string(component_name(b.size, i)) + "_" + b.unit;
        cols.push_back(std::string(what) == "sigma_" ? "sigma_" + std::string(b.id) + "_" + comp
                                                     : b.id + std::string(what) + comp);
      }
    }
  return cols;
}

std::string build_history_csv(const RunResult& r) {
  const FilterLayout layout = FilterLayout::of_kinds(r.fine.augmented_kinds);
  const std::vector<std::string> cols = history_columns(layout);
  std::ostringstream csv;
  csv << std::setprecision(10);
  for (std::size_t i = 0; i < cols.size(); ++i) csv << (i ? "," : "") << cols[i];
  csv << "\n";
  for (std::size_t i = 0; i < r.score.coarse_history_abg.size(); ++i) {
    const Vec3& e = r.score.coarse_history_abg[i];
    csv << kHistoryPhaseCoarse << "," << Cell{r.coarse.history_t_s[i]};
    for (int k = 0; k < 3; ++k) csv << "," << Cell{e(k) / units::arcsec};
    for (std::size_t k = 5; k < cols.size(); ++k) csv << ",nan";
    csv << "\n";
  }
  for (std::size_t e = 0; e < r.score.fine.size(); ++e) {
    const FineEpoch& ep = r.fine.epochs[e];
    const FineEpochScore& s = r.score.fine[e];
    csv << kHistoryPhaseFine << "," << Cell{ep.t_s};
    for (int k = 0; k < 3; ++k) csv << "," << Cell{s.abg(k) / units::arcsec};
    for (const StateBlock& b : kStateLayout)
      for (int i = 0; i < b.size; ++i) csv << "," << Cell{ep.x(b.offset + i) / b.unit_si};
    for (int k = 0; k < 3; ++k) csv << "," << Cell{s.abg_sigma(k) / units::arcsec};
    for (const StateBlock& b : kStateLayout)
      if (!b.attitude)
        for (int i = 0; i < b.size; ++i) csv << "," << Cell{s.sigma(b.offset + i) / b.unit_si};
    for (const StateBlock& b : kStateLayout)
      if (!b.attitude)
        for (int i = 0; i < b.size; ++i) csv << "," << Cell{s.error(b.offset + i) / b.unit_si};
    csv << "," << Cell{s.nees};
    const int m = layout.augmented();
    for (int i = 0; i < m; ++i) csv << "," << Cell{ep.x_aug(i) / aug_unit(layout, i)};
    for (int i = 0; i < m; ++i) csv << "," << Cell{s.aug_sigma(i) / aug_unit(layout, i)};
    for (int i = 0; i < m; ++i) csv << "," << Cell{s.aug_error(i) / aug_unit(layout, i)};
    csv << "\n";
  }
  return csv.str();
}

}  // namespace platalign
