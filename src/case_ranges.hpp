#pragma once
/// \file case_ranges.hpp
/// The plausible range of every physical field of a case file, in the file's units, with
/// the reason a navigation engineer would give for it. One table: the loader (case.cpp)
/// checks every number against its row, and the case reference (case_reference.hpp:
/// `platalign schema`, docs/case-reference.md, docs/case.schema.json) prints it; every row
/// belongs to a key of that reference (tests/test_case_reference.cpp). A value outside its
/// row is bad input (exit 2) before any work starts.
#include <span>
#include <string>
#include <string_view>

namespace platalign {

class JsonReader;

struct FieldRange {
  /// JSON pointer of the field; `*` stands for any phase or list index. For a vector
  /// field (mean, sigma, ...) the range applies to each component.
  const char* field;
  double lo;
  double hi;
  bool lo_open;        ///< lo itself is excluded (the field must be > lo)
  bool integer;        ///< an integer field
  const char* unit;    ///< as in the key name ("1" for dimensionless counts)
  const char* reason;  ///< why these bounds (one line)
  const char* rule;    ///< further rules the loader checks ("" if none)

  bool contains(double v) const { return (lo_open ? v > lo : v >= lo) && v <= hi; }
  std::string interval() const;  ///< "[-1000, 1000]" or "(0, 10]"
};

/// Every row, in file order of the fields.
std::span<const FieldRange> case_ranges();

/// The row of `field` (a pattern of case_ranges()); std::logic_error if there is none,
/// so a field the loader checks cannot lack a row.
const FieldRange& case_range(std::string_view field);

/// The number at `path` of the merged case (required, finite), checked against the row
/// of `field` (default: `path` itself). Fails naming `path`: "must be in (0, 1000]
/// deg/s, got 1e+06 (reason)".
double ranged_number(const JsonReader& r, const std::string& path, std::string_view field = {});
/// The same for an integer field.
long long ranged_integer(const JsonReader& r, const std::string& path, std::string_view field = {});
/// Check a value already read (from `path`) against the row of `field`; returns it.
double check_range(const JsonReader& r, const std::string& path, double v, std::string_view field);

}  // namespace platalign
