#include "report/layout.hpp"

#include <cctype>

namespace platalign::report {

namespace {

std::string checked_id(const JsonReader& d, const std::string& ptr) {
  const std::string id = d.text(ptr);
  bool ok = !id.empty();
  for (char ch : id) ok = ok && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_');
  if (!ok) d.fail(ptr, "\"" + id + "\" is not a name of [A-Za-z0-9_]");
  return id;
}

}  // namespace

std::vector<StateBlock> default_state_layout() {
  const std::vector<std::string> xyz = {"x", "y", "z"};
  return {{"phi", "attitude error", "\u03C6", "arcsec", "\u2033", xyz, true},
          {"drift", "gyro drift", "D_F", "deg_per_h", "deg/h", xyz, false},
          {"bias", "accelerometer bias", "K_a0", "ug", "\u00B5g", xyz, false}};
}

std::vector<StateBlock> state_layout(const JsonReader& d) {
  if (!d.has("/state_layout")) return default_state_layout();
  std::vector<StateBlock> out;
  for (std::size_t i = 0; i < d.size("/state_layout"); ++i) {
    const std::string p = json_child("/state_layout", i);
    StateBlock b;
    b.id = checked_id(d, p + "/id");
    b.title = d.text(p + "/title");
    b.symbol = d.text(p + "/symbol");
    b.unit = checked_id(d, p + "/unit");
    b.unit_label = d.text(p + "/unit_label");
    b.attitude = d.boolean(p + "/attitude");
    for (std::size_t k = 0; k < d.size(p + "/components"); ++k)
      b.components.push_back(checked_id(d, json_child(p + "/components", k)));
    if (d.has(p + "/size") && d.integer(p + "/size") != static_cast<long long>(b.components.size()))
      d.fail(p + "/size", "is " + std::to_string(d.integer(p + "/size")) +
                              ", but /components has " + std::to_string(b.components.size()) +
                              " entries");
    out.push_back(std::move(b));
  }
  return out;
}

std::vector<StateBlock> estimated_blocks(const std::vector<StateBlock>& layout) {
  std::vector<StateBlock> out;
  for (const StateBlock& b : layout)
    if (!b.attitude) out.push_back(b);
  return out;
}

std::vector<CoarseSolverRef> coarse_solvers(const JsonReader& d) {
  if (!d.has("/coarse_solvers"))
    return {{"paper", "paper Eq 14\u201315", true},
            {"triad", "TRIAD", true},
            {"optimal", "optimal fit", false}};
  std::vector<CoarseSolverRef> out;
  for (std::size_t i = 0; i < d.size("/coarse_solvers"); ++i) {
    const std::string p = json_child("/coarse_solvers", i);
    out.push_back({checked_id(d, p + "/id"), d.text(p + "/title"),
                   d.has(p + "/two_epoch") && d.boolean(p + "/two_epoch")});
  }
  return out;
}

}  // namespace platalign::report
