#include "html_report.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <utility>

#include "plots.hpp"
#include "io/files.hpp"
#include "io/report_schema.hpp"
#include "version.hpp"

namespace platalign {

using nlohmann::json;
namespace fs = std::filesystem;

ReportDoc load_case_report(const fs::path& file) {
  ReportDoc d = load_report_json(file);
  for (const char* key : {"/tool", "/case", "/seed", "/runs", "/failed_runs", "/performance", "/phases/coarse",
                          "/phases/fine", "/coarse_solver_comparison", "/envelopes/coarse", "/envelopes/fine",
                          "/verdicts", "/paper_table2", "/predictions", "/sample_run", "/per_run",
                          "/assumptions"})
    (void)d.at(key);
  (void)d.size("/verdicts");
  return d;
}

fs::path resolve_report_file(const fs::path& report) {
  std::error_code ec;
  if (fs::is_directory(report, ec)) return report / "report.json";
  return report;
}

namespace {

// ---------------------------------------------------------------------------------------
// A small page model rendered twice: XHTML-compatible HTML and GitHub Markdown.

/// A run of text; with `key` it is a number (or string) taken from the report at that
/// JSON pointer (times `scale`), from report number `report` in a comparison.
struct Span {
  Span() = default;
  Span(std::string t, std::string k = "") : text(std::move(t)), key(std::move(k)) {}  // NOLINT: implicit from text
  std::string text;
  std::string key;
  double scale = 1.0;
  int report = -1;
  std::string cls;      ///< HTML class
  std::string md_text;  ///< Markdown replacement when non-empty
  bool hidden = false;  ///< decorative (aria-hidden)
};

struct Cell {
  std::vector<Span> spans;
  std::string cls;
  std::string claim;  ///< data-claim (verdict cells)
};

struct Table {
  std::vector<std::string> head;
  std::vector<std::vector<Cell>> rows;
};

struct FigureRef {
  std::string plot;
  std::string caption;
};

struct Block {
  enum class Kind { kHeading, kPara, kTable, kFigures, kPre } kind = Kind::kPara;
  std::string id;  ///< heading anchor
  std::string text;
  std::vector<Span> spans;
  std::string cls;
  Table table;
  std::vector<FigureRef> figures;
};

struct Page {
  std::string title;
  std::vector<Block> blocks;

  void heading(const std::string& id, const std::string& text) {
    Block b;
    b.kind = Block::Kind::kHeading;
    b.id = id;
    b.text = text;
    blocks.push_back(std::move(b));
  }
  void para(std::vector<Span> spans, const std::string& cls = "") {
    Block b;
    b.kind = Block::Kind::kPara;
    b.spans = std::move(spans);
    b.cls = cls;
    blocks.push_back(std::move(b));
  }
  void para(const std::string& text, const std::string& cls = "") { para(std::vector<Span>{{text}}, cls); }
  void table(Table t, const std::string& cls = "") {
    Block b;
    b.kind = Block::Kind::kTable;
    b.table = std::move(t);
    b.cls = cls;
    blocks.push_back(std::move(b));
  }
  void figures(std::vector<FigureRef> f) {
    Block b;
    b.kind = Block::Kind::kFigures;
    b.figures = std::move(f);
    blocks.push_back(std::move(b));
  }
  void pre(const std::string& text) {
    Block b;
    b.kind = Block::Kind::kPre;
    b.text = text;
    blocks.push_back(std::move(b));
  }
};

std::string html_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char ch : s) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += ch;
    }
  }
  return out;
}

std::string md_escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (ch == '|') out += "\\|";
    else if (ch == '\n') out += ' ';
    else if (ch == '*' || ch == '_' || ch == '`' || ch == '<') out += std::string("\\") + ch;
    else out += ch;
  }
  return out;
}

std::string render_span_html(const Span& s) {
  if (s.key.empty() && s.cls.empty() && !s.hidden) return html_escape(s.text);
  std::ostringstream o;
  o << "<span";
  if (!s.cls.empty()) o << " class=\"" << html_escape(s.cls) << "\"";
  if (s.hidden) o << " aria-hidden=\"true\"";
  if (!s.key.empty()) o << " data-key=\"" << html_escape(s.key) << "\"";
  if (s.scale != 1.0) o << " data-scale=\"" << format_number(s.scale, 17) << "\"";
  if (s.report >= 0) o << " data-report=\"" << s.report << "\"";
  o << ">" << html_escape(s.text) << "</span>";
  return o.str();
}

std::string render_spans_html(const std::vector<Span>& spans) {
  std::string out;
  for (const Span& s : spans) out += render_span_html(s);
  return out;
}

std::string render_spans_md(const std::vector<Span>& spans) {
  std::string out;
  for (const Span& s : spans) out += md_escape(s.md_text.empty() ? s.text : s.md_text);
  return out;
}

constexpr const char* kCss = R"(
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 1.5em auto; max-width: 1500px; padding: 0 1em; color: #1b1b1b; line-height: 1.4; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { border-bottom: 2px solid #ccd; padding-bottom: 0.15em; margin-top: 1.8em; }
table { border-collapse: collapse; margin: 0.6em 0 1em; font-size: 0.92em; }
th, td { border: 1px solid #c8c8d0; padding: 0.25em 0.55em; vertical-align: top; }
th { background: #eef0f6; text-align: left; }
td { font-variant-numeric: tabular-nums; }
tr:nth-child(even) td { background: #fafafc; }
td.verdict, span.badge { font-weight: bold; text-transform: uppercase; white-space: nowrap; }
td.v-pass, span.v-pass { background: #d8f5d8 !important; color: #0b5d0b; }
td.v-fail, span.v-fail { background: #fbd5d5 !important; color: #8f0b0b; }
td.v-indeterminate, span.v-indeterminate { background: #fff1c4 !important; color: #6b4e00; }
span.badge { padding: 0.15em 0.6em; border-radius: 0.8em; margin-right: 0.5em; }
td.v-absent { color: #888; }
.note { color: #555; font-size: 0.9em; }
.summary { font-size: 1.1em; }
pre { background: #f4f4f8; border: 1px solid #ddd; padding: 0.8em; overflow-x: auto; font-size: 0.82em; max-height: 40em; }
nav ol { columns: 2; font-size: 0.92em; }
div.figures { display: flex; flex-wrap: wrap; gap: 1em; }
figure { margin: 0; border: 1px solid #e2e2e8; padding: 0.4em; background: #fff; }
figure svg { max-width: 100%; height: auto; display: block; }
figcaption { font-size: 0.85em; color: #333; max-width: 720px; }
)";

/// gnuplot's SVG inlined into the page: no XML prolog, ids prefixed (several plots in
/// one page must not share ids), the title set.
std::string inline_svg(const std::string& svg, const std::string& prefix, const std::string& title) {
  const auto start = svg.find("<svg");
  if (start == std::string::npos) return "";
  std::string s = svg.substr(start);
  const std::string gp_title = "<title>Gnuplot</title>";
  if (auto t = s.find(gp_title); t != std::string::npos) s.replace(t, gp_title.size(), "<title>" + html_escape(title) + "</title>");
  std::string out;
  out.reserve(s.size() + 1024);
  // gnuplot repeats some group ids (gnuplot_plot_N) within one file: those get a suffix.
  // References (href, url()) point at <defs> entries, which are unique.
  const std::vector<std::string> id_openers = {" id='", " id=\"", "\tid='", "\tid=\""};
  const std::vector<std::string> ref_openers = {"href='#", "href=\"#", "url(#"};
  std::map<std::string, int> seen;
  for (std::size_t i = 0; i < s.size();) {
    bool matched = false;
    for (const std::string& pat : id_openers) {
      if (s.compare(i, pat.size(), pat) != 0) continue;
      const char quote = pat.back();
      const auto end = s.find(quote, i + pat.size());
      if (end == std::string::npos) break;
      const std::string id = s.substr(i + pat.size(), end - i - pat.size());
      const int n = seen[id]++;
      out += pat + prefix + id + (n ? "-" + std::to_string(n + 1) : "");
      i = end;
      matched = true;
      break;
    }
    for (const std::string& pat : ref_openers) {
      if (matched || s.compare(i, pat.size(), pat) != 0) continue;
      out += pat + prefix;
      i += pat.size();
      matched = true;
    }
    if (!matched) out += s[i++];
  }
  return out;
}

std::string render_html(const Page& page, const fs::path& plot_dir, bool with_plots) {
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n"
    << "<meta charset=\"utf-8\"/>\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"/>\n"
    << "<meta name=\"generator\" content=\"platalign " << html_escape(kVersion) << "\"/>\n"
    << "<title>" << html_escape(page.title) << "</title>\n<style>" << kCss << "</style>\n</head>\n<body>\n"
    << "<h1>" << html_escape(page.title) << "</h1>\n";
  o << "<nav><ol>\n";
  for (const Block& b : page.blocks)
    if (b.kind == Block::Kind::kHeading)
      o << "<li><a href=\"#" << html_escape(b.id) << "\">" << html_escape(b.text) << "</a></li>\n";
  o << "</ol></nav>\n";
  bool open_section = false;
  for (const Block& b : page.blocks) {
    switch (b.kind) {
      case Block::Kind::kHeading:
        if (open_section) o << "</section>\n";
        o << "<section id=\"" << html_escape(b.id) << "\">\n<h2>" << html_escape(b.text) << "</h2>\n";
        open_section = true;
        break;
      case Block::Kind::kPara:
        o << "<p" << (b.cls.empty() ? "" : " class=\"" + html_escape(b.cls) + "\"") << ">"
          << render_spans_html(b.spans) << "</p>\n";
        break;
      case Block::Kind::kTable: {
        o << "<table" << (b.cls.empty() ? "" : " class=\"" + html_escape(b.cls) + "\"") << ">\n<thead><tr>";
        for (const std::string& h : b.table.head) o << "<th>" << html_escape(h) << "</th>";
        o << "</tr></thead>\n<tbody>\n";
        for (const auto& row : b.table.rows) {
          o << "<tr>";
          for (const Cell& c : row) {
            o << "<td";
            if (!c.cls.empty()) o << " class=\"" << html_escape(c.cls) << "\"";
            if (!c.claim.empty()) o << " data-claim=\"" << html_escape(c.claim) << "\"";
            o << ">" << render_spans_html(c.spans) << "</td>";
          }
          o << "</tr>\n";
        }
        o << "</tbody>\n</table>\n";
        break;
      }
      case Block::Kind::kFigures:
        o << "<div class=\"figures\">\n";
        for (const FigureRef& f : b.figures) {
          o << "<figure id=\"fig-" << html_escape(f.plot) << "\">\n";
          std::string svg;
          if (with_plots) {
            std::ifstream in(plot_dir / (f.plot + ".svg"));
            std::ostringstream s;
            s << in.rdbuf();
            svg = inline_svg(s.str(), f.plot + "-", f.caption);
          }
          if (svg.empty()) o << "<p class=\"note\">(plot not generated: --no-plots)</p>\n";
          else o << svg << "\n";
          o << "<figcaption>" << html_escape(f.caption) << " <span class=\"note\">(plots/" << html_escape(f.plot)
            << ".svg)</span></figcaption>\n</figure>\n";
        }
        o << "</div>\n";
        break;
      case Block::Kind::kPre:
        o << "<pre>" << html_escape(b.text) << "</pre>\n";
        break;
    }
  }
  if (open_section) o << "</section>\n";
  o << "<footer><p class=\"note\">Generated by platalign " << html_escape(kVersion)
    << ". Every printed number carries its report.json key path in data-key.</p></footer>\n";
  o << "</body>\n</html>\n";
  return o.str();
}

std::string render_markdown(const Page& page, bool with_plots) {
  std::ostringstream o;
  o << "# " << md_escape(page.title) << "\n\n";
  int n = 0;
  for (const Block& b : page.blocks)
    if (b.kind == Block::Kind::kHeading) o << ++n << ". [" << md_escape(b.text) << "](#" << b.id << ")\n";
  o << "\n";
  for (const Block& b : page.blocks) {
    switch (b.kind) {
      case Block::Kind::kHeading:
        o << "<a id=\"" << b.id << "\"></a>\n## " << md_escape(b.text) << "\n\n";
        break;
      case Block::Kind::kPara:
        o << render_spans_md(b.spans) << "\n\n";
        break;
      case Block::Kind::kTable: {
        o << "|";
        for (const std::string& h : b.table.head) o << " " << md_escape(h) << " |";
        o << "\n|";
        for (std::size_t i = 0; i < b.table.head.size(); ++i) o << "---|";
        o << "\n";
        for (const auto& row : b.table.rows) {
          o << "|";
          for (const Cell& c : row) o << " " << render_spans_md(c.spans) << " |";
          o << "\n";
        }
        o << "\n";
        break;
      }
      case Block::Kind::kFigures:
        for (const FigureRef& f : b.figures) {
          if (with_plots) o << "![" << md_escape(f.caption) << "](plots/" << f.plot << ".svg)\n\n";
          else o << "*(plot " << f.plot << " not generated: --no-plots)*\n\n";
          o << "*" << md_escape(f.caption) << "*\n\n";
        }
        break;
      case Block::Kind::kPre:
        o << "```json\n" << b.text << "\n```\n\n";
        break;
    }
  }
  o << "---\nGenerated by platalign " << kVersion << ".\n";
  return o.str();
}

// ---------------------------------------------------------------------------------------
// Cells from the report

Span text_span(const std::string& t) { return Span{t}; }

Span num_span(const ReportDoc& d, const std::string& ptr, int sig = 4, int report = -1) {
  Span s;
  s.text = format_number(d.number_or_nan(ptr), sig);
  s.key = ptr;
  s.report = report;
  return s;
}

/// An integer (seed, counts): printed exactly.
Span int_span(const ReportDoc& d, const std::string& ptr, int report = -1) {
  const json& v = d.at(ptr);
  Span s;
  s.key = ptr;
  s.report = report;
  if (v.is_number_integer()) s.text = v.dump();
  else if (v.is_number()) s.text = format_number(v.get<double>(), 12);
  else if (v.is_null()) s.text = "n/a";
  else d.fail(ptr, std::string("expected an integer, got ") + v.type_name());
  return s;
}

Span str_span(const ReportDoc& d, const std::string& ptr, int report = -1) {
  Span s;
  s.text = d.text(ptr);
  s.key = ptr;
  s.report = report;
  return s;
}

Cell cell(std::vector<Span> spans, const std::string& cls = "") { return Cell{std::move(spans), cls, ""}; }
Cell cell(const std::string& t) { return Cell{{text_span(t)}, "", ""}; }

/// "3σ [lo, hi]" of a Summary at `summary` (a JSON pointer).
Cell three_sigma_cell(const ReportDoc& d, const std::string& summary, int report = -1) {
  return cell({num_span(d, summary + "/three_sigma", 4, report), text_span(" ["),
               num_span(d, summary + "/three_sigma_ci95/0", 4, report), text_span(", "),
               num_span(d, summary + "/three_sigma_ci95/1", 4, report), text_span("]")});
}

struct VerdictStyle {
  const char* symbol;
  const char* md_symbol;
};

VerdictStyle verdict_style(const std::string& v) {
  if (v == "pass") return {"\u2714", "\u2705"};
  if (v == "fail") return {"\u2718", "\u274C"};
  return {"?", "\u26A0\uFE0F"};
}

Cell verdict_cell(const ReportDoc& d, const std::string& vptr, int report = -1) {
  const std::string verdict = d.text(vptr + "/verdict");
  if (verdict != "pass" && verdict != "fail" && verdict != "indeterminate")
    d.fail(vptr + "/verdict", "is \"" + verdict + "\", expected pass, fail or indeterminate");
  const VerdictStyle st = verdict_style(verdict);
  Span sym{st.symbol};
  sym.md_text = st.md_symbol;
  sym.hidden = true;
  sym.cls = "sym";
  Cell c = cell({sym, text_span(" "), str_span(d, vptr + "/verdict", report)}, "verdict v-" + verdict);
  c.claim = d.text(vptr + "/id");
  return c;
}

// ---------------------------------------------------------------------------------------
// Components and colours

struct Angle {
  const char* key;     ///< "alpha": report keys alpha_arcsec, filter_sigma_alpha_arcsec_mean
  const char* symbol;  ///< α
  const char* about;   ///< the n axis it turns about
  const char* color;
};
constexpr Angle kAngles[] = {{"alpha", "\u03B1", "about N, level", "#1f77b4"},
                             {"beta", "\u03B2", "about U, azimuth", "#ff7f0e"},
                             {"gamma", "\u03B3", "about E, level", "#2ca02c"}};
constexpr const char* kAxisColors[] = {"#1f77b4", "#ff7f0e", "#2ca02c"};
constexpr const char* kBoundColor = "#d62728";
constexpr const char* kFilterColor = "#111111";
constexpr const char* kFloorColor = "#7f7f7f";
constexpr const char* kTimeLabel = "time since start of alignment (s)";

std::string arcsec_label(const Angle& a) { return std::string(a.symbol) + " error (arcsec)"; }

/// x and y of equal length (report arrays), or a ReportInputError naming both.
std::pair<std::vector<double>, std::vector<double>> xy(const ReportDoc& d, const std::string& x_ptr,
                                                       const std::string& y_ptr) {
  auto x = d.numbers_or_nan(x_ptr);
  auto y = d.numbers_or_nan(y_ptr);
  if (x.size() != y.size())
    d.fail(y_ptr, "has " + std::to_string(y.size()) + " entries, " + x_ptr + " has " + std::to_string(x.size()));
  return {std::move(x), std::move(y)};
}

plots::Series line(std::string title, std::vector<double> x, std::vector<double> y, const std::string& color,
                   plots::Style style = plots::Style::kLine) {
  plots::Series s;
  s.title = std::move(title);
  s.x = std::move(x);
  s.y = std::move(y);
  s.color = color;
  s.style = style;
  return s;
}

std::vector<double> scaled(std::vector<double> v, double k) {
  for (double& x : v) x *= k;
  return v;
}

/// The claim bounds that apply to one angle of one phase, as horizontal lines.
std::vector<plots::HLine> claim_lines(const ReportDoc& d, const std::string& phase, const std::string& angle) {
  std::vector<plots::HLine> out;
  for (std::size_t i = 0; i < d.size("/verdicts"); ++i) {
    const std::string v = "/verdicts/" + std::to_string(i);
    if (d.text(v + "/phase") != phase) continue;
    const std::string q = d.text(v + "/quantity");
    const bool applies = (q == "azimuth" && angle == "beta") || (q == "level" && angle != "beta");
    if (!applies) continue;
    plots::HLine h;
    h.y = d.number_or_nan(v + "/bound_arcsec");
    h.title = "claim " + d.text(v + "/id") + ": 3\u03C3 < " + format_number(h.y) + "\u2033 by " +
              format_number(d.number_or_nan(v + "/by_time_s")) + " s";
    h.color = kBoundColor;
    out.push_back(h);
  }
  return out;
}

// ---------------------------------------------------------------------------------------
// The case report

/// Figs 3-8: the sample run's α, β, γ errors vs time (coarse, fine), fine with the
/// filter's ±3σ.
std::vector<plots::Plot> sample_run_plots(const ReportDoc& d) {
  std::vector<plots::Plot> out;
  const std::string run = d.has("/sample_run/run") ? int_span(d, "/sample_run/run").text : "0";
  int fig = 3;
  for (const char* phase : {"coarse", "fine"}) {
    for (const Angle& a : kAngles) {
      const std::string base = std::string("/sample_run/") + phase;
      plots::Plot p;
      p.name = "fig" + std::to_string(fig) + "_" + phase + "_" + a.key;
      p.title = "Fig " + std::to_string(fig) + ": " + (phase == std::string("coarse") ? "coarse" : "fine") +
                " alignment error " + a.symbol + " (" + a.about + "), run " + run;
      p.x_label = kTimeLabel;
      p.y_label = arcsec_label(a);
      auto [t, y] = xy(d, base + "/t_s", base + "/" + a.key + "_arcsec");
      if (phase == std::string("fine")) {
        // The filter's initial ±3σ is far wider than the error; frame the error.
        double max_abs = 0.0;
        for (double v : y)
          if (std::isfinite(v)) max_abs = std::max(max_abs, std::abs(v));
        if (max_abs > 0.0) {
          p.y_min = -1.25 * max_abs;
          p.y_max = 1.25 * max_abs;
        }
        const std::string sig_ptr = base + "/" + a.key + "_sigma_arcsec";
        if (d.has(sig_ptr)) {
          auto [t2, sigma] = xy(d, base + "/t_s", sig_ptr);
          p.series.push_back(line("filter +3\u03C3", t2, scaled(sigma, 3.0), kFilterColor, plots::Style::kDashed));
          p.series.push_back(line("filter \u22123\u03C3", t2, scaled(sigma, -3.0), kFilterColor, plots::Style::kDashed));
        }
      }
      p.series.insert(p.series.begin(), line(std::string(a.symbol) + " (estimate vs truth: log(C_est C_true\u1D40))", t, y, a.color));
      out.push_back(std::move(p));
      ++fig;
    }
  }
  return out;
}

/// Monte Carlo 3σ envelopes of α, β, γ (log y) with the 95 % band, the claim bounds,
/// the analytic floors (coarse) and the filter's 3σ (fine).
std::vector<plots::Plot> envelope_plots(const ReportDoc& d) {
  std::vector<plots::Plot> out;
  const std::string runs = int_span(d, "/runs/succeeded").text;
  for (const char* phase : {"coarse", "fine"}) {
    const bool fine = phase == std::string("fine");
    for (const Angle& a : kAngles) {
      const std::string env = std::string("/envelopes/") + phase + "/" + a.key + "_arcsec";
      const std::string t_ptr = std::string("/envelopes/") + phase + "/t_s";
      plots::Plot p;
      p.name = std::string("envelope_") + phase + "_" + a.key;
      p.title = std::string(fine ? "Fine" : "Coarse") + " " + a.symbol + " (" + a.about + "): Monte Carlo 3\u03C3 over " +
                runs + " runs";
      p.x_label = kTimeLabel;
      p.y_label = std::string(a.symbol) + " 3\u03C3 (arcsec)";
      p.log_y = true;
      auto [t, three_sigma] = xy(d, t_ptr, env + "/three_sigma");
      plots::Series band;
      band.title = "95 % interval of 3\u03C3";
      band.style = plots::Style::kBand;
      band.color = a.color;
      band.x = t;
      band.y = xy(d, t_ptr, env + "/three_sigma_ci95_lo").second;
      band.y_hi = xy(d, t_ptr, env + "/three_sigma_ci95_hi").second;
      p.series.push_back(band);
      p.series.push_back(line("Monte Carlo 3\u03C3", t, three_sigma, a.color));
      if (fine && d.has(env + "/filter_sigma_mean"))
        p.series.push_back(line("filter 3\u03C3 (3 \u00D7 mean of the filter's \u03C3)", t,
                                scaled(xy(d, t_ptr, env + "/filter_sigma_mean").second, 3.0), kFilterColor,
                                plots::Style::kDashed));
      p.hlines = claim_lines(d, phase, a.key);
      if (!fine) {
        const std::string floor_key = a.key == std::string("beta")
                                          ? "/predictions/coarse_azimuth_three_sigma_drift_floor_arcsec"
                                          : "/predictions/coarse_level_three_sigma_bias_floor_arcsec";
        plots::HLine h;
        h.y = d.number_or_nan(floor_key);
        h.title = "analytic 3\u03C3 floor " + format_number(h.y) + "\u2033";
        h.color = kFloorColor;
        h.style = plots::Style::kDotted;
        p.hlines.push_back(h);
      }
      out.push_back(std::move(p));
    }
  }
  return out;
}

/// Histograms of the final errors over the runs, with the normal density of the same
/// mean and standard deviation.
std::vector<plots::Plot> histogram_plots(const ReportDoc& d) {
  std::vector<plots::Plot> out;
  for (const char* phase : {"coarse", "fine"}) {
    for (const Angle& a : kAngles) {
      const std::string key = std::string(phase) + "_" + a.key + "_arcsec";
      const std::vector<double> v = d.numbers_or_nan("/per_run/" + key);
      std::size_t n = 0;
      for (double x : v) n += std::isfinite(x) ? 1 : 0;
      const int bins = std::clamp(static_cast<int>(std::ceil(2.0 * std::cbrt(static_cast<double>(n)))), 5, 60);
      double w = 0.0;
      plots::Series h = plots::histogram(v, bins, &w);
      h.title = "runs per bin";
      h.color = a.color;
      plots::Plot p;
      p.name = std::string("hist_") + key.substr(0, key.size() - 7);
      p.title = std::string("Final ") + phase + " " + a.symbol + " error at t = " +
                format_number(d.number_or_nan(std::string("/phases/") + phase + "/t_s")) + " s, " + std::to_string(n) + " runs";
      p.x_label = std::string(a.symbol) + " error (arcsec)";
      p.y_label = "runs per bin";
      p.box_width = w;
      p.series.push_back(std::move(h));
      const double mean = d.number_or_nan(std::string("/phases/") + phase + "/" + a.key + "_arcsec/mean");
      const double sd = d.number_or_nan(std::string("/phases/") + phase + "/" + a.key + "_arcsec/std");
      if (std::isfinite(mean) && std::isfinite(sd) && sd > 0.0 && w > 0.0 && !p.series[0].x.empty()) {
        plots::Series g = line("normal(mean, std) \u00D7 runs \u00D7 bin width", {}, {}, kFilterColor);
        const double lo = std::min(p.series[0].x.front() - w, mean - 4 * sd);
        const double hi = std::max(p.series[0].x.back() + w, mean + 4 * sd);
        for (int k = 0; k <= 200; ++k) {
          const double x = lo + (hi - lo) * k / 200.0;
          const double z = (x - mean) / sd;
          g.x.push_back(x);
          g.y.push_back(static_cast<double>(n) * w * std::exp(-0.5 * z * z) / (sd * std::sqrt(2.0 * std::numbers::pi)));
        }
        p.series.push_back(std::move(g));
      }
      out.push_back(std::move(p));
    }
  }
  return out;
}

/// D_F and K_a0 estimation-error 3σ vs time, with the filter's 3σ.
std::vector<plots::Plot> state_plots(const ReportDoc& d) {
  std::vector<plots::Plot> out;
  struct Quantity {
    const char* name;
    const char* key;
    const char* unit;
    const char* title;
  };
  for (const Quantity q : {Quantity{"envelope_fine_drift", "drift_error", "deg_per_h", "gyro drift D_F"},
                           Quantity{"envelope_fine_bias", "bias_error", "ug", "accelerometer bias K_a0"}}) {
    const std::string unit_label = q.unit == std::string("ug") ? "\u00B5g" : "deg/h";
    plots::Plot p;
    p.name = q.name;
    p.title = std::string("Fine: ") + q.title + " estimation error (truth \u2212 estimate), 3\u03C3";
    p.x_label = kTimeLabel;
    p.y_label = std::string(q.key == std::string("drift_error") ? "D_F" : "K_a0") + " error 3\u03C3 (" + unit_label + ")";
    p.log_y = true;
    const char* axes[] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
      const std::string env = std::string("/envelopes/fine/") + q.key + "_" + axes[k] + "_" + q.unit;
      auto [t, three_sigma] = xy(d, "/envelopes/fine/t_s", env + "/three_sigma");
      if (d.has(env + "/filter_sigma_mean"))
        p.series.push_back(line(std::string(axes[k]) + ": filter 3\u03C3", t,
                                scaled(xy(d, "/envelopes/fine/t_s", env + "/filter_sigma_mean").second, 3.0),
                                kAxisColors[k], plots::Style::kDashed));
      p.series.push_back(line(std::string(axes[k]) + ": Monte Carlo 3\u03C3", std::move(t),
                              std::move(three_sigma), kAxisColors[k]));
    }
    out.push_back(std::move(p));
  }
  return out;
}

plots::Plot nees_plot(const ReportDoc& d) {
  plots::Plot p;
  p.name = "nees_fine";
  p.title = "Fine: mean NEES over the runs (9 states) and its 95 % band";
  p.x_label = kTimeLabel;
  p.y_label = "mean NEES (dimensionless)";
  p.key_position = "bottom right";
  auto [t, nees] = xy(d, "/envelopes/fine/t_s", "/envelopes/fine/nees/mean");
  p.series.push_back(line("mean NEES", t, nees, "#9467bd"));
  const std::string band = "/envelopes/fine/nees/band95";
  for (int k = 0; k < 2; ++k) {
    plots::HLine h;
    h.y = d.number_or_nan(band + "/" + std::to_string(k));
    h.title = k == 0 ? "95 % band for the mean of N \u03C7\u00B2(9)" : "";
    h.color = kFloorColor;
    p.hlines.push_back(h);
  }
  plots::HLine dof;
  dof.y = d.has("/phases/fine/nees/dof") ? d.number_or_nan("/phases/fine/nees/dof") : 9.0;
  dof.title = "dof";
  dof.color = kFilterColor;
  dof.style = plots::Style::kDotted;
  p.hlines.push_back(dof);
  return p;
}

std::vector<plots::Plot> case_plots(const ReportDoc& d) {
  std::vector<plots::Plot> all = sample_run_plots(d);
  for (auto* group : {&envelope_plots, &histogram_plots, &state_plots})
    for (auto& p : (*group)(d)) all.push_back(std::move(p));
  all.push_back(nees_plot(d));
  return all;
}

std::vector<FigureRef> figure_refs(const std::vector<plots::Plot>& plots, const std::string& prefix) {
  std::vector<FigureRef> out;
  for (const auto& p : plots)
    if (p.name.rfind(prefix, 0) == 0) out.push_back({p.name, p.title});
  return out;
}

void verdict_section(Page& page, const ReportDoc& d, ReportOutcome& outcome) {
  page.heading("verdicts", "Verdicts");
  Table t;
  t.head = {"claim", "source", "phase", "quantity", "bound (\u2033)", "by (s)", "evaluated at (s)", "decisive",
            "our 3\u03C3 (\u2033)", "95 % interval of 3\u03C3 (\u2033)", "margin (\u2033)", "time to bound (s)", "verdict"};
  std::map<std::string, int> counts;
  for (std::size_t i = 0; i < d.size("/verdicts"); ++i) {
    const std::string v = "/verdicts/" + std::to_string(i);
    const std::string verdict = d.text(v + "/verdict");
    ++counts[verdict];
    Cell ttb = d.at(v + "/time_to_bound_s").is_null() ? cell({Span{"never", v + "/time_to_bound_s"}})
                                                        : cell({num_span(d, v + "/time_to_bound_s")});
    t.rows.push_back({cell({str_span(d, v + "/id")}), cell({str_span(d, v + "/source")}),
                      cell({str_span(d, v + "/phase")}), cell({str_span(d, v + "/quantity")}),
                      cell({num_span(d, v + "/bound_arcsec")}), cell({num_span(d, v + "/by_time_s")}),
                      cell({num_span(d, v + "/evaluated_at_s")}), cell({str_span(d, v + "/decisive_component")}),
                      cell({num_span(d, v + "/three_sigma_arcsec")}),
                      cell({text_span("["), num_span(d, v + "/three_sigma_ci95_arcsec/0"), text_span(", "),
                            num_span(d, v + "/three_sigma_ci95_arcsec/1"), text_span("]")}),
                      cell({num_span(d, v + "/margin_arcsec")}), ttb, verdict_cell(d, v)});
  }
  outcome.claims += static_cast<int>(d.size("/verdicts"));
  outcome.failed += counts["fail"];
  outcome.indeterminate += counts["indeterminate"];
  std::vector<Span> summary;
  for (const char* v : {"pass", "fail", "indeterminate"}) {
    Span s{std::to_string(counts[v]) + " " + v};
    s.cls = std::string("badge v-") + v;
    s.md_text = std::string(verdict_style(v).md_symbol) + " " + std::to_string(counts[v]) + " " + v + "  ";
    summary.push_back(s);
  }
  page.para(summary, "summary");
  page.table(std::move(t), "verdicts");
  page.para("A claim passes when the whole 95 % interval of our 3\u03C3 lies below the bound, fails when it lies "
            "wholly above, and is indeterminate otherwise. Level = the larger of \u03B1 and \u03B3; azimuth = \u03B2. "
            "Time to bound: the first epoch after which 3\u03C3 stays below the bound.",
            "note");
}

void table2_section(Page& page, const ReportDoc& d) {
  page.heading("table2", "Table 2: paper vs ours");
  Table t;
  const std::string tc = format_number(d.number_or_nan("/phases/coarse/t_s"));
  const std::string tf = format_number(d.number_or_nan("/phases/fine/t_s"));
  t.head = {"angle",
            "coarse mean, paper (\u2033)", "coarse mean, ours (\u2033)",
            "coarse 3\u03C3, paper (\u2033)", "coarse 3\u03C3, ours [95 %] (\u2033)",
            "fine mean, paper (\u2033)", "fine mean, ours (\u2033)",
            "fine 3\u03C3, paper (\u2033)", "fine 3\u03C3, ours [95 %] (\u2033)"};
  for (const Angle& a : kAngles) {
    std::vector<Cell> row{cell(std::string(a.symbol) + " (" + a.about + ")")};
    for (const char* phase : {"coarse", "fine"}) {
      const std::string paper = std::string("/paper_table2/") + phase + "/" + a.key;
      const std::string ours = std::string("/phases/") + phase + "/" + a.key + "_arcsec";
      row.push_back(cell({num_span(d, paper + "/mean", 6)}));
      row.push_back(cell({num_span(d, ours + "/mean")}));
      row.push_back(cell({num_span(d, paper + "/three_sigma", 6)}));
      row.push_back(three_sigma_cell(d, ours));
    }
    t.rows.push_back(std::move(row));
  }
  page.table(std::move(t));
  std::vector<Span> note{text_span("Ours: coarse at t = " + tc + " s, fine at t = " + tf + " s, over "),
                         int_span(d, "/runs/succeeded"), text_span(" successful runs. ")};
  if (d.has("/paper_table2/source")) note.push_back(str_span(d, "/paper_table2/source"));
  page.para(note, "note");
}

void solver_section(Page& page, const ReportDoc& d) {
  page.heading("solvers", "Coarse solver comparison");
  const std::string case_solver = d.text("/coarse_solver_comparison/case_solver");
  Table t;
  t.head = {"angle", "paper Table 2 3\u03C3 (\u2033)"};
  const char* solvers[] = {"paper", "triad", "optimal"};
  const std::map<std::string, std::string> names = {{"paper", "paper Eq 14\u201315"}, {"triad", "TRIAD"},
                                                    {"optimal", "optimal fit"}};
  for (const char* s : solvers)
    t.head.push_back(names.at(s) + (case_solver == s ? " (the case's)" : "") + ": 3\u03C3 [95 %] (\u2033)");
  for (const Angle& a : kAngles) {
    std::vector<Cell> row{cell(std::string(a.symbol) + " (" + a.about + ")"),
                          cell({num_span(d, std::string("/paper_table2/coarse/") + a.key + "/three_sigma", 6)})};
    for (const char* s : solvers)
      row.push_back(three_sigma_cell(d, std::string("/coarse_solver_comparison/") + s + "/" + a.key + "_arcsec"));
    t.rows.push_back(std::move(row));
  }
  page.table(std::move(t));
  std::vector<Span> note{text_span("Each solver on the same samples of every run, at t = ")};
  if (d.has("/coarse_solver_comparison/t_s")) note.push_back(num_span(d, "/coarse_solver_comparison/t_s"));
  else note.push_back(num_span(d, "/phases/coarse/t_s"));
  note.push_back(text_span(" s. The case uses "));
  note.push_back(str_span(d, "/coarse_solver_comparison/case_solver"));
  note.push_back(text_span("."));
  page.para(note, "note");
}

void predictions_section(Page& page, const ReportDoc& d) {
  page.heading("predictions", "Analytic predictions vs measurements");
  const std::string case_solver = d.text("/coarse_solver_comparison/case_solver");
  Table t;
  t.head = {"quantity", "prediction (\u2033)", "measured 3\u03C3, case solver (" + case_solver + ") [95 %] (\u2033)",
            "measured 3\u03C3, optimal solver [95 %] (\u2033)", "measured / predicted"};
  struct Row {
    const char* label;
    const char* prediction;
    const char* angle;
  };
  for (const Row r : {Row{"coarse \u03B1 (level): 3\u03C3_\u2207 / g", "coarse_level_three_sigma_bias_floor_arcsec", "alpha"},
                      Row{"coarse \u03B3 (level): 3\u03C3_\u2207 / g", "coarse_level_three_sigma_bias_floor_arcsec", "gamma"},
                      Row{"coarse \u03B2 (azimuth): 3\u03C3_\u03B5 / (\u03A9_ie cos L)",
                          "coarse_azimuth_three_sigma_drift_floor_arcsec", "beta"},
                      Row{"coarse \u03B2, two-epoch solvers: drift \u2295 3\u221A2 \u03C3_a / (g \u03A9_ie cos L \u0394t)",
                          "coarse_azimuth_three_sigma_two_epoch_arcsec", "beta"}}) {
    const std::string pred = std::string("/predictions/") + r.prediction;
    if (!d.has(pred)) continue;  // older reports
    const std::string measured = std::string("/phases/coarse/") + r.angle + "_arcsec";
    const double ratio = d.number_or_nan(measured + "/three_sigma") / d.number_or_nan(pred);
    t.rows.push_back({cell(r.label), cell({num_span(d, pred)}), three_sigma_cell(d, measured),
                      three_sigma_cell(d, std::string("/coarse_solver_comparison/optimal/") + r.angle + "_arcsec"),
                      cell(format_number(ratio, 3))});
  }
  page.table(std::move(t));
  if (d.has("/predictions/explanation")) page.para({str_span(d, "/predictions/explanation")}, "note");

  // The filter's own prediction of its error against the Monte Carlo scatter.
  Table f;
  f.head = {"fine state error at t = " + format_number(d.number_or_nan("/phases/fine/t_s")) + " s", "unit",
            "filter 3\u03C3 (3 \u00D7 rms \u03C3)", "Monte Carlo 3\u03C3 [95 %]", "Monte Carlo / filter"};
  struct State {
    std::string label, summary, sigma, unit;
  };
  std::vector<State> states;
  for (const Angle& a : kAngles)
    states.push_back({std::string(a.symbol) + " (" + a.about + ")", std::string(a.key) + "_arcsec",
                      std::string("filter_sigma_") + a.key + "_arcsec_rms", "\u2033"});
  for (const char* ax : {"x", "y", "z"})
    states.push_back({std::string("D_F,") + ax, std::string("drift_error_") + ax + "_deg_per_h",
                      std::string("filter_sigma_drift_") + ax + "_deg_per_h_rms", "deg/h"});
  for (const char* ax : {"x", "y", "z"})
    states.push_back({std::string("K_a0,") + ax, std::string("bias_error_") + ax + "_ug",
                      std::string("filter_sigma_bias_") + ax + "_ug_rms", "\u00B5g"});
  for (const State& s : states) {
    const std::string sigma = "/phases/fine/" + s.sigma;
    const std::string summary = "/phases/fine/" + s.summary;
    Span filter3 = num_span(d, sigma);
    filter3.scale = 3.0;
    filter3.text = format_number(3.0 * d.number_or_nan(sigma));
    const double ratio = d.number_or_nan(summary + "/three_sigma") / (3.0 * d.number_or_nan(sigma));
    f.rows.push_back({cell(s.label), cell(s.unit), cell({filter3}), three_sigma_cell(d, summary),
                      cell(format_number(ratio, 3))});
  }
  page.para("The fine filter's predicted 3\u03C3 next to the scatter it actually achieved (ratio \u2248 1: the "
            "filter is honest about its error):");
  page.table(std::move(f));
}

void plots_section(Page& page, const std::vector<plots::Plot>& plots) {
  page.heading("figs", "Figs 3\u20138: one run (run 0)");
  page.para("The paper's Figs 3\u20135 (coarse) and 6\u20138 (fine), drawn as \u03B1, \u03B2, \u03B3: the errors of the kept "
            "run about N, U (azimuth), E. The paper's \u00A74.2 calls its \u03C6_z the azimuth, so its figure order may "
            "differ; here Fig 3/4/5 (6/7/8) = \u03B1/\u03B2/\u03B3. Fine plots carry the filter's \u00B13\u03C3 "
            "(clipped: the y range frames the error).",
            "note");
  page.figures(figure_refs(plots, "fig"));
  page.heading("envelopes", "Monte Carlo 3\u03C3 envelopes");
  page.para("3\u03C3 over the runs at each epoch (log scale) with its 95 % interval, the claim bounds (red dashed), the "
            "analytic coarse floors (grey dotted) and, in the fine phase, the filter's predicted 3\u03C3 (black dashed).",
            "note");
  page.figures(figure_refs(plots, "envelope_coarse"));
  std::vector<FigureRef> fine = figure_refs(plots, "envelope_fine_");
  std::vector<FigureRef> fine_angles, fine_states;
  for (auto& f : fine)
    (f.plot.find("drift") != std::string::npos || f.plot.find("bias") != std::string::npos ? fine_states : fine_angles)
        .push_back(f);
  page.figures(fine_angles);
  page.heading("histograms", "Final errors over the runs");
  page.figures(figure_refs(plots, "hist_"));
  page.heading("states", "Gyro drift D_F and accelerometer bias K_a0 estimation");
  page.para("Solid: Monte Carlo 3\u03C3 of truth \u2212 estimate; dashed: the filter's 3\u03C3 (3 \u00D7 mean \u03C3).", "note");
  page.figures(fine_states);
}

void nees_section(Page& page, const ReportDoc& d) {
  page.heading("nees", "Filter consistency (NEES)");
  const bool consistent = d.at("/phases/fine/nees/consistent").is_boolean() && d.at("/phases/fine/nees/consistent").get<bool>();
  Table t;
  t.head = {"mean NEES at t = " + format_number(d.number_or_nan("/phases/fine/t_s")) + " s", "dof",
            "95 % band for the mean of N \u03C7\u00B2(dof)", "consistent"};
  Span c{consistent ? "yes" : "NO", "/phases/fine/nees/consistent"};
  t.rows.push_back({cell({num_span(d, "/phases/fine/nees/mean")}), cell({int_span(d, "/phases/fine/nees/dof")}),
                    cell({text_span("["), num_span(d, "/phases/fine/nees/band95/0"), text_span(", "),
                          num_span(d, "/phases/fine/nees/band95/1"), text_span("]")}),
                    cell({c}, consistent ? "verdict v-pass" : "verdict v-fail")});
  page.table(std::move(t));
  page.figures({{"nees_fine", "Fine: mean NEES over the runs (9 states) and its 95 % band"}});
}

void run_section(Page& page, const ReportDoc& d) {
  page.heading("run", "Run: tool, seed, runs, performance");
  Table t;
  t.head = {"item", "value"};
  auto row = [&](const std::string& label, std::vector<Span> v) { t.rows.push_back({cell(label), cell(std::move(v))}); };
  row("tool", {str_span(d, "/tool/name"), text_span(" "), str_span(d, "/tool/version")});
  if (d.has("/generated_utc")) row("generated (UTC)", {str_span(d, "/generated_utc")});
  row("case", {str_span(d, "/case/name")});
  if (d.has("/case/file")) row("case file", {str_span(d, "/case/file")});
  row("seed", {int_span(d, "/seed")});
  row("runs requested", {int_span(d, "/runs/requested")});
  row("runs succeeded", {int_span(d, "/runs/succeeded")});
  row("runs failed", {int_span(d, "/runs/failed")});
  row("wall time (s)", {num_span(d, "/performance/wall_s")});
  row("runs per second", {num_span(d, "/performance/runs_per_s")});
  if (d.has("/performance/threads")) row("threads", {int_span(d, "/performance/threads")});
  row("peak RSS (MB)", {num_span(d, "/performance/peak_rss_mb")});
  const std::string cv = "/performance/cvode";
  if (d.has(cv + "/integrator")) row("CVODE truth integrator", {str_span(d, cv + "/integrator")});
  for (const auto& [key, label] : std::vector<std::pair<std::string, std::string>>{
           {"steps", "CVODE steps"},
           {"rhs_evals", "CVODE right-hand-side evaluations"},
           {"error_test_failures", "CVODE error-test failures"},
           {"nonlinear_conv_failures", "CVODE nonlinear convergence failures"},
           {"solves", "CVODE solves"}})
    if (d.has(cv + "/" + key)) row(label + " (summed over runs)", {int_span(d, cv + "/" + key)});
  page.table(std::move(t));

  const std::size_t failed = d.size("/failed_runs");
  if (failed == 0) {
    page.para("No run failed.");
    return;
  }
  constexpr std::size_t kMaxListed = 200;
  page.para(std::to_string(failed) + " failed run(s)" +
            (failed > kMaxListed ? " (the first " + std::to_string(kMaxListed) + " listed)" : "") + ":");
  Table f;
  f.head = {"run", "reason"};
  for (std::size_t i = 0; i < std::min(failed, kMaxListed); ++i) {
    const std::string p = "/failed_runs/" + std::to_string(i);
    f.rows.push_back({cell({int_span(d, p + "/run")}), cell({str_span(d, p + "/reason")})});
  }
  page.table(std::move(f));
}

void assumptions_section(Page& page, const ReportDoc& d) {
  page.heading("assumptions", "Assumptions ledger");
  const std::size_t n = d.size("/assumptions");
  if (n == 0) {
    page.para("The case states no assumptions.");
    return;
  }
  page.para("Every parameter the paper leaves unstated, with the value used and why.", "note");
  Table t;
  t.head = {"parameter", "value", "reason"};
  for (std::size_t i = 0; i < n; ++i) {
    const std::string p = "/assumptions/" + std::to_string(i);
    t.rows.push_back({cell({str_span(d, p + "/parameter")}), cell({str_span(d, p + "/value")}),
                      cell({str_span(d, p + "/reason")})});
  }
  page.table(std::move(t));
}

void case_section(Page& page, const ReportDoc& d) {
  page.heading("case", "Case echo");
  page.para("The complete merged case (file + defaults), in the file's units:", "note");
  page.pre(d.at("/case/echo").dump(2));
}

Page case_page(const ReportDoc& d, const std::vector<plots::Plot>& plots, ReportOutcome& outcome) {
  Page page;
  page.title = "platalign validation report: " + d.text("/case/name");
  std::vector<Span> intro;
  if (d.has("/case/description")) intro.push_back(str_span(d, "/case/description"));
  if (!intro.empty()) page.para(intro);
  page.para({text_span("platalign "), str_span(d, "/tool/version"), text_span(", seed "), int_span(d, "/seed"),
             text_span(", "), int_span(d, "/runs/succeeded"), text_span(" of "), int_span(d, "/runs/requested"),
             text_span(" runs succeeded.")},
            "note");
  verdict_section(page, d, outcome);
  table2_section(page, d);
  solver_section(page, d);
  predictions_section(page, d);
  plots_section(page, plots);
  nees_section(page, d);
  run_section(page, d);
  assumptions_section(page, d);
  case_section(page, d);
  return page;
}

// ---------------------------------------------------------------------------------------
// Comparison

Page compare_page(const std::vector<ReportDoc>& docs, const std::vector<std::string>& labels,
                  ReportOutcome& outcome) {
  Page page;
  page.title = "platalign comparison: " + std::to_string(docs.size()) + " cases";

  page.heading("cases", "Cases");
  Table c;
  c.head = {"#", "case", "report", "runs (succeeded / requested)", "seed", "tool version"};
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const ReportDoc& d = docs[i];
    const int r = static_cast<int>(i);
    c.rows.push_back({cell(std::to_string(i)), cell({str_span(d, "/case/name", r)}), cell(d.origin()),
                      cell({int_span(d, "/runs/succeeded", r), text_span(" / "), int_span(d, "/runs/requested", r)}),
                      cell({int_span(d, "/seed", r)}), cell({str_span(d, "/tool/version", r)})});
  }
  page.table(std::move(c));

  page.heading("three-sigma", "3\u03C3 at the end of each phase");
  Table s;
  s.head = {"case"};
  for (const char* phase : {"coarse", "fine"})
    for (const Angle& a : kAngles) s.head.push_back(std::string(phase) + " " + a.symbol + " 3\u03C3 (\u2033)");
  for (std::size_t i = 0; i < docs.size(); ++i) {
    std::vector<Cell> row{cell(labels[i])};
    for (const char* phase : {"coarse", "fine"})
      for (const Angle& a : kAngles)
        row.push_back(cell({num_span(docs[i], std::string("/phases/") + phase + "/" + a.key + "_arcsec/three_sigma", 4,
                                     static_cast<int>(i))}));
    s.rows.push_back(std::move(row));
  }
  page.table(std::move(s));

  page.heading("verdicts", "Verdicts");
  std::vector<std::string> claim_ids;
  for (const ReportDoc& d : docs)
    for (std::size_t k = 0; k < d.size("/verdicts"); ++k) {
      const std::string id = d.text("/verdicts/" + std::to_string(k) + "/id");
      if (std::find(claim_ids.begin(), claim_ids.end(), id) == claim_ids.end()) claim_ids.push_back(id);
    }
  Table v;
  v.head = {"case"};
  for (const auto& id : claim_ids) v.head.push_back(id + " (3\u03C3 / bound, \u2033)");
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const ReportDoc& d = docs[i];
    const int r = static_cast<int>(i);
    std::vector<Cell> row{cell(labels[i])};
    for (const auto& id : claim_ids) {
      std::string vptr;
      for (std::size_t k = 0; k < d.size("/verdicts"); ++k)
        if (d.text("/verdicts/" + std::to_string(k) + "/id") == id) vptr = "/verdicts/" + std::to_string(k);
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

  page.heading("envelopes", "Fine 3\u03C3 envelopes");
  page.figures({{"compare_fine_envelopes",
                 "Fine azimuth \u03B2 3\u03C3 (solid) and level max(\u03B1, \u03B3) 3\u03C3 (dashed) vs time, one colour "
                 "per case; claim bounds in grey"}});
  return page;
}

plots::Plot compare_plot(const std::vector<ReportDoc>& docs, const std::vector<std::string>& labels) {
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
    const ReportDoc& d = docs[i];
    const std::string color = palette[i % std::size(palette)];
    auto [t, beta] = xy(d, "/envelopes/fine/t_s", "/envelopes/fine/beta_arcsec/three_sigma");
    const auto alpha = xy(d, "/envelopes/fine/t_s", "/envelopes/fine/alpha_arcsec/three_sigma").second;
    const auto gamma = xy(d, "/envelopes/fine/t_s", "/envelopes/fine/gamma_arcsec/three_sigma").second;
    std::vector<double> level(t.size());
    for (std::size_t k = 0; k < t.size(); ++k)
      level[k] = std::isfinite(alpha[k]) && std::isfinite(gamma[k]) ? std::max(alpha[k], gamma[k]) : NAN;
    p.series.push_back(line(labels[i] + ": \u03B2", t, beta, color));
    p.series.push_back(line(labels[i] + ": level", t, level, color, plots::Style::kDashed));
    for (std::size_t k = 0; k < d.size("/verdicts"); ++k) {
      const std::string v = "/verdicts/" + std::to_string(k);
      if (d.text(v + "/phase") == "fine") bounds.insert({d.text(v + "/quantity"), d.number_or_nan(v + "/bound_arcsec")});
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

}  // namespace

std::vector<std::string> report_plot_names() {
  std::vector<std::string> names;
  int fig = 3;
  for (const char* phase : {"coarse", "fine"})
    for (const Angle& a : kAngles) names.push_back("fig" + std::to_string(fig++) + "_" + phase + "_" + a.key);
  for (const char* phase : {"coarse", "fine"})
    for (const Angle& a : kAngles) names.push_back(std::string("envelope_") + phase + "_" + a.key);
  for (const char* phase : {"coarse", "fine"})
    for (const Angle& a : kAngles) names.push_back(std::string("hist_") + phase + "_" + a.key);
  names.push_back("envelope_fine_drift");
  names.push_back("envelope_fine_bias");
  names.push_back("nees_fine");
  return names;
}

ReportOutcome write_html_report(const fs::path& dir, const ReportOptions& opt) {
  const ReportDoc d = load_case_report(dir / "report.json");
  // Everything is built from the document before anything is written: a bad key stops
  // the command with nothing changed.
  const std::vector<plots::Plot> plots = case_plots(d);
  ReportOutcome outcome;
  const Page page = case_page(d, plots, outcome);
  const fs::path plot_dir = dir / "plots";
  if (opt.plots) {
    plots::render(plots, plot_dir);
    for (const auto& p : plots) outcome.files.push_back(plot_dir / (p.name + ".svg"));
  }
  const std::string html = render_html(page, plot_dir, opt.plots);
  const std::string md = render_markdown(page, opt.plots);
  write_file_atomic((dir / "report.md").string(), md);
  outcome.files.push_back(dir / "report.md");
  write_file_atomic((dir / "index.html").string(), html);
  outcome.files.push_back(dir / "index.html");
  return outcome;
}

ReportOutcome write_comparison(const std::vector<fs::path>& reports, const fs::path& out_dir,
                               const ReportOptions& opt) {
  if (reports.empty()) throw ReportInputError("compare: no reports given");
  std::vector<ReportDoc> docs;
  for (const auto& r : reports) docs.push_back(load_case_report(resolve_report_file(r)));
  std::vector<std::string> labels;
  std::map<std::string, int> seen;
  for (const auto& d : docs) ++seen[d.text("/case/name")];
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const std::string name = docs[i].text("/case/name");
    labels.push_back(seen[name] > 1 ? name + " #" + std::to_string(i) : name);
  }
  ReportOutcome outcome;
  const Page page = compare_page(docs, labels, outcome);
  const plots::Plot plot = compare_plot(docs, labels);
  const fs::path plot_dir = out_dir / "plots";
  if (opt.plots) {
    plots::render({plot}, plot_dir);
    outcome.files.push_back(plot_dir / (plot.name + ".svg"));
  }
  const std::string html = render_html(page, plot_dir, opt.plots);
  write_file_atomic((out_dir / "compare.md").string(), render_markdown(page, opt.plots));
  outcome.files.push_back(out_dir / "compare.md");
  write_file_atomic((out_dir / "compare.html").string(), html);
  outcome.files.push_back(out_dir / "compare.html");
  return outcome;
}

}  // namespace platalign
