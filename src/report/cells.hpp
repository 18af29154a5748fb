#pragma once
/// \file cells.hpp
/// Page spans and table cells read from a report: each keeps the JSON pointer it came
/// from (`data-key`) and, in a comparison, the index of its report (`data-report`).
#include <string>
#include <vector>

#include "io/json_reader.hpp"
#include "report/page.hpp"

namespace platalign::report {

Span text_span(const std::string& t);
/// A number at `ptr` (null: n/a), `sig` significant digits.
Span num_span(const JsonReader& d, const std::string& ptr, int sig = 4, int report = -1);
/// An integer (seed, counts): printed exactly.
Span int_span(const JsonReader& d, const std::string& ptr, int report = -1);
Span str_span(const JsonReader& d, const std::string& ptr, int report = -1);

Cell cell(std::vector<Span> spans, const std::string& cls = "");
Cell cell(const std::string& t);
/// "3σ [lo, hi]" of a Summary at `summary` (a JSON pointer).
Cell three_sigma_cell(const JsonReader& d, const std::string& summary, int report = -1);

struct VerdictStyle {
  const char* symbol;
  const char* md_symbol;
};
VerdictStyle verdict_style(const std::string& v);
/// The verdict of the claim at `vptr` (pass, fail, indeterminate), marked with its claim id.
Cell verdict_cell(const JsonReader& d, const std::string& vptr, int report = -1);
/// The time to bound of the verdict at `vptr`: its number, or "never" (null).
Span time_to_bound_span(const JsonReader& d, const std::string& vptr, int report = -1);
/// The pointer of the verdict of claim `id` ("/verdicts/2"), empty if the report has none.
std::string verdict_of(const JsonReader& d, const std::string& id);

/// A JSON value on one line, a space after each ':' and ',' (the case echo, the
/// comparison's varied keys).
std::string json_line(const nlohmann::json& j);

}  // namespace platalign::report
