#include "study.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "case.hpp"
#include "case_reference.hpp"
#include "io/format.hpp"

namespace platalign {

using nlohmann::json;
namespace fs = std::filesystem;

const char* to_string(AxisSpacing s) {
  switch (s) {
    case AxisSpacing::kLinear:
      return "linear";
    case AxisSpacing::kLog:
      return "log";
    case AxisSpacing::kList:
      break;
  }
  return "list";
}

std::vector<double> linear_values(double from, double to, int count) {
  std::vector<double> v;
  if (count < 1) return v;
  if (count == 1) return {from};
  for (int i = 0; i < count; ++i)
    v.push_back(i == count - 1 ? to : from + (to - from) * i / (count - 1));
  return v;
}

std::vector<double> log_values(double from, double to, int count) {
  std::vector<double> v;
  if (count < 1) return v;
  if (count == 1) return {from};
  for (int i = 0; i < count; ++i)
    v.push_back(i == 0 ? from
                : i == count - 1
                    ? to
                    : from * std::pow(to / from, static_cast<double>(i) / (count - 1)));
  return v;
}

void merge_overrides(json& target, const json& patch) {
  if (!patch.is_object() || !target.is_object()) {
    target = patch;
    return;
  }
  for (auto it = patch.begin(); it != patch.end(); ++it)
    merge_overrides(target[it.key()], it.value());
}

namespace {

bool is_safe_component(const std::string& name) {
  if (name.empty() || name.size() > 100 || name == "." || name == ".." || name[0] == '-')
    return false;
  return std::all_of(name.begin(), name.end(), [](char ch) {
    return (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') ||
           ch == '.' || ch == '_' || ch == '-';
  });
}

void check_keys(const JsonReader& r, const std::string& ptr,
                const std::vector<std::string>& allowed) {
  const json& o = r.at(ptr);
  if (!o.is_object()) r.fail(ptr, std::string("expected an object, got ") + o.type_name());
  for (auto it = o.begin(); it != o.end(); ++it)
    if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      r.fail(json_child(ptr, it.key()), "unknown key (expected one of: " + list + ")");
    }
}

/// Keys an axis may not sweep: the document's identity and the Monte Carlo's random
/// numbers (every point runs the study's runs with the study's one seed).
bool forbidden_axis_key(const std::string& key) {
  for (const char* k : {"/schema", "/name", "/monte_carlo/seed", "/monte_carlo/runs"})
    if (key == k || key.rfind(std::string(k) + "/", 0) == 0) return true;
  return key.empty() || key == "/" || key == "/monte_carlo";
}

/// A case key: a row of the key reference, or a component (index) of a vector key.
bool is_case_key(const std::string& key) {
  if (find_case_key(key)) return true;
  const std::size_t slash = key.rfind('/');
  if (slash == std::string::npos || slash == 0) return false;
  const std::string last = key.substr(slash + 1);
  if (last.empty() ||
      !std::all_of(last.begin(), last.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return false;
  const CaseKey* parent = find_case_key(key.substr(0, slash));
  if (!parent) return false;
  const bool vector = parent->type == KeyType::kVector ||
                      parent->type == KeyType::kNumberOrVector ||
                      parent->type == KeyType::kTuningVector || parent->type == KeyType::kAxis;
  return vector &&
         (parent->size == 0 || std::stoul(last) < static_cast<unsigned long>(parent->size));
}

bool overlaps(const std::string& a, const std::string& b) {
  return a == b || a.rfind(b + "/", 0) == 0 || b.rfind(a + "/", 0) == 0;
}

std::string value_text(const json& v) {
  if (v.is_number()) return format_number(v.get<double>(), 6);
  if (v.is_string()) return v.get<std::string>();
  std::string t = v.dump();
  return t.size() > 60 ? t.substr(0, 57) + "..." : t;
}

StudyAxis parse_axis(const JsonReader& r, std::size_t i) {
  const std::string p = json_child("/axes", i);
  check_keys(r, p, {"key", "values", "range", "label", "unit", "value_labels"});
  StudyAxis a;
  a.pointer = p;
  a.key = r.text(p + "/key");
  if (a.key.empty() || a.key[0] != '/')
    r.fail(p + "/key",
           "\"" + a.key + "\" is not a JSON pointer into the case (e.g. /site/latitude_deg)");
  try {
    (void)json::json_pointer(a.key);
  } catch (const json::exception& e) {
    r.fail(p + "/key", "\"" + a.key + "\" is not a valid JSON pointer: " + e.what());
  }
  if (forbidden_axis_key(a.key))
    r.fail(p + "/key",
           "\"" + a.key +
               "\" cannot be an axis (a study sets /monte_carlo/runs and /seed for every "
               "point with its own runs and seed; /name and /schema are the case's identity)");
  if (!is_case_key(a.key))
    r.fail(p + "/key", "\"" + a.key + "\" is not a case key (platalign schema lists them)");
  const bool has_values = r.has(p + "/values"), has_range = r.has(p + "/range");
  if (has_values && has_range) r.fail(p, "give either values or range, not both");
  if (has_values) {
    const json& v = r.at(p + "/values");
    if (!v.is_array())
      r.fail(p + "/values", std::string("expected an array, got ") + v.type_name());
    if (v.empty()) r.fail(p + "/values", "an axis needs at least one value");
    for (const json& x : v) a.values.push_back(x);
    a.spacing = AxisSpacing::kList;
  } else if (has_range) {
    const std::string q = p + "/range";
    check_keys(r, q, {"from", "to", "count", "spacing"});
    const double from = r.finite_number(q + "/from");
    const double to = r.finite_number(q + "/to");
    const long long count = r.integer(q + "/count");
    if (count < 1 || count > static_cast<long long>(kMaxStudyPoints))
      r.fail(q + "/count", "must be in [1, " + std::to_string(kMaxStudyPoints) + "], got " +
                               std::to_string(count));
    const std::string spacing =
        r.has(q + "/spacing") ? r.choice(q + "/spacing", {"linear", "log"}) : "linear";
    std::vector<double> xs;
    if (spacing == "log") {
      if (!(from > 0.0))
        r.fail(q + "/from", "a log range needs positive ends, got " + format_number(from, 6));
      if (!(to > 0.0))
        r.fail(q + "/to", "a log range needs positive ends, got " + format_number(to, 6));
      a.spacing = AxisSpacing::kLog;
      xs = log_values(from, to, static_cast<int>(count));
    } else {
      a.spacing = AxisSpacing::kLinear;
      xs = linear_values(from, to, static_cast<int>(count));
    }
    for (double x : xs) a.values.push_back(x);
  } else {
    r.fail(p + "/values", "missing (an axis has values or a range)");
  }
  a.numeric =
      std::all_of(a.values.begin(), a.values.end(), [](const json& v) { return v.is_number(); });
  a.label = r.has(p + "/label") ? r.text(p + "/label") : a.key;
  a.unit = r.has(p + "/unit") ? r.text(p + "/unit") : "";
  if (r.has(p + "/value_labels")) {
    const std::string q = p + "/value_labels";
    if (r.size(q) != a.values.size())
      r.fail(q, std::to_string(r.size(q)) + " labels for " + std::to_string(a.values.size()) +
                    " values");
    for (std::size_t k = 0; k < a.values.size(); ++k)
      a.value_labels.push_back(r.text(json_child(q, k)));
  } else {
    for (const json& v : a.values) a.value_labels.push_back(value_text(v));
  }
  return a;
}

}  // namespace

Study parse_study(const JsonReader& r, const fs::path& file) {
  Study s;
  s.file = file.string();
  s.echo = r.doc();
  check_keys(r, "",
             {"schema", "name", "description", "base_case", "overrides", "axes", "combine", "runs",
              "seed"});
  if (r.text("/schema") != kStudySchema)
    r.fail("/schema",
           "unsupported schema \"" + r.text("/schema") + "\" (expected " + kStudySchema + ")");
  s.name = r.text("/name");
  if (!is_safe_component(s.name))
    r.fail("/name",
           "must be one safe path component (it names the output folder): 1 to 100 characters of "
           "A-Z a-z 0-9 . _ -, not starting with '-', not \".\" or \"..\"");
  s.description = r.has("/description") ? r.text("/description") : "";
  s.base_case = r.text("/base_case");
  s.base_case_path = fs::path(s.base_case).is_absolute() ? fs::path(s.base_case)
                                                         : file.parent_path() / s.base_case;
  JsonReader base(json(), "");
  std::error_code dir_error;
  if (fs::is_directory(s.base_case_path, dir_error))
    r.fail("/base_case", s.base_case_path.string() +
                             ": a folder, not a case file (base_case names one case file)");
  try {
    base = load_json_file(s.base_case_path, "base case file");
  } catch (const InputError& e) {
    r.fail("/base_case", e.what());
  }
  s.base_doc = base.doc();
  if (r.has("/overrides")) {
    if (!r.at("/overrides").is_object())
      r.fail("/overrides",
             std::string("expected an object, got ") + r.at("/overrides").type_name());
    s.overrides = r.at("/overrides");
    merge_overrides(s.base_doc, s.overrides);
  }
  Case base_case;
  try {
    base_case = parse_case(s.base_doc, s.base_case_path.string());
  } catch (const InputError& e) {
    r.fail(s.overrides.empty() ? "/base_case" : "/overrides",
           std::string("the base case") + (s.overrides.empty() ? "" : " with the overrides") +
               " is not a valid case: " + e.what());
  }
  s.base_case_name = base_case.name;
  s.base_echo = base_case.echo;
  s.combine = r.has("/combine") ? r.choice("/combine", {"grid", "zip"}) : "grid";
  if (r.has("/runs")) {
    const long long runs = r.integer("/runs");
    if (runs < kMinMonteCarloRuns || runs > kMaxMonteCarloRuns)
      r.fail("/runs", "must be in [" + std::to_string(kMinMonteCarloRuns) + ", " +
                          std::to_string(kMaxMonteCarloRuns) + "], got " + std::to_string(runs));
    s.runs = static_cast<int>(runs);
  } else {
    s.runs = base_case.monte_carlo.runs;
  }
  s.seed = r.has("/seed") ? r.uint64("/seed") : base_case.monte_carlo.seed;
  const json& axes = r.at("/axes");
  if (!axes.is_array()) r.fail("/axes", std::string("expected an array, got ") + axes.type_name());
  if (axes.empty()) r.fail("/axes", "a study needs at least one axis");
  std::size_t points = 1;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    StudyAxis a = parse_axis(r, i);
    for (const StudyAxis& b : s.axes)
      if (overlaps(a.key, b.key))
        r.fail(a.pointer + "/key",
               "\"" + a.key + "\" overlaps the axis " + b.pointer + " (\"" + b.key + "\")");
    if (s.combine == "zip" && !s.axes.empty() && a.values.size() != s.axes[0].values.size())
      r.fail(a.pointer + (r.has(a.pointer + "/range") ? "/range/count" : "/values"),
             "combine \"zip\" needs axes of equal length: " + std::to_string(a.values.size()) +
                 " values here, " + std::to_string(s.axes[0].values.size()) + " in /axes/0");
    points = s.combine == "zip" ? a.values.size() : points * a.values.size();
    if (points > kMaxStudyPoints)
      r.fail("/axes", "more than " + std::to_string(kMaxStudyPoints) + " points");
    s.axes.push_back(std::move(a));
  }
  return s;
}

Study load_study(const fs::path& file) {
  return parse_study(load_json_file(file, "study file"), file);
}

std::vector<StudyPoint> study_points(const Study& s) {
  std::vector<std::vector<std::size_t>> tuples;
  if (s.combine == "zip") {
    for (std::size_t k = 0; k < s.axes.front().values.size(); ++k)
      tuples.push_back(std::vector<std::size_t>(s.axes.size(), k));
  } else {
    std::vector<std::size_t> t(s.axes.size(), 0);
    for (bool done = false; !done;) {
      tuples.push_back(t);
      done = true;
      for (std::size_t a = s.axes.size(); a-- > 0;) {  // the last axis fastest
        if (++t[a] < s.axes[a].values.size()) {
          done = false;
          break;
        }
        t[a] = 0;
      }
    }
  }
  std::vector<StudyPoint> points;
  for (std::size_t i = 0; i < tuples.size(); ++i) {
    StudyPoint p;
    p.index = static_cast<int>(i);
    p.value_index = tuples[i];
    p.case_doc = s.base_doc;
    std::string where;
    for (std::size_t a = 0; a < s.axes.size(); ++a) {
      const StudyAxis& ax = s.axes[a];
      // A key inside a container the loader replaces as a whole (a schedule phase, the
      // claims) starts from the default container when the base case gives none.
      try {
        for (const std::string& whole : case_replaced_whole_keys())
          if (ax.key.rfind(whole + "/", 0) == 0 && !p.case_doc.contains(json::json_pointer(whole)))
            p.case_doc[json::json_pointer(whole)] = case_defaults().at(json::json_pointer(whole));
        // A component of a vector key: the vector as a whole first (a number given for
        // all components is spread over them).
        const json::json_pointer ptr(ax.key);
        if (!find_case_key(ax.key)) {
          const json::json_pointer parent = ptr.parent_pointer();
          json whole = p.case_doc.contains(parent)    ? p.case_doc.at(parent)
                       : s.base_echo.contains(parent) ? s.base_echo.at(parent)
                                                      : json();
          if (whole.is_number()) {
            const CaseKey* row = find_case_key(parent.to_string());
            whole = json::array();
            for (int k = 0; k < (row && row->size > 0 ? row->size : 3); ++k)
              whole.push_back(p.case_doc.contains(parent) ? p.case_doc.at(parent)
                                                          : s.base_echo.at(parent));
          }
          if (!whole.is_null()) p.case_doc[parent] = whole;
        }
        p.case_doc[ptr] = ax.values[p.value_index[a]];
      } catch (const json::exception& e) {  // e.g. a list index beyond the base case's list
        if (p.error.empty()) p.error = ax.key + ": cannot be set in the base case: " + e.what();
      }
      where += (where.empty() ? "" : ", ") + ax.key + " = " + ax.value_labels[p.value_index[a]];
    }
    p.origin = s.file + " point " + std::to_string(i) + " (" + where + ")";
    points.push_back(std::move(p));
  }
  return points;
}

}  // namespace platalign
