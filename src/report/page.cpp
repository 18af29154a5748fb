#include "report/page.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>
#include <vector>

#include "io/format.hpp"
#include "version.hpp"

namespace platalign::report {

namespace fs = std::filesystem;

std::string html_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char ch : s) {
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += ch;
    }
  }
  return out;
}

std::string md_escape(const std::string& s) {
  // What html_escape() makes text in index.html, this makes text in report.md: no tag, no
  // entity, no table cell or line of its own, no emphasis, code span, link or image. `&`
  // as an entity (Markdown renders &amp; as &); the other punctuation backslash-escaped
  // (CommonMark: any ASCII punctuation), the backslash itself too (else `\|` would end a
  // cell), `]` where a link or image would follow (`](`, `][`); line breaks as spaces.
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char ch = s[i];
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '\n':
      case '\r':
        out += ' ';
        break;
      case ']':
        if (i + 1 < s.size() && (s[i + 1] == '(' || s[i + 1] == '[')) out += '\\';
        out += ch;
        break;
      case '\\':
      case '|':
      case '*':
      case '_':
      case '`':
      case '<':
        out += '\\';
        out += ch;
        break;
      default:
        out += ch;
    }
  }
  return out;
}

namespace {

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
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 1.2em auto; max-width: 1500px; padding: 0 1em; color: #1b1b1b; line-height: 1.4; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; overflow-wrap: anywhere; }
h2 { border-bottom: 2px solid #ccd; padding-bottom: 0.15em; margin: 1.4em 0 0.5em; overflow-wrap: anywhere; }
p { margin: 0.5em 0; overflow-wrap: anywhere; }
div.table-wrap { overflow-x: auto; max-width: 100%; }
table { border-collapse: collapse; margin: 0.4em 0 0.8em; font-size: 0.92em; }
th, td { border: 1px solid #c8c8d0; padding: 0.2em 0.5em; vertical-align: top; }
th { background: #eef0f6; text-align: left; }
td { font-variant-numeric: tabular-nums; }
td.source { min-width: 16em; }
tr:nth-child(even) td { background: #fafafc; }
td.verdict, span.badge { font-weight: bold; text-transform: uppercase; white-space: nowrap; }
td.v-pass, span.v-pass { background: #d8f5d8 !important; color: #0b5d0b; }
td.v-fail, span.v-fail { background: #fbd5d5 !important; color: #8f0b0b; }
td.v-indeterminate, span.v-indeterminate { background: #fff1c4 !important; color: #6b4e00; }
span.badge { padding: 0.15em 0.6em; border-radius: 0.8em; margin-right: 0.5em; }
td.v-absent { color: #888; }
.note { color: #555; font-size: 0.9em; }
.summary { font-size: 1.05em; }
pre { background: #f4f4f8; border: 1px solid #ddd; padding: 0.6em; overflow-x: auto; font-family: ui-monospace, "DejaVu Sans Mono", monospace; font-size: 0.8em; max-height: 36em; }
nav ol { display: flex; flex-wrap: wrap; gap: 0.1em 1.4em; padding: 0; margin: 0.4em 0; list-style: none; font-size: 0.9em; }
details { margin: 0.4em 0; }
details > summary { cursor: pointer; color: #234; font-size: 0.95em; }
div.glance { display: grid; grid-template-columns: repeat(auto-fit, minmax(min(100%, 560px), 1fr)); gap: 1em; align-items: start; }
div.glance > div.figures { margin: 0; }
div.figures { display: grid; grid-template-columns: repeat(auto-fill, minmax(min(100%, 600px), 1fr)); gap: 0.8em; margin: 0.5em 0 0.8em; }
div.figures.small { grid-template-columns: repeat(auto-fill, minmax(min(100%, 410px), 1fr)); }
div.figures.single { grid-template-columns: minmax(0, 1fr); }
div.figures.single figure { justify-self: start; max-width: 100%; }
figure { margin: 0; border: 1px solid #e2e2e8; padding: 0.3em; background: #fff; min-width: 0; }
figure svg { width: 100%; height: auto; display: block; }
figcaption { font-size: 0.85em; color: #333; }
)";

/// gnuplot's SVG inlined into the page: no XML prolog, ids prefixed (several plots in
/// one page must not share ids), the title set.
std::string inline_svg(const std::string& svg, const std::string& prefix,
                       const std::string& title) {
  const auto start = svg.find("<svg");
  if (start == std::string::npos) return "";
  std::string s = svg.substr(start);
  // Never drawn wider than its canvas: the text stays at the size it was set in.
  if (const auto w = s.find(" width=\""); w != std::string::npos && w < s.find('>')) {
    const auto e = s.find('"', w + 8);
    s.insert(4, " style=\"max-width: " + s.substr(w + 8, e - (w + 8)) + "px\"");
  }
  const std::string gp_title = "<title>Gnuplot</title>";
  if (auto t = s.find(gp_title); t != std::string::npos)
    s.replace(t, gp_title.size(), "<title>" + html_escape(title) + "</title>");
  std::string out;
  out.reserve(s.size() + 1024);
  // gnuplot repeats some group ids (gnuplot_plot_N) within one file: those get a suffix.
  // References (href, url()) point at <defs> entries, which are unique. Every opener
  // holds an 'i', 'h' or 'u' at a fixed offset from its start, so the scan jumps from one
  // such letter to the next (the figures are most of a page's bytes).
  struct Opener {
    std::string_view pat;
    std::size_t key;  // offset of the letter searched for
    bool is_id;
  };
  static constexpr Opener kOpeners[] = {
      {" id='", 1, true},    {" id=\"", 1, true},    {"\tid='", 1, true}, {"\tid=\"", 1, true},
      {"href='#", 0, false}, {"href=\"#", 0, false}, {"url(#", 0, false}};
  std::map<std::string, int, std::less<>> seen;
  std::size_t copied = 0;  // s[0, copied) is in out
  for (std::size_t j = s.find_first_of("ihu"); j != std::string::npos;
       j = s.find_first_of("ihu", j)) {
    bool matched = false;
    for (const Opener& o : kOpeners) {
      if (j < o.key || j - o.key < copied) continue;  // would start inside what is copied
      const std::size_t i = j - o.key;
      if (s.compare(i, o.pat.size(), o.pat) != 0) continue;
      std::size_t next = i + o.pat.size();
      const auto end = o.is_id ? s.find(o.pat.back(), next) : next;  // the id's closing quote
      if (end == std::string::npos) continue;  // an unterminated id: left as it is
      out.append(s, copied, i - copied);
      out += o.pat;
      out += prefix;
      if (o.is_id) {
        const std::string_view id(s.data() + next, end - next);
        auto it = seen.find(id);
        if (it == seen.end()) it = seen.emplace(std::string(id), 0).first;
        const int n = it->second++;
        out += id;
        if (n) out += '-' + std::to_string(n + 1);  // char + string: no GCC 12 false -Wrestrict
        next = end;
      }
      copied = next;
      matched = true;
      break;
    }
    j = matched ? copied : j + 1;
  }
  out.append(s, copied, std::string::npos);
  return out;
}

/// The canvas width of an inlined SVG (its width attribute), 0 if none.
int svg_width(const std::string& svg) {
  const auto open_end = svg.find('>');
  const auto w = svg.find(" width=\"");
  if (w == std::string::npos || w > open_end) return 0;
  return std::atoi(svg.c_str() + w + 8);
}

}  // namespace

std::string render_html(const Page& page, const fs::path& plot_dir, bool with_plots) {
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n"
    << "<meta charset=\"utf-8\"/>\n<meta name=\"viewport\" content=\"width=device-width, "
       "initial-scale=1\"/>\n"
    << "<meta name=\"generator\" content=\"platalign " << html_escape(kVersion) << "\"/>\n"
    << "<title>" << html_escape(page.title) << "</title>\n<style>" << kCss
    << "</style>\n</head>\n<body>\n"
    << "<h1>" << html_escape(page.title) << "</h1>\n";
  o << "<nav><ol>\n";
  for (const Block& b : page.blocks)
    if (b.kind == Block::Kind::kHeading)
      o << "<li><a href=\"#" << html_escape(b.id) << "\">" << html_escape(b.text) << "</a></li>\n";
  o << "</ol></nav>\n";
  bool open_section = false;
  std::vector<std::string> containers;  // the closing tags of the open kOpen blocks
  for (const Block& b : page.blocks) {
    switch (b.kind) {
      case Block::Kind::kHeading:
        while (!containers.empty()) {  // a section closes what was opened in it
          o << containers.back();
          containers.pop_back();
        }
        if (open_section) o << "</section>\n";
        o << "<section id=\"" << html_escape(b.id) << "\">\n<h2>" << html_escape(b.text)
          << "</h2>\n";
        open_section = true;
        break;
      case Block::Kind::kPara:
        o << "<p" << (b.cls.empty() ? "" : " class=\"" + html_escape(b.cls) + "\"") << ">"
          << render_spans_html(b.spans) << "</p>\n";
        break;
      case Block::Kind::kTable: {
        // In a scrolling wrapper: a wide table never widens the page (a phone scrolls it).
        o << "<div class=\"table-wrap\"><table"
          << (b.cls.empty() ? "" : " class=\"" + html_escape(b.cls) + "\"") << ">\n<thead><tr>";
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
        o << "</tbody>\n</table></div>\n";
        break;
      }
      case Block::Kind::kFigures: {
        // Every figure's SVG first: the grid is chosen from the canvases' widths (a canvas
        // wider than a half-page cell gets a row of its own, so its text is not shrunk).
        std::vector<std::string> svgs;
        int widest = 0;
        for (const FigureRef& f : b.figures) {
          std::string svg;
          if (with_plots) {
            std::ifstream in(plot_dir / (f.plot + ".svg"));
            std::ostringstream s;
            s << in.rdbuf();
            svg = inline_svg(s.str(), f.plot + "-", f.caption);
          }
          widest = std::max(widest, svg_width(svg));
          svgs.push_back(std::move(svg));
        }
        constexpr int kHalfCellPx = 680;  // a cell of the two-column grid on a 1400 px screen
        const bool small = std::all_of(b.figures.begin(), b.figures.end(),
                                       [](const FigureRef& f) { return f.small; });
        o << "<div class=\"figures" << (small ? " small" : "")
          << (b.figures.size() == 1 || widest > kHalfCellPx ? " single" : "") << "\">\n";
        for (std::size_t i = 0; i < b.figures.size(); ++i) {
          const FigureRef& f = b.figures[i];
          o << "<figure id=\"fig-" << html_escape(f.plot) << "\">\n";
          if (svgs[i].empty())
            o << "<p class=\"note\">(plot not generated: --no-plots)</p>\n";
          else
            o << svgs[i] << "\n";
          o << "<figcaption>" << html_escape(f.caption) << " <span class=\"note\">(plots/"
            << html_escape(f.plot) << ".svg)</span></figcaption>\n</figure>\n";
        }
        o << "</div>\n";
        break;
      }
      case Block::Kind::kPre:
        o << "<pre>" << html_escape(b.text) << "</pre>\n";
        break;
      case Block::Kind::kOpen:
        if (b.text.empty()) {
          o << "<div class=\"" << html_escape(b.cls) << "\">\n";
          containers.push_back("</div>\n");
        } else {
          o << "<details" << (b.cls.empty() ? "" : " class=\"" + html_escape(b.cls) + "\"")
            << "><summary>" << html_escape(b.text) << "</summary>\n";
          containers.push_back("</details>\n");
        }
        break;
      case Block::Kind::kClose:
        if (!containers.empty()) {
          o << containers.back();
          containers.pop_back();
        }
        break;
    }
  }
  while (!containers.empty()) {  // a page that forgot a close()
    o << containers.back();
    containers.pop_back();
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
    if (b.kind == Block::Kind::kHeading)
      o << ++n << ". [" << md_escape(b.text) << "](#" << b.id << ")\n";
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
          if (with_plots)
            o << "![" << md_escape(f.caption) << "](plots/" << f.plot << ".svg)\n\n";
          else
            o << "*(plot " << f.plot << " not generated: --no-plots)*\n\n";
          o << "*" << md_escape(f.caption) << "*\n\n";
        }
        break;
      case Block::Kind::kPre: {
        // A fence longer than any run of backticks in the text: the text cannot close it.
        std::size_t run = 0, longest = 0;
        for (const char ch : b.text) longest = std::max(longest, run = ch == '`' ? run + 1 : 0);
        const std::string fence(std::max<std::size_t>(3, longest + 1), '`');
        o << fence << "json\n" << b.text << "\n" << fence << "\n\n";
        break;
      }
      case Block::Kind::kOpen:
      case Block::Kind::kClose:
        break;  // HTML layout only
    }
  }
  o << "---\nGenerated by platalign " << kVersion << ".\n";
  return o.str();
}

}  // namespace platalign::report
