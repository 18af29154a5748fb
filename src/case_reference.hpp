#pragma once
/// \file case_reference.hpp
/// The reference of every case key: one row per key (a JSON pointer pattern) with its
/// type, unit, where it applies and its meaning. It does not repeat what has a home
/// elsewhere: the range (and the unit of a ranged key) is the key's row of kRanges
/// (case_ranges.cpp), the default is case_defaults() (kDefaultsText, case.cpp). From the
/// three come `platalign schema` (case_reference_text()), docs/case-reference.md
/// (case_reference_markdown()) and docs/case.schema.json (case_json_schema());
/// tests/test_case_reference.cpp proves that every key of the defaults, every range row
/// and every key the schedule/claim/ledger parsers accept has a row, and that both files
/// are current.
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace platalign {

struct FieldRange;

/// The JSON form a key takes in a case file.
enum class KeyType {
  kNumber,          ///< a finite number
  kInteger,         ///< an integer
  kSeed,            ///< an integer in [0, 2^64 - 1]
  kBoolean,         ///< true or false
  kString,          ///< free text (`pattern` if it must match one)
  kChoice,          ///< one of `choices`
  kVector,          ///< `size` numbers, or one number for all of them
  kNumberOrVector,  ///< one number or `size` numbers; the meaning says what each form means
  kTuning,          ///< a number, or "from_sensors" (derived from the case's sensors, tuning.hpp)
  kTuningVector,    ///< `size` numbers, one number for all, or "from_sensors"
  kAxis,            ///< "x", "y", "z" or 3 numbers, not all zero (a direction)
  kObject,          ///< an object; its keys are the rows `key + "/" + name` (see `forms`)
  kList,            ///< a list; its items are the row `key + "/*"`
  kAny,             ///< any JSON value
};

/// One case key. Fields in this order (designated initialisers in case_reference.cpp).
struct CaseKey {
  /// JSON pointer pattern. `*` is any list index, or either schedule phase
  /// (`/schedule/*/axis` is /schedule/coarse/axis and /schedule/fine/axis).
  std::string key{};
  KeyType type = KeyType::kObject;
  /// kVector, kNumberOrVector: the number of components; kList: the least number of items.
  int size = 0;
  std::vector<std::string> choices{};  ///< kChoice: the accepted values
  bool nullable = false;               ///< null is a value of its own (the meaning says which)
  /// Must be given: a top-level required key (its default is null), or a required key of
  /// its preset or list item.
  bool required = false;
  /// The schedule presets the key belongs to (empty: all, or not a schedule key). A key
  /// below it (a segment's keys) inherits them.
  std::vector<std::string> presets{};
  std::string unit{};      ///< only for a key without a range row (the range row has the unit)
  std::string unranged{};  ///< a numeric key without a range row: why it needs none
  /// JSON text: the value an optional key that is not in the defaults takes when absent.
  std::string implicit_default{};
  /// JSON text: a valid value for a key that is not in the defaults (a preset's or a list
  /// item's key); the tests build instances from it, the reference prints it.
  std::string example{};
  std::string pattern{};  ///< kString: the ECMAScript regular expression it must match
  std::string meaning{};  ///< one or two sentences, with the paper's equation where one applies
  /// kObject: alternative forms of its keys, each the names of one form's keys; exactly one
  /// form per object (a file that gives a key of one form replaces the current form, all
  /// keys of the chosen form must then be given). A key of a form may be absent from the
  /// defaults; it then has an example. Empty: no forms.
  std::vector<std::vector<std::string>> forms{};
  /// kObject: the string "from_sensors" also stands for the whole object (every member).
  bool whole_from_sensors = false;
};

/// Every row, in file order.
std::span<const CaseKey> case_keys();

/// Does `pattern` (with `*` tokens) match `pointer` (each `*` matches one token, on
/// either side)?
bool key_pattern_matches(std::string_view pattern, std::string_view pointer);

/// The row whose pattern matches `pointer` (a concrete pointer or a pattern); nullptr if
/// there is none.
const CaseKey* find_case_key(std::string_view pointer);

/// The rows directly below `row` (for a list: its item row).
std::vector<const CaseKey*> case_key_children(const CaseKey& row);

/// The object row whose `forms` name this key, nullptr if it belongs to no form.
const CaseKey* case_key_form_owner(const CaseKey& row);
/// The index of the key's form in its owner's `forms`, -1 if it belongs to none.
int case_key_form(const CaseKey& row);
/// A form as printed: "sigma_deg_per_h with bandwidth_hz".
std::string case_key_form_text(const std::vector<std::string>& form);
/// Is the key of a form absent from the defaults (the defaults give another form)?
bool case_key_other_form(const CaseKey& row);

/// The row's range (kRanges), nullptr if it has none.
const FieldRange* case_key_range(const CaseKey& row);

/// The unit: the range row's, else the row's own ("" if none).
std::string case_key_unit(const CaseKey& row);

/// The presets the key belongs to: its own, else its nearest ancestor's.
std::vector<std::string> case_key_presets(const CaseKey& row);

/// The nearest list the key is an item (or inside an item) of, "" if none.
std::string case_key_list(const CaseKey& row);

/// Is the key below a key the case replaces as a whole (a schedule phase, /claims,
/// /assumptions)? Then it has no default of its own: its container's default holds.
bool case_key_in_replaced(const CaseKey& row);

/// The default of a key outside any replaced container (case_defaults() at its pointer);
/// null for a key that has none there.
nlohmann::json case_key_default(const CaseKey& row);

/// The type as printed: "number", "3 numbers, or one number for all", ...
std::string case_key_type_text(const CaseKey& row);
/// The range as printed: "(0, 1000]", "[0, 2^64 - 1]", "" if none.
std::string case_key_range_text(const CaseKey& row);
/// The default as printed: "0.1", "[0, 0, 0]", "required", "absent: true",
/// "absent (alternative form)", "".
std::string case_key_default_text(const CaseKey& row);
/// Where it applies: "preset multi_axis", "each item of /claims", "form three_sigma
/// (instead of sigma)", "" if always.
std::string case_key_applies_text(const CaseKey& row);

/// `platalign schema`: every key with type, unit, range, default and meaning.
std::string case_reference_text();
/// docs/case-reference.md.
std::string case_reference_markdown();
/// docs/case.schema.json: a JSON Schema (draft 2020-12) of a case file for editors.
nlohmann::json case_json_schema();
/// case_json_schema() as written to docs/case.schema.json (2-space indent, final newline).
std::string case_json_schema_text();

}  // namespace platalign
