// The comparison page: several reports in one table and one envelope plot.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "io/format.hpp"
#include "report/cells.hpp"
#include "report/figures.hpp"
#include "report/layout.hpp"
#include "report/pages.hpp"

namespace platalign::report {

namespace {

/// Every leaf of a case echo by its JSON pointer below /case/echo: objects are descended
/// into, and so are lists of objects (the claims, the augmented blocks); a list of numbers
/// or strings (a vector, a schedule's axes) is one value.
void flatten(const nlohmann::json& j, const std::string& ptr,
             std::map<std::string, const nlohmann::json*>& out) {
  const bool list_of_records =
      j.is_array() && std::any_of(j.begin(), j.end(), [](const nlohmann::json& e) {
        return e.is_object() || e.is_array();
      });
  if (list_of_records) {
    for (std::size_t i = 0; i < j.size(); ++i) flatten(j[i], ptr + "/" + std::to_string(i), out);
    return;
  }
  if (j.is_object() && !j.empty()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      std::string key = it.key();  // RFC 6901: ~ and / escaped
      std::string esc;
      for (char ch : key) esc += ch == '~' ? "~0" : ch == '/' ? "~1" : std::string(1, ch);
      flatten(it.value(), ptr + "/" + esc, out);
    }
    return;
  }
  out[ptr] = &j;
}

/// One value of the echo as printed: a string alone without its quotes, null as n/a,
/// anything else as one line of JSON.
std::string echo_value(const nlohmann::json& j) {
  if (j.is_string()) return j.get<std::string>();
  if (j.is_null()) return "n/a";
  return json_line(j);
}

/// The inputs that differ between the cases: every key of the merged cases (/case/echo)
/// whose value is not the same in all of them, with each case's value.
void varied_keys_section(Page& page, const std::vector<JsonReader>& docs,
                         const std::vector<std::string>& labels) {
  page.heading("varied", "What differs between the cases");
  std::vector<std::map<std::string, const nlohmann::json*>> leaves(docs.size());
  std::set<std::string> keys;
  for (std::size_t i = 0; i < docs.size(); ++i) {
    if (docs[i].has("/case/echo")) flatten(docs[i].at("/case/echo"), "", leaves[i]);
    for (const auto& [k, v] : leaves[i]) keys.insert(k);
  }
  std::vector<std::string> varied;
  for (const std::string& k : keys) {
    // The name is in the table of cases; the description and the assumptions ledger are
    // prose about the inputs, not inputs.
    if (k == "/name" || k == "/description" || k.starts_with("/assumptions/")) continue;
    bool same = true;
    for (std::size_t i = 1; i < docs.size() && same; ++i) {
      const auto a = leaves[0].find(k), b = leaves[i].find(k);
      same = (a == leaves[0].end()) == (b == leaves[i].end()) &&
             (a == leaves[0].end() || *a->second == *b->second);
    }
    if (!same) varied.push_back(k);
  }
  std::size_t without_echo = 0;
  for (const JsonReader& d : docs) without_echo += d.has("/case/echo") ? 0 : 1;
  if (without_echo > 0) {
    page.para(std::to_string(without_echo) +
                  " of the reports carry no case echo (/case/echo): their inputs cannot be "
                  "compared key by key, and their column reads absent.",
              "note");
  }
  if (varied.empty()) {
    page.para(docs.size() < 2 ? "One case: nothing to compare."
                              : "The cases' inputs are the same: their merged case files (seed "
                                "and runs included) agree key by key.",
              "note");
    return;
  }
  page.para(std::to_string(varied.size()) + " of the " + std::to_string(keys.size()) +
                " input keys of the merged cases (file + defaults, in the files' units) differ:",
            "note");
  constexpr std::size_t kMaxRows = 80;
  Table t;
  t.head = {"key (/case/echo)"};
  for (const std::string& l : labels) t.head.push_back(l);
  for (std::size_t r = 0; r < std::min(varied.size(), kMaxRows); ++r) {
    const std::string& k = varied[r];
    std::vector<Cell> row{cell(k)};
    for (std::size_t i = 0; i < docs.size(); ++i) {
      const auto it = leaves[i].find(k);
      if (it == leaves[i].end()) {
        row.push_back(cell({text_span("absent")}, "v-absent"));
        continue;
      }
      const std::string text = echo_value(*it->second);
      constexpr std::size_t kMaxChars = 160;
      if (text.size() > kMaxChars) {  // a long list: its size, the whole on the case's page
        row.push_back(cell({text_span(
            it->second->is_array() ? std::to_string(it->second->size()) + " entries (the case echo "
                                                                          "on its page)"
                                   : std::to_string(text.size()) + " characters (the case echo "
                                                                   "on its page)")}));
        continue;
      }
      Span v{text, "/case/echo" + k};
      v.report = static_cast<int>(i);
      row.push_back(cell({v}));
    }
    t.rows.push_back(std::move(row));
  }
  page.table(std::move(t));
  if (varied.size() > kMaxRows)
    page.para("\u2026 and " + std::to_string(varied.size() - kMaxRows) +
                  " more (each case's echo is on its own page).",
              "note");
}

/// Each claim's time to bound per case: the first epoch after which its 3σ stays below
/// the bound, or never.
void time_to_bound_table(Page& page, const std::vector<JsonReader>& docs,
                         const std::vector<std::string>& labels,
                         const std::vector<std::string>& claim_ids) {
  if (claim_ids.empty()) return;
  page.para(
      "Time to bound (s): the first epoch after which the claim's 3\u03C3 stays below its "
      "bound, and the time it is required by; coloured by the claim's verdict.",
      "note");
  Table t;
  t.head = {"case"};
  for (const auto& id : claim_ids) t.head.push_back(id + ": time to bound (s)");
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const JsonReader& d = docs[i];
    const int r = static_cast<int>(i);
    std::vector<Cell> row{cell(labels[i])};
    for (const auto& id : claim_ids) {
      const std::string vptr = verdict_of(d, id);
      if (vptr.empty()) {
        row.push_back(cell({text_span("\u2014")}, "v-absent"));
        continue;
      }
      row.push_back(cell({time_to_bound_span(d, vptr, r), text_span(" (by "),
                          num_span(d, vptr + "/by_time_s", 4, r), text_span(")")},
                         "v-" + d.text(vptr + "/verdict")));
    }
    t.rows.push_back(std::move(row));
  }
  page.table(std::move(t), "time-to-bound");
}

}  // namespace

Page compare_page(const std::vector<JsonReader>& docs, const std::vector<std::string>& labels,
                  ReportOutcome& outcome) {
  Page page;
  page.title = "platalign comparison: " + std::to_string(docs.size()) + " cases";

  page.heading("cases", "Cases");
  Table c;
  c.head = {"#",    "case",        "report", "reference", "runs (succeeded / requested)",
            "seed", "tool version"};
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const JsonReader& d = docs[i];
    const int r = static_cast<int>(i);
    c.rows.push_back({cell(std::to_string(i)), cell({str_span(d, "/case/name", r)}),
                      cell(d.origin()),
                      d.has("/reference") ? cell({str_span(d, "/reference", r)}) : cell("none"),
                      cell({int_span(d, "/runs/succeeded", r), text_span(" / "),
                            int_span(d, "/runs/requested", r)}),
                      cell({int_span(d, "/seed", r)}), cell({str_span(d, "/tool/version", r)})});
  }
  page.table(std::move(c));
  page.para(
      "Each case is judged on its own requirements; none is compared with the paper's Table 2 "
      "here (a case with \"reference\": \"paper\" shows it on its own page).",
      "note");

  varied_keys_section(page, docs, labels);

  page.heading("three-sigma", "3\u03C3 at the end of each phase");
  Table s;
  s.head = {"case"};
  for (const char* phase : {"coarse", "fine"})
    for (const Angle& a : kAngles)
      s.head.push_back(std::string(phase) + " " + a.symbol + " 3\u03C3 (\u2033)");
  for (std::size_t i = 0; i < docs.size(); ++i) {
    std::vector<Cell> row{cell(labels[i])};
    for (const char* phase : {"coarse", "fine"})
      for (const Angle& a : kAngles)
        row.push_back(cell({num_span(
            docs[i], std::string("/phases/") + phase + "/" + a.key + "_arcsec/three_sigma", 4,
            static_cast<int>(i))}));
    s.rows.push_back(std::move(row));
  }
  page.table(std::move(s));

  page.heading("verdicts", "Verdicts");
  std::vector<std::string> claim_ids;
  for (const JsonReader& d : docs)
    for (std::size_t k = 0; k < d.size("/verdicts"); ++k) {
      const std::string id = d.text(json_child("/verdicts", k) + "/id");
      if (std::find(claim_ids.begin(), claim_ids.end(), id) == claim_ids.end())
        claim_ids.push_back(id);
    }
  Table v;
  v.head = {"case"};
  for (const auto& id : claim_ids) v.head.push_back(id + " (3\u03C3 / bound, \u2033)");
  if (claim_ids.empty()) v.head.push_back("verdicts");
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const JsonReader& d = docs[i];
    const int r = static_cast<int>(i);
    std::vector<Cell> row{cell(labels[i])};
    if (d.size("/verdicts") == 0) {
      row.push_back(cell({text_span("no requirements given")}, "v-absent"));
      for (std::size_t k = 1; k < claim_ids.size(); ++k)
        row.push_back(cell({text_span("\u2014")}, "v-absent"));
      v.rows.push_back(std::move(row));
      continue;
    }
    for (const auto& id : claim_ids) {
      const std::string vptr = verdict_of(d, id);
      if (vptr.empty()) {
        row.push_back(cell({text_span("\u2014")}, "v-absent"));
        continue;
      }
      Cell vc = verdict_cell(d, vptr, r);
      vc.spans.push_back(text_span(" "));
      vc.spans.push_back(num_span(d, vptr + "/three_sigma_arcsec", 4, r));
      vc.spans.push_back(text_span(" / "));
      vc.spans.push_back(num_span(d, vptr + "/bound_arcsec", 4, r));
      const std::string verdict = d.text(vptr + "/verdict");
      ++outcome.claims;
      if (verdict == "fail") ++outcome.failed;
      if (verdict == "indeterminate") ++outcome.indeterminate;
      row.push_back(std::move(vc));
    }
    v.rows.push_back(std::move(row));
  }
  page.table(std::move(v));
  time_to_bound_table(page, docs, labels, claim_ids);

  page.heading("envelopes", "Fine 3\u03C3 envelopes");
  page.figures({{"compare_fine_envelopes",
                 "Fine azimuth \u03B2 3\u03C3 (solid) and level max(\u03B1, \u03B3) 3\u03C3 "
                 "(dashed) vs time, one colour "
                 "per case; claim bounds in grey"}});
  return page;
}

plots::Plot compare_plot(const std::vector<JsonReader>& docs,
                         const std::vector<std::string>& labels) {
  static constexpr const char* palette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                            "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  plots::Plot p;
  p.name = "compare_fine_envelopes";
  p.title = "Fine alignment: Monte Carlo 3\u03C3 vs time (solid \u03B2 azimuth, dashed level)";
  p.x_label = kTimeLabel;
  p.y_label = "3\u03C3 (arcsec)";
  p.log_y = true;
  p.width_px = 980;
  p.height_px = 480;
  p.key_position = "outside right top";
  std::set<std::pair<std::string, double>> bounds;
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const JsonReader& d = docs[i];
    const std::string color = palette[i % std::size(palette)];
    auto [t, beta] = xy(d, "/envelopes/fine/t_s", "/envelopes/fine/beta_arcsec/three_sigma");
    const auto alpha =
        xy(d, "/envelopes/fine/t_s", "/envelopes/fine/alpha_arcsec/three_sigma").second;
    const auto gamma =
        xy(d, "/envelopes/fine/t_s", "/envelopes/fine/gamma_arcsec/three_sigma").second;
    std::vector<double> level(t.size());
    for (std::size_t k = 0; k < t.size(); ++k)
      level[k] =
          std::isfinite(alpha[k]) && std::isfinite(gamma[k]) ? std::max(alpha[k], gamma[k]) : NAN;
    p.series.push_back(line(labels[i] + ": \u03B2", t, beta, color));
    p.series.push_back(line(labels[i] + ": level", t, level, color, plots::Style::kDashed));
    for (std::size_t k = 0; k < d.size("/verdicts"); ++k) {
      const std::string v = json_child("/verdicts", k);
      if (d.text(v + "/phase") == "fine")
        bounds.insert({d.text(v + "/quantity"), d.number_or_nan(v + "/bound_arcsec")});
    }
  }
  for (const auto& [quantity, bound] : bounds) {
    plots::HLine h;
    h.y = bound;
    h.title = quantity + " bound " + format_number(bound) + "\u2033";
    h.color = kFloorColor;
    h.style = quantity == "azimuth" ? plots::Style::kLine : plots::Style::kDashed;
    p.hlines.push_back(h);
  }
  return p;
}

}  // namespace platalign::report
