// Unit tests of src/case_reference.hpp: the key table describes every key of the case
// file and nothing else (the defaults, the range table and the parsers are the
// witnesses), docs/case-reference.md and docs/case.schema.json are current, and the
// JSON Schema accepts every case file and rejects what the loader rejects for a key's
// type, range or name.
#define BOOST_TEST_MODULE case_reference
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "case.hpp"
#include "case_ranges.hpp"
#include "case_reference.hpp"
#include "support/temp_dir.hpp"

using namespace platalign;
using nlohmann::json;
namespace fs = std::filesystem;
using T = KeyType;

namespace {

// ---------------------------------------------------------------------------------
// Helpers: the loader's verdict, the table's shape, instances built from the table.
// ---------------------------------------------------------------------------------

json minimal() {
  return json::parse(R"({"name":"x","site":{"latitude_deg":28.2,"longitude_deg":112.9}})");
}

/// The loader's verdict on a document: empty if accepted, else its message.
std::optional<std::string> rejection(const json& doc) {
  try {
    (void)parse_case(doc, "doc.json");
    return std::nullopt;
  } catch (const CaseError& e) {
    return std::string(e.what());
  }
}

std::vector<std::string> tokens(const std::string& p) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < p.size()) {
    const std::size_t next = p.find('/', i + 1);
    out.push_back(p.substr(i + 1, next == std::string::npos ? std::string::npos : next - i - 1));
    i = next == std::string::npos ? p.size() : next;
  }
  return out;
}
std::string parent_of(const std::string& p) { return p.substr(0, p.rfind('/')); }
std::string last_token(const std::string& p) { return p.substr(p.rfind('/') + 1); }

bool is_numeric(const CaseKey& row) {
  return row.type == T::kNumber || row.type == T::kInteger || row.type == T::kVector ||
         row.type == T::kNumberOrVector || row.type == T::kTuning || row.type == T::kTuningVector;
}

bool is_from_sensors(const json& v) { return v.is_string() && v == "from_sensors"; }

bool contains(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

/// Is `v` a value of the row's type (the table's claim about the key)?
bool type_accepts(const CaseKey& row, const json& v) {
  auto numbers = [](const json& a, std::size_t n) {
    if (!a.is_array() || a.size() != n) return false;
    for (const json& e : a)
      if (!e.is_number()) return false;
    return true;
  };
  if (row.nullable && v.is_null()) return true;
  switch (row.type) {
    case T::kNumber:
      return v.is_number();
    case T::kInteger:
      return v.is_number_integer();
    case T::kSeed:
      return v.is_number_unsigned() || (v.is_number_integer() && v.get<long long>() >= 0);
    case T::kBoolean:
      return v.is_boolean();
    case T::kString:
      return v.is_string() && (row.pattern.empty() ||
                               std::regex_search(v.get<std::string>(), std::regex(row.pattern)));
    case T::kChoice:
      return v.is_string() && contains(row.choices, v.get<std::string>());
    case T::kVector:
    case T::kNumberOrVector:
      return v.is_number() || numbers(v, static_cast<std::size_t>(row.size));
    case T::kTuning:
      return v.is_number() || is_from_sensors(v);
    case T::kTuningVector:
      return v.is_number() || numbers(v, static_cast<std::size_t>(row.size)) || is_from_sensors(v);
    case T::kAxis:
      return (v.is_string() && (v == "x" || v == "y" || v == "z")) || numbers(v, 3);
    case T::kObject:
      return v.is_object() || (row.whole_from_sensors && is_from_sensors(v));
    case T::kList:
      return v.is_array() && v.size() >= static_cast<std::size_t>(row.size);
    case T::kAny:
      return true;
  }
  return false;
}

/// Every object and leaf of a document with its pointer; a list of objects is walked
/// into, a list of numbers is a leaf (a vector).
void walk(const json& j, const std::string& at, std::vector<std::pair<std::string, json>>& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string p = json_child(at, it.key());
      out.emplace_back(p, it.value());
      walk(it.value(), p, out);
    }
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i)
      if (j[i].is_object()) {
        const std::string p = json_child(at, i);
        out.emplace_back(p, j[i]);
        walk(j[i], p, out);
      }
  }
}

std::vector<std::pair<std::string, json>> defaults_walk() {
  std::vector<std::pair<std::string, json>> out;
  walk(case_defaults(), "", out);
  return out;
}

bool is_replaced(const std::string& pattern) {
  for (const std::string& k : case_replaced_whole_keys())
    if (key_pattern_matches(pattern, k)) return true;
  return false;
}

/// A concrete pointer for a pattern: a list index `*` is 0, a schedule phase `*` the
/// last phase of the defaults (fine).
std::string concrete(const std::string& pattern) {
  std::string out;
  for (const std::string& t : tokens(pattern)) {
    if (t != "*") {
      out += "/" + t;
      continue;
    }
    const CaseKey* parent = find_case_key(out);
    BOOST_REQUIRE_MESSAGE(parent, "no row for " << out);
    if (parent->type == T::kList) {
      out += "/0";
    } else {
      const json& obj = case_defaults().at(json::json_pointer(out));
      out += "/" + std::prev(obj.end()).key();
    }
  }
  return out;
}

/// The first preset a row belongs to ("static" for one that belongs to all).
std::string preset_of(const CaseKey& row) {
  const auto p = case_key_presets(row);
  return p.empty() ? "static" : p.front();
}

/// A valid value for `row` from the table: a key outside the replaced containers takes
/// its value in the defaults with minimal() on top; a key inside takes its example, an
/// object its required keys of `preset`, a list one item.
json build(const CaseKey& row, const std::string& preset) {
  if (case_key_other_form(row)) {
    BOOST_REQUIRE_MESSAGE(!row.example.empty(),
                          row.key << ": an alternative form needs an example");
    return json::parse(row.example);
  }
  if (!case_key_in_replaced(row) && !is_replaced(row.key)) {
    json merged = case_defaults();
    merged.merge_patch(minimal());
    return merged.at(json::json_pointer(concrete(row.key)));
  }
  if (row.type == T::kChoice && last_token(row.key) == "preset") return preset;
  if (!row.example.empty()) return json::parse(row.example);
  if (row.type == T::kObject) {
    json obj = json::object();
    for (const CaseKey* c : case_key_children(row)) {
      const auto ps = case_key_presets(*c);
      if (c->required && (ps.empty() || contains(ps, preset)))
        obj[last_token(c->key)] = build(*c, preset);
    }
    return obj;
  }
  if (row.type == T::kList) {
    const auto items = case_key_children(row);
    BOOST_REQUIRE_MESSAGE(items.size() == 1, row.key << ": a list needs an item row");
    return json::array({build(*items[0], preset)});
  }
  if (row.nullable) return nullptr;
  BOOST_FAIL(row.key << " is outside the defaults and has no example");
  return nullptr;
}

/// Sibling values an optional key needs to make a valid instance: a segment's axis
/// makes its rate one number (the rate along the axis).
const std::map<std::string, json> kCompanions = {
    {"/schedule/*/segments/*/axis", {{"rate_deg_per_s", 6.0}}}};

struct Sample {
  json doc;         ///< a valid case document holding the key
  std::string ptr;  ///< the key's concrete pointer in it
};

/// A valid case document in which the key of `row` is set (to build(row)).
Sample sample(const CaseKey& row, const std::string& preset) {
  Sample s{minimal(), concrete(row.key)};
  std::string prefix;
  for (const std::string& t : tokens(row.key)) {
    prefix += "/" + t;
    if (!is_replaced(prefix)) continue;
    const CaseKey* container = find_case_key(prefix);
    BOOST_REQUIRE(container);
    s.doc[json::json_pointer(concrete(prefix))] = build(*container, preset);
    break;
  }
  s.doc[json::json_pointer(s.ptr)] = build(row, preset);
  // A key of an alternative form comes with the other keys of its form.
  if (const CaseKey* owner = case_key_form_owner(row))
    for (const std::string& k : owner->forms.at(static_cast<std::size_t>(case_key_form(row))))
      if (k != last_token(row.key))
        s.doc[json::json_pointer(parent_of(s.ptr))][k] =
            build(*find_case_key(owner->key + "/" + k), preset);
  if (const auto it = kCompanions.find(row.key); it != kCompanions.end())
    for (auto c = it->second.begin(); c != it->second.end(); ++c)
      s.doc[json::json_pointer(parent_of(s.ptr))][c.key()] = c.value();
  return s;
}

// ---------------------------------------------------------------------------------
// A validator for the subset of JSON Schema 2020-12 that case_json_schema() writes. It
// refuses a keyword it does not check, so the generator cannot emit one unchecked.
// ---------------------------------------------------------------------------------

bool has_type(const std::string& t, const json& v) {
  if (t == "number") return v.is_number();
  if (t == "integer")
    return v.is_number_integer() || (v.is_number_float() && std::isfinite(v.get<double>()) &&
                                     std::trunc(v.get<double>()) == v.get<double>());
  if (t == "string") return v.is_string();
  if (t == "boolean") return v.is_boolean();
  if (t == "object") return v.is_object();
  if (t == "array") return v.is_array();
  if (t == "null") return v.is_null();
  throw std::logic_error("schema type " + t + " unknown to the test's validator");
}

void validate(const json& s, const json& v, const std::string& at,
              std::vector<std::string>& errors) {
  static const std::set<std::string> kKnown = {
      "$schema",  "title",    "description", "default",          "type",    "enum",
      "const",    "minimum",  "maximum",     "exclusiveMinimum", "pattern", "items",
      "minItems", "maxItems", "properties",  "required",         "oneOf",   "additionalProperties",
      "anyOf",    "not"};
  for (auto it = s.begin(); it != s.end(); ++it)
    if (!kKnown.count(it.key()))
      throw std::logic_error("keyword " + it.key() + " unknown to the test's validator");
  auto fail = [&](const std::string& what) {
    errors.push_back((at.empty() ? "/" : at) + ": " + what);
  };
  if (s.contains("type")) {
    const json& t = s.at("type");
    bool ok = false;
    if (t.is_string()) ok = has_type(t, v);
    for (const json& x : t.is_array() ? t : json::array()) ok = ok || has_type(x, v);
    if (!ok) return fail("not of type " + t.dump());
  }
  if (s.contains("enum") &&
      std::find(s.at("enum").begin(), s.at("enum").end(), v) == s.at("enum").end())
    fail("not one of " + s.at("enum").dump());
  if (s.contains("const") && s.at("const") != v) fail("not " + s.at("const").dump());
  if (v.is_number()) {
    const double x = v.get<double>();
    if (s.contains("minimum") && x < s.at("minimum").get<double>()) fail("below minimum");
    if (s.contains("exclusiveMinimum") && x <= s.at("exclusiveMinimum").get<double>())
      fail("not above exclusiveMinimum");
    if (s.contains("maximum") && x > s.at("maximum").get<double>()) fail("above maximum");
  }
  if (v.is_string() && s.contains("pattern") &&
      !std::regex_search(v.get<std::string>(), std::regex(s.at("pattern").get<std::string>())))
    fail("does not match " + s.at("pattern").dump());
  if (v.is_array()) {
    if (s.contains("minItems") && v.size() < s.at("minItems").get<std::size_t>())
      fail("too few items");
    if (s.contains("maxItems") && v.size() > s.at("maxItems").get<std::size_t>())
      fail("too many items");
    if (s.contains("items"))
      for (std::size_t i = 0; i < v.size(); ++i)
        validate(s.at("items"), v[i], json_child(at, i), errors);
  }
  if (v.is_object()) {
    const json props = s.value("properties", json::object());
    if (s.contains("additionalProperties") && s.at("additionalProperties") != false)
      throw std::logic_error("the test's validator knows additionalProperties: false only");
    for (auto it = v.begin(); it != v.end(); ++it) {
      if (props.contains(it.key()))
        validate(props.at(it.key()), it.value(), json_child(at, it.key()), errors);
      else if (s.contains("additionalProperties"))
        fail("unknown key " + it.key());
    }
    for (const json& r : s.value("required", json::array()))
      if (!v.contains(r.get<std::string>())) fail("missing " + r.get<std::string>());
  }
  if (s.contains("oneOf")) {
    int matched = 0;
    for (const json& branch : s.at("oneOf")) {
      std::vector<std::string> e;
      validate(branch, v, at, e);
      matched += e.empty() ? 1 : 0;
    }
    if (matched != 1) fail("matches " + std::to_string(matched) + " branches of oneOf");
  }
  if (s.contains("anyOf")) {
    bool any = false;
    for (const json& branch : s.at("anyOf")) {
      std::vector<std::string> e;
      validate(branch, v, at, e);
      any = any || e.empty();
    }
    if (!any) fail("matches no branch of anyOf");
  }
  if (s.contains("not")) {
    std::vector<std::string> e;
    validate(s.at("not"), v, at, e);
    if (e.empty()) fail("matches a schema it must not");
  }
}

/// The schema's errors for a document (empty: valid).
std::vector<std::string> schema_errors(const json& doc) {
  static const json schema = case_json_schema();
  std::vector<std::string> e;
  validate(schema, doc, "", e);
  return e;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + "; ";
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------
// Coverage: the table against the defaults, the ranges and itself.
// ---------------------------------------------------------------------------------

// Every object and leaf of the defaults has a row, and the default is of the row's type.
BOOST_AUTO_TEST_CASE(every_key_of_the_defaults_has_a_row_of_its_type) {
  const auto all = defaults_walk();
  BOOST_TEST(all.size() >= 100u);
  for (const auto& [ptr, value] : all) {
    const CaseKey* row = find_case_key(ptr);
    BOOST_TEST_REQUIRE(row != nullptr,
                       ptr << " of the defaults has no row in src/case_reference.cpp");
    BOOST_TEST((type_accepts(*row, value) || (row->required && value.is_null())),
               ptr << ": default " << value.dump() << " is not a " << case_key_type_text(*row));
  }
}

// A row is a key of the defaults unless it belongs to a schedule preset or a list item,
// where the parsers are the witness (below); such a row has a valid example.
BOOST_AUTO_TEST_CASE(every_row_is_a_key_of_the_defaults_or_of_a_preset_or_list_item) {
  const auto all = defaults_walk();
  for (const CaseKey& row : case_keys()) {
    const bool outside =
        !case_key_presets(row).empty() || !case_key_list(row).empty() || case_key_other_form(row);
    const bool found = std::any_of(all.begin(), all.end(), [&](const auto& kv) {
      return key_pattern_matches(row.key, kv.first);
    });
    if (!outside) BOOST_TEST(found, row.key << " is not a key of the defaults (kDefaultsText)");
    if (case_key_other_form(row)) {
      BOOST_TEST(case_key_form(row) >= 0, row.key);
      BOOST_TEST(!row.example.empty(), row.key << " (an alternative form) needs an example");
      if (!row.example.empty())
        BOOST_TEST(type_accepts(row, json::parse(row.example)), row.key << ": " << row.example);
    }
    if (case_key_in_replaced(row) && row.type != T::kObject &&
        !(row.type == T::kList && case_key_children(row).at(0)->type == T::kObject) &&
        !(row.type == T::kChoice && last_token(row.key) == "preset")) {
      BOOST_TEST(!row.example.empty(), row.key << " needs an example");
      if (!row.example.empty())
        BOOST_TEST(
            type_accepts(row, json::parse(row.example)),
            row.key << ": example " << row.example << " is not a " << case_key_type_text(row));
    }
  }
}

// The rows form a tree of well-formed entries.
BOOST_AUTO_TEST_CASE(rows_are_well_formed) {
  std::set<std::string> keys;
  const CaseKey* preset = find_case_key("/schedule/*/preset");
  BOOST_TEST_REQUIRE(preset != nullptr);
  for (const CaseKey& row : case_keys()) {
    BOOST_TEST(keys.insert(row.key).second, row.key << " has two rows");
    BOOST_TEST((!row.meaning.empty() && row.meaning.back() == '.'),
               row.key << ": a meaning is a sentence");
    if (tokens(row.key).size() > 1) {
      const CaseKey* parent = find_case_key(parent_of(row.key));
      BOOST_TEST_REQUIRE(parent != nullptr, row.key << " has no parent row");
      BOOST_TEST((parent->type == T::kObject || parent->type == T::kList), row.key);
      BOOST_TEST((last_token(row.key) == "*") == (parent->type == T::kList), row.key);
    }
    if (row.type == T::kList) BOOST_TEST(case_key_children(row).size() == 1u, row.key);
    if (row.type == T::kChoice) BOOST_TEST(!row.choices.empty(), row.key);
    if (row.type == T::kVector || row.type == T::kNumberOrVector || row.type == T::kTuningVector)
      BOOST_TEST(row.size > 1, row.key);
    if (row.whole_from_sensors) BOOST_TEST((row.type == T::kObject), row.key);
    if (!row.forms.empty()) {
      BOOST_TEST((row.type == T::kObject), row.key);
      BOOST_TEST(row.forms.size() >= 2u, row.key << ": forms are alternatives");
      std::set<std::string> seen;
      for (const auto& form : row.forms) {
        BOOST_TEST(!form.empty(), row.key);
        for (const std::string& k : form) {
          BOOST_TEST(seen.insert(k).second, row.key << ": " << k << " in two forms");
          BOOST_TEST(find_case_key(row.key + "/" + k) != nullptr,
                     row.key << ": form key " << k << " has no row");
        }
      }
    }
    for (const std::string& p : row.presets)
      BOOST_TEST(contains(preset->choices, p), row.key << ": unknown preset " << p);
    if (!row.implicit_default.empty()) {
      BOOST_TEST(!row.required, row.key);
      BOOST_TEST(type_accepts(row, json::parse(row.implicit_default)), row.key);
    }
    if (!row.pattern.empty()) BOOST_TEST((row.type == T::kString), row.key);
  }
}

// Every range row is a numeric key's, and every numeric key has a range or says why not;
// the unit is the range row's and is the suffix of the key's name.
BOOST_AUTO_TEST_CASE(ranges_and_units_belong_to_numeric_keys) {
  for (const FieldRange& f : case_ranges()) {
    const CaseKey* row = find_case_key(f.field);
    BOOST_TEST_REQUIRE(row != nullptr, "range row " << f.field << " has no key row");
    BOOST_TEST(row->key == f.field, f.field << " matches " << row->key << ", not a row of its own");
    BOOST_TEST(is_numeric(*row), f.field << " has a range but is a " << case_key_type_text(*row));
    BOOST_TEST((row->type == T::kInteger) == f.integer, f.field << ": integer in one table only");
  }
  // A unit is the last part of the key's name (of its term's name for mean and sigma).
  const std::map<std::string, std::string> kSuffix = {{"deg", "_deg"},
                                                      {"m", "_m"},
                                                      {"m/s^2", "_mps2"},
                                                      {"s", "_s"},
                                                      {"ug", "_ug"},
                                                      {"ppm", "_ppm"},
                                                      {"arcsec", "_arcsec"},
                                                      {"rad", "_rad"},
                                                      {"deg/s", "_deg_per_s"},
                                                      {"deg/h", "_deg_per_h"},
                                                      {"deg/h/g", "_deg_per_h_per_g"},
                                                      {"deg/h/g^2", "_deg_per_h_per_g2"},
                                                      {"(deg/h)^2/s", "_deg2_per_h2_per_s"},
                                                      {"ug^2/s", "_ug2_per_s"},
                                                      {"Hz", "_hz"},
                                                      {"ug/sqrt(Hz)", "_ug_per_sqrt_hz"},
                                                      {"deg/sqrt(h)", "_deg_per_sqrt_h"}};
  const std::set<std::string> kDimensionless = {"1", "steps", "runs", "fraction of runs"};
  for (const CaseKey& row : case_keys()) {
    const FieldRange* f = case_key_range(row);
    if (is_numeric(row))
      BOOST_TEST(((f != nullptr) != !row.unranged.empty()),
                 row.key << ": a numeric key has a range row (src/case_ranges.cpp) or, "
                            "exclusively, a reason in .unranged");
    else
      BOOST_TEST(row.unranged.empty(), row.key);
    if (f) BOOST_TEST(row.unit.empty(), row.key << ": the unit is the range row's");
    const std::string unit = case_key_unit(row);
    if (unit.empty() || kDimensionless.count(unit)) continue;
    const auto it = kSuffix.find(unit);
    BOOST_TEST_REQUIRE((it != kSuffix.end()),
                       row.key << ": unit " << unit << " has no key suffix in this test");
    std::string name = last_token(row.key);
    if (name == "mean" || name == "sigma" || name == "three_sigma")
      name = last_token(parent_of(row.key));
    BOOST_TEST((name.size() > it->second.size() &&
                name.compare(name.size() - it->second.size(), std::string::npos, it->second) == 0),
               row.key << ": a key in " << unit << " ends in " << it->second);
  }
}

// ---------------------------------------------------------------------------------
// The parsers as witnesses: required keys, presets, list items, choices, defaults.
// ---------------------------------------------------------------------------------

// A top-level required key has no default, and a case without it names it.
BOOST_AUTO_TEST_CASE(required_keys_are_required) {
  int checked = 0;
  for (const auto& [ptr, value] : defaults_walk()) {
    const CaseKey* row = find_case_key(ptr);
    if (value.is_null()) BOOST_TEST((row->required || row->nullable), ptr);
  }
  for (const CaseKey& row : case_keys()) {
    if (!row.required || case_key_in_replaced(row)) continue;
    BOOST_TEST(case_defaults().at(json::json_pointer(row.key)).is_null(), row.key);
    json doc = minimal();
    doc.at(json::json_pointer(parent_of(row.key))).erase(last_token(row.key));
    const auto why = rejection(doc);
    BOOST_TEST((why && why->find(row.key + ": missing required field") != std::string::npos),
               row.key << ": " << why.value_or("accepted"));
    ++checked;
  }
  BOOST_TEST(checked == 3);  // name, latitude, longitude
}

namespace {

/// The keys of a closed object (a schedule phase in a preset, a list item): the
/// instance of its required keys is accepted; without any one of them it is rejected
/// naming it; each documented optional key is known to the parser; a key of another
/// preset and an undocumented key are unknown keys.
void check_closed_object(const CaseKey& obj, const std::string& preset) {
  const Sample base = sample(obj, preset);
  const auto why = rejection(base.doc);
  BOOST_TEST(!why,
             obj.key << " (" << preset << ") " << base.doc.dump() << ": " << why.value_or(""));
  for (const CaseKey* c : case_key_children(obj)) {
    const std::string name = last_token(c->key);
    const auto ps = case_key_presets(*c);
    const std::string at = base.ptr + "/" + name;
    json doc = base.doc;
    if (!ps.empty() && !contains(ps, preset)) {
      doc[json::json_pointer(at)] = build(*c, ps.front());
      const auto w = rejection(doc);
      BOOST_TEST((w && w->find(at + ": unknown key") != std::string::npos),
                 at << " of preset " << ps.front() << " in preset " << preset << ": "
                    << w.value_or("accepted"));
    } else if (c->required) {
      doc[json::json_pointer(base.ptr)].erase(name);
      const auto w = rejection(doc);
      BOOST_TEST((w && w->find(at) != std::string::npos),
                 "without " << at << ": " << w.value_or("accepted"));
    } else {
      doc = sample(*c, preset).doc;
      const auto w = rejection(doc);
      BOOST_TEST(!w, "with " << at << ": " << w.value_or(""));
    }
  }
  // Any other name of the table, and one of none, is an unknown key here.
  std::set<std::string> documented;
  for (const CaseKey* c : case_key_children(obj)) {
    const auto ps = case_key_presets(*c);
    if (ps.empty() || contains(ps, preset)) documented.insert(last_token(c->key));
  }
  std::set<std::string> others = {"no_such_key"};
  for (const CaseKey& row : case_keys())
    if (!documented.count(last_token(row.key)) && last_token(row.key) != "*")
      others.insert(last_token(row.key));
  for (const std::string& name : others) {
    json doc = base.doc;
    doc[json::json_pointer(base.ptr)][name] = 1;
    const auto w = rejection(doc);
    BOOST_TEST((w && w->find(base.ptr + "/" + name + ": unknown key") != std::string::npos),
               base.ptr << " (" << preset << ") with " << name << ": " << w.value_or("accepted"));
  }
}

}  // namespace

// Each schedule preset accepts exactly the keys the table gives it, in both phases.
BOOST_AUTO_TEST_CASE(schedule_presets_accept_exactly_their_documented_keys) {
  const CaseKey* preset = find_case_key("/schedule/*/preset");
  BOOST_TEST_REQUIRE(preset != nullptr);
  BOOST_TEST(preset->choices.size() == 4u);
  for (const char* phase : {"/schedule/coarse", "/schedule/fine"})
    for (const std::string& p : preset->choices) check_closed_object(*find_case_key(phase), p);
  // A preset the table does not list is refused.
  json doc = minimal();
  doc["schedule"]["fine"] = {{"preset", "no_such_preset"}};
  const auto w = rejection(doc);
  BOOST_TEST((w && w->find("/schedule/fine/preset: unknown value") != std::string::npos));
}

// Each list item (a claim, a ledger entry, a segment) accepts exactly its documented keys.
BOOST_AUTO_TEST_CASE(list_items_accept_exactly_their_documented_keys) {
  int items = 0;
  for (const CaseKey& row : case_keys())
    if (last_token(row.key) == "*" && row.type == T::kObject) {
      check_closed_object(row, preset_of(row));
      ++items;
    }
  BOOST_TEST(items == 3);
}

// Every documented choice is accepted, and a value outside them is refused at the key.
BOOST_AUTO_TEST_CASE(choices_are_what_the_parser_accepts) {
  for (const CaseKey& row : case_keys()) {
    if (row.type != T::kChoice) continue;
    for (const std::string& c : row.choices) {
      Sample s = sample(row, last_token(row.key) == "preset" ? c : preset_of(row));
      s.doc[json::json_pointer(s.ptr)] = c;
      const auto w = rejection(s.doc);
      // Accepted, or refused for another key (a coarse claim at 480 s).
      BOOST_TEST((!w || w->find(s.ptr + ":") == std::string::npos),
                 s.ptr << " = " << c << ": " << w.value_or(""));
    }
    Sample s = sample(row, preset_of(row));
    s.doc[json::json_pointer(s.ptr)] = "no_such_choice";
    const auto w = rejection(s.doc);
    BOOST_TEST((w && w->find(s.ptr + ":") != std::string::npos),
               s.ptr << ": " << w.value_or("accepted"));
  }
}

// The value an optional key outside the defaults takes when absent is what the parser
// assumes. A new row with an implicit default needs its check here.
BOOST_AUTO_TEST_CASE(implicit_defaults_are_what_the_parser_assumes) {
  for (const CaseKey& row : case_keys()) {
    if (row.implicit_default.empty()) continue;
    const json absent_value = json::parse(row.implicit_default);
    Sample s = sample(row, preset_of(row));
    json without = s.doc;
    without[json::json_pointer(parent_of(s.ptr))].erase(last_token(s.ptr));
    const Case c = parse_case(without, "doc.json");
    if (row.key == "/schedule/*/repeat") {
      BOOST_TEST(c.fine_schedule.repeat == absent_value.get<bool>());
      BOOST_TEST(parse_case(s.doc, "doc.json").fine_schedule.repeat ==
                 s.doc.at(json::json_pointer(s.ptr)).get<bool>());
    } else if (row.key == "/claims/*/source") {
      BOOST_TEST(c.claims.at(0).source == absent_value.get<std::string>());
      BOOST_TEST(parse_case(s.doc, "doc.json").claims.at(0).source ==
                 s.doc.at(json::json_pointer(s.ptr)).get<std::string>());
    } else {
      BOOST_ERROR(row.key << ": implicit default without a check in this test");
    }
  }
}

// ---------------------------------------------------------------------------------
// The generated files.
// ---------------------------------------------------------------------------------

namespace {

/// docs/<name> equals `expected`; with PLATALIGN_WRITE_DOCS set, it is written first.
void expect_current(const std::string& name, const std::string& expected) {
  const fs::path doc = fs::path(PLATALIGN_SOURCE_DIR) / "docs" / name;
  if (std::getenv("PLATALIGN_WRITE_DOCS")) std::ofstream(doc, std::ios::binary) << expected;
  BOOST_TEST_REQUIRE(
      fs::exists(doc),
      doc << " is missing: run PLATALIGN_WRITE_DOCS=1 build/tests/test_case_reference");
  BOOST_TEST(test::slurp(doc) == expected,
             doc << " is not current: run PLATALIGN_WRITE_DOCS=1 build/tests/test_case_reference");
}

}  // namespace

BOOST_AUTO_TEST_CASE(reference_and_schema_files_are_current) {
  const std::string md = case_reference_markdown();
  expect_current("case-reference.md", md);
  expect_current("case.schema.json", case_json_schema_text());
  // Every key is in the page with its range, and every range reason.
  for (const CaseKey& row : case_keys()) {
    BOOST_TEST(md.find("| `" + row.key + "` | " + case_key_type_text(row)) != std::string::npos,
               row.key);
    if (const FieldRange* f = case_key_range(row))
      BOOST_TEST(
          md.find(std::string("| `") + f->field + "` | " + f->interval()) != std::string::npos,
          f->field);
  }
}

BOOST_AUTO_TEST_CASE(the_test_validator_checks_the_keywords_it_meets) {
  std::vector<std::string> e;
  validate({{"type", "integer"}, {"minimum", 1}}, 1.5, "", e);
  BOOST_TEST(e.size() == 1u);
  e.clear();
  validate({{"type", "integer"}, {"minimum", 1}}, 2.0, "", e);  // 2.0 is an integer here
  BOOST_TEST(e.empty());
  validate({{"oneOf", {{{"type", "number"}}, {{"type", "integer"}}}}}, 2, "", e);  // both match
  BOOST_TEST(e.size() == 1u);
  e.clear();
  const json one_of_keys = {{"anyOf", {{{"required", {"a"}}}, {{"required", {"b"}}}}}};
  validate(one_of_keys, {{"b", 1}}, "", e);
  BOOST_TEST(e.empty());
  validate(one_of_keys, {{"c", 1}}, "", e);  // neither
  BOOST_TEST(e.size() == 1u);
  e.clear();
  validate({{"not", one_of_keys}}, {{"c", 1}}, "", e);
  BOOST_TEST(e.empty());
  validate({{"not", one_of_keys}}, {{"a", 1}}, "", e);  // has a, which it must not
  BOOST_TEST(e.size() == 1u);
  e.clear();
  BOOST_CHECK_THROW(validate({{"format", "uri"}}, "x", "", e), std::logic_error);
  BOOST_CHECK_THROW(validate({{"type", "vector"}}, 1, "", e), std::logic_error);
}

// The schema accepts every case of the project (which the loader accepts too).
BOOST_AUTO_TEST_CASE(every_case_file_is_valid_against_the_schema) {
  int files = 0;
  for (const char* dir : {"cases", "tests/cases"})
    for (const auto& entry : fs::directory_iterator(fs::path(PLATALIGN_SOURCE_DIR) / dir)) {
      if (entry.path().extension() != ".json") continue;
      const json doc = json::parse(test::slurp(entry.path()));
      BOOST_TEST(schema_errors(doc).empty(), entry.path() << ": " << joined(schema_errors(doc)));
      BOOST_TEST(!rejection(doc), entry.path());
      ++files;
    }
  BOOST_TEST(files >= 6);
}

// For every key: the schema accepts what the loader accepts at its bounds, and both
// reject a wrong type, a value out of range and an unknown key next to it.
BOOST_AUTO_TEST_CASE(schema_and_loader_agree_on_every_key) {
  int mutants = 0;
  for (const CaseKey& row : case_keys()) {
    const Sample s = sample(row, preset_of(row));
    BOOST_TEST(!rejection(s.doc), s.ptr << ": the sample " << s.doc.dump()
                                        << " is refused: " << rejection(s.doc).value_or(""));
    BOOST_TEST(schema_errors(s.doc).empty(), s.ptr << ": " << joined(schema_errors(s.doc)));
    auto with = [&](const json& v) {
      json d = s.doc;
      d[json::json_pointer(s.ptr)] = v;
      return d;
    };
    auto both_reject = [&](const json& d, const std::string& what) {
      const auto w = rejection(d);
      BOOST_TEST((w && w->find("doc.json") != std::string::npos),
                 s.ptr << " " << what << ": loader " << w.value_or("accepts"));
      BOOST_TEST(!schema_errors(d).empty(), s.ptr << " " << what << ": schema accepts");
      ++mutants;
    };
    // A wrong type.
    std::vector<json> wrong;
    switch (row.type) {
      case T::kNumber:
      case T::kVector:
      case T::kNumberOrVector:
        wrong = {"x", true, "from_sensors"};  // from_sensors is a tuning value only
        break;
      case T::kTuning:
      case T::kTuningVector:
        wrong = {"x", true, "from_sensor"};  // a string, but not "from_sensors"
        break;
      case T::kInteger:
      case T::kSeed:
        wrong = {"x", 1.5};
        break;
      case T::kBoolean:
        wrong = {"yes", 1};
        break;
      case T::kString:
      case T::kChoice:
        wrong = {1, false};
        break;
      case T::kAxis:
        wrong = {true, json::array({1, 0})};
        break;
      case T::kObject:
        wrong = {1, "x"};
        if (!row.whole_from_sensors) wrong.push_back("from_sensors");
        break;
      case T::kList:
        wrong = {1, "x"};
        break;
      case T::kAny:
        break;
    }
    if (!row.nullable && row.type != T::kAny) wrong.push_back(nullptr);
    for (const json& v : wrong) both_reject(with(v), "= " + v.dump());
    if (row.type == T::kList && row.size > 0) both_reject(with(json::array()), "= []");
    if (row.type == T::kVector || row.type == T::kNumberOrVector || row.type == T::kTuningVector)
      both_reject(with(json(std::vector<double>(static_cast<std::size_t>(row.size) + 1, 0.0))),
                  "with one component too many");
    if (row.type == T::kSeed) both_reject(with(-1), "= -1");
    // Out of its range, and at its bounds.
    if (const FieldRange* f = case_key_range(row)) {
      auto value = [&](double x, bool vector_form) {
        const json n = row.type == T::kInteger ? json(static_cast<long long>(x)) : json(x);
        return vector_form && row.size > 0 ? json(std::vector<json>(row.size, n)) : n;
      };
      const double above = f->hi + std::max(1.0, std::abs(f->hi));
      const double below = f->lo_open ? f->lo : f->lo - std::max(1.0, std::abs(f->lo));
      for (const double x : {above, below}) both_reject(with(value(x, true)), "out of range");
      std::vector<double> bounds = {f->hi};
      if (!f->lo_open) bounds.push_back(f->lo);
      for (const double x : bounds)
        for (const bool vector_form : {false, row.size > 0}) {
          const json d = with(value(x, vector_form));
          if (!rejection(d))
            BOOST_TEST(schema_errors(d).empty(),
                       s.ptr << " at its bound " << x << ": " << joined(schema_errors(d)));
        }
    }
    // An unknown key beside the documented ones.
    if (row.type == T::kObject) {
      json d = s.doc;
      d[json::json_pointer(s.ptr)]["no_such_key"] = 1;
      both_reject(d, "with an unknown key");
      BOOST_TEST(rejection(d).value_or("").find(s.ptr + "/no_such_key: unknown key") !=
                 std::string::npos);
    }
  }
  BOOST_TEST_MESSAGE(mutants << " mutants rejected by both the loader and the schema");
  BOOST_TEST(mutants >= 300);
}

// ---------------------------------------------------------------------------------
// Alternative forms and from_sensors.
// ---------------------------------------------------------------------------------

// The table declares exactly the loader's alternative forms (case_alternative_forms()),
// and the defaults give exactly one whole form of each object.
BOOST_AUTO_TEST_CASE(forms_are_the_loaders_and_the_defaults_give_one_of_each) {
  std::map<std::string, std::vector<std::vector<std::string>>> table, loader;
  for (const CaseKey& row : case_keys())
    if (!row.forms.empty()) table[row.key] = row.forms;
  for (const CaseAlternativeForms& a : case_alternative_forms()) loader[a.path] = a.forms;
  BOOST_TEST(table.size() == 11u);  // 9 error terms, 2 noises
  BOOST_TEST((table == loader), "the table's forms differ from case_alternative_forms()");
  for (const auto& [path, forms] : table) {
    const json& obj = case_defaults().at(json::json_pointer(path));
    int whole = 0;
    for (const auto& form : forms) {
      int given = 0;
      for (const std::string& k : form) given += obj.contains(k) ? 1 : 0;
      BOOST_TEST((given == 0 || given == static_cast<int>(form.size())), path);
      whole += given > 0 ? 1 : 0;
    }
    BOOST_TEST(whole == 1, path << ": the defaults give " << whole << " forms");
  }
}

// Each form is accepted by the loader and the schema (and is what the merged case then
// holds); a key of a form without the rest of its form, and keys of two forms together,
// are rejected by both; an object that gives no form key keeps the current one.
BOOST_AUTO_TEST_CASE(each_form_is_accepted_and_mixing_forms_is_rejected) {
  int checked = 0;
  for (const CaseKey& owner : case_keys()) {
    if (owner.forms.empty()) continue;
    auto value_of = [&](const std::string& k) {
      return build(*find_case_key(owner.key + "/" + k), "static");
    };
    auto doc_with = [&](const json& obj) {
      json d = minimal();
      d[json::json_pointer(owner.key)] = obj;
      return d;
    };
    auto both_reject = [&](const json& d, const std::string& what, const std::string& names) {
      const auto w = rejection(d);
      BOOST_TEST((w && w->find(names) != std::string::npos),
                 owner.key << " " << what << ": loader " << w.value_or("accepts"));
      BOOST_TEST(!schema_errors(d).empty(), owner.key << " " << what << ": schema accepts");
    };
    // No form key: the defaults' form stays.
    {
      const json d = doc_with({{"enabled", true}});
      BOOST_TEST(!rejection(d), owner.key << ": " << rejection(d).value_or(""));
      BOOST_TEST(schema_errors(d).empty(), owner.key << ": " << joined(schema_errors(d)));
    }
    for (std::size_t f = 0; f < owner.forms.size(); ++f) {
      json obj = {{"enabled", true}};
      for (const std::string& k : owner.forms[f]) obj[k] = value_of(k);
      const json d = doc_with(obj);
      BOOST_TEST(!rejection(d), owner.key << " form " << f << ": " << rejection(d).value_or(""));
      BOOST_TEST(schema_errors(d).empty(),
                 owner.key << " form " << f << ": " << joined(schema_errors(d)));
      if (!rejection(d)) {
        const json echo = parse_case(d, "doc.json").echo.at(json::json_pointer(owner.key));
        for (std::size_t g = 0; g < owner.forms.size(); ++g)
          for (const std::string& k : owner.forms[g])
            BOOST_TEST(echo.contains(k) == (g == f), owner.key << " form " << f << ": " << k);
      }
      ++checked;
      // Part of a form: the rest is missing, named by the loader.
      if (owner.forms[f].size() > 1)
        for (const std::string& given : owner.forms[f]) {
          json part = {{given, value_of(given)}};
          for (const std::string& k : owner.forms[f])
            if (k != given)
              both_reject(doc_with(part), "with " + given + " alone", owner.key + "/" + k + ":");
        }
      // Two forms together.
      for (std::size_t g = 0; g < owner.forms.size(); ++g) {
        if (g == f) continue;
        json mixed = obj;
        mixed[owner.forms[g].front()] = value_of(owner.forms[g].front());
        both_reject(doc_with(mixed), "with keys of two forms", "give exactly one of");
      }
    }
  }
  BOOST_TEST(checked == 22);
}

// Every tuning value and every tuning object takes "from_sensors", which the loader
// resolves from the sensors (TuningEntry::from_sensors); a number is taken as given.
BOOST_AUTO_TEST_CASE(from_sensors_is_accepted_where_the_table_says) {
  int leaves = 0, objects = 0;
  for (const CaseKey& row : case_keys()) {
    if (row.type == T::kTuning || row.type == T::kTuningVector) {
      BOOST_TEST(is_from_sensors(case_key_default(row)), row.key << ": the default");
      json d = minimal();
      d[json::json_pointer(row.key)] = "from_sensors";
      BOOST_TEST(!rejection(d), row.key);
      BOOST_TEST(schema_errors(d).empty(), row.key << ": " << joined(schema_errors(d)));
      d[json::json_pointer(row.key)] = 0.5;
      const Case c = parse_case(d, "doc.json");
      int found = 0;
      for (const TuningEntry& e : c.tuning)
        if (e.key.rfind(row.key, 0) == 0) {
          BOOST_TEST(!e.from_sensors, e.key);
          BOOST_TEST(e.used == 0.5, e.key);
          ++found;
        }
      BOOST_TEST(found == (row.type == T::kTuningVector ? row.size : 1), row.key);
      ++leaves;
    }
    if (row.whole_from_sensors) {
      json d = minimal();
      d[json::json_pointer(parent_of(row.key))][last_token(row.key)] = "from_sensors";
      BOOST_TEST(!rejection(d), row.key);
      BOOST_TEST(schema_errors(d).empty(), row.key << ": " << joined(schema_errors(d)));
      // Every member of the object, given first as a number, is from_sensors again.
      json numbers = minimal();
      for (const CaseKey* c : case_key_children(row)) numbers[json::json_pointer(c->key)] = 1.0;
      for (const TuningEntry& e : parse_case(numbers, "doc.json").tuning)
        if (e.key.rfind(row.key + "/", 0) == 0) BOOST_TEST(!e.from_sensors, e.key);
      json again = numbers;
      again[json::json_pointer(parent_of(row.key))][last_token(row.key)] = "from_sensors";
      int members = 0;
      for (const TuningEntry& e : parse_case(again, "doc.json").tuning)
        if (e.key.rfind(row.key + "/", 0) == 0) {
          BOOST_TEST(e.from_sensors, e.key);
          ++members;
        }
      BOOST_TEST(members >= 1, row.key);
      ++objects;
    }
  }
  BOOST_TEST(leaves == 8);
  BOOST_TEST(objects == 3);
}
