#include "report/cells.hpp"

#include "io/format.hpp"

namespace platalign::report {

using nlohmann::json;

Span text_span(const std::string& t) { return Span{t}; }

Span num_span(const JsonReader& d, const std::string& ptr, int sig, int report) {
  Span s;
  s.text = format_number(d.number_or_nan(ptr), sig);
  s.key = ptr;
  s.report = report;
  return s;
}

/// An integer (seed, counts): printed exactly.
Span int_span(const JsonReader& d, const std::string& ptr, int report) {
  const json& v = d.at(ptr);
  Span s;
  s.key = ptr;
  s.report = report;
  if (v.is_number_integer())
    s.text = v.dump();
  else if (v.is_number())
    s.text = format_number(v.get<double>(), 12);
  else if (v.is_null())
    s.text = "n/a";
  else
    d.fail(ptr, std::string("expected an integer, got ") + v.type_name());
  return s;
}

Span str_span(const JsonReader& d, const std::string& ptr, int report) {
  Span s;
  s.text = d.text(ptr);
  s.key = ptr;
  s.report = report;
  return s;
}

Cell cell(std::vector<Span> spans, const std::string& cls) {
  return Cell{std::move(spans), cls, ""};
}
Cell cell(const std::string& t) { return Cell{{text_span(t)}, "", ""}; }

/// "3σ [lo, hi]" of a Summary at `summary` (a JSON pointer).
Cell three_sigma_cell(const JsonReader& d, const std::string& summary, int report) {
  return cell({num_span(d, summary + "/three_sigma", 4, report), text_span(" ["),
               num_span(d, summary + "/three_sigma_ci95/0", 4, report), text_span(", "),
               num_span(d, summary + "/three_sigma_ci95/1", 4, report), text_span("]")});
}

VerdictStyle verdict_style(const std::string& v) {
  if (v == "pass") return {"\u2714", "\u2705"};
  if (v == "fail") return {"\u2718", "\u274C"};
  return {"?", "\u26A0\uFE0F"};
}

Cell verdict_cell(const JsonReader& d, const std::string& vptr, int report) {
  const std::string verdict = d.text(vptr + "/verdict");
  if (verdict != "pass" && verdict != "fail" && verdict != "indeterminate")
    d.fail(vptr + "/verdict", "is \"" + verdict + "\", expected pass, fail or indeterminate");
  const VerdictStyle st = verdict_style(verdict);
  Span sym{st.symbol};
  sym.md_text = st.md_symbol;
  sym.hidden = true;
  sym.cls = "sym";
  Cell c =
      cell({sym, text_span(" "), str_span(d, vptr + "/verdict", report)}, "verdict v-" + verdict);
  c.claim = d.text(vptr + "/id");
  return c;
}

Span time_to_bound_span(const JsonReader& d, const std::string& vptr, int report) {
  const std::string ptr = vptr + "/time_to_bound_s";
  Span s = d.at(ptr).is_null() ? Span{"never", ptr} : num_span(d, ptr, 4, report);
  s.report = report;
  return s;
}

std::string verdict_of(const JsonReader& d, const std::string& id) {
  for (std::size_t k = 0; k < d.size("/verdicts"); ++k)
    if (d.text(json_child("/verdicts", k) + "/id") == id) return json_child("/verdicts", k);
  return "";
}

std::string json_line(const json& j) {
  if (j.is_object()) {
    std::string out = "{";
    for (auto it = j.begin(); it != j.end(); ++it)
      out += (it == j.begin() ? "" : ", ") + json(it.key()).dump() + ": " + json_line(it.value());
    return out + "}";
  }
  if (j.is_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < j.size(); ++i) out += (i ? ", " : "") + json_line(j[i]);
    return out + "]";
  }
  return j.dump();
}

}  // namespace platalign::report
