#pragma once
/// \file page.hpp
/// A small page model (headings, paragraphs of spans, tables, figure blocks, preformatted
/// text) rendered twice: XHTML-compatible HTML with inline SVG, and GitHub Markdown.
/// A span that came from the report carries its JSON pointer (`data-key`), so every
/// printed number can be checked against the document mechanically.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace platalign::report {

/// A run of text; with `key` it is a number (or string) taken from the report at that
/// JSON pointer (times `scale`), from report number `report` in a comparison.
struct Span {
  Span() = default;
  Span(std::string t, std::string k = "")
      : text(std::move(t)), key(std::move(k)) {}  // NOLINT: implicit from text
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
  bool small = false;  ///< three to a row on a wide screen (else two)
};

struct Block {
  /// kOpen/kClose: a container around the blocks between them (HTML only): a <div> of
  /// class `cls`, or, with `text`, a <details> element whose summary line is `text`
  /// (collapsed reference material).
  enum class Kind { kHeading, kPara, kTable, kFigures, kPre, kOpen, kClose } kind = Kind::kPara;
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
  void para(const std::string& text, const std::string& cls = "") {
    para(std::vector<Span>{{text}}, cls);
  }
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
  void open(const std::string& cls, const std::string& details_summary = "") {
    Block b;
    b.kind = Block::Kind::kOpen;
    b.cls = cls;
    b.text = details_summary;
    blocks.push_back(std::move(b));
  }
  void close() {
    Block b;
    b.kind = Block::Kind::kClose;
    blocks.push_back(std::move(b));
  }
  void pre(const std::string& text) {
    Block b;
    b.kind = Block::Kind::kPre;
    b.text = text;
    blocks.push_back(std::move(b));
  }
};

std::string html_escape(const std::string& s);
std::string md_escape(const std::string& s);

/// The HTML page; with_plots: inline plot_dir/<figure>.svg, else a note per figure.
std::string render_html(const Page& page, const std::filesystem::path& plot_dir, bool with_plots);
/// The Markdown twin; figures link plots/<figure>.svg.
std::string render_markdown(const Page& page, bool with_plots);

}  // namespace platalign::report
