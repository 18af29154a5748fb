#pragma once
/// Shared test support: a minimal XML parser, enough to prove that a generated page is
/// well-formed (XHTML-compatible) and to read the text of the elements that carry
/// data-key. XmlParser(text).parse() returns the root element or throws
/// std::runtime_error naming the byte offset of the first defect.
#include <cctype>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace platalign::test {

struct Node {
  std::string tag;
  std::map<std::string, std::string> attrs;
  std::vector<Node> children;
  std::string text;  ///< own text, entities decoded (children's text not included)

  std::string all_text() const {
    std::string t = text;
    for (const auto& c : children) t += c.all_text();
    return t;
  }
  std::string attr(const std::string& name) const {
    auto it = attrs.find(name);
    return it == attrs.end() ? "" : it->second;
  }
  template <class F>
  void visit(F&& f) const {
    f(*this);
    for (const auto& c : children) c.visit(f);
  }
};

class XmlParser {
 public:
  explicit XmlParser(const std::string& s) : s_(s) {}

  /// The root element; throws std::runtime_error with the byte offset on any defect.
  Node parse() {
    skip_prolog();
    Node root = element();
    skip_misc();
    if (i_ != s_.size()) fail("content after the root element");
    return root;
  }

 private:
  const std::string& s_;
  std::size_t i_ = 0;

  [[noreturn]] void fail(const std::string& what) const {
    const std::size_t from = i_ > 60 ? i_ - 60 : 0;
    throw std::runtime_error("not well-formed at byte " + std::to_string(i_) + ": " + what +
                             " near '" + s_.substr(from, 120) + "'");
  }
  bool starts(const char* p) const { return s_.compare(i_, std::strlen(p), p) == 0; }
  void skip_ws() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  void skip_until(const char* end) {
    const auto e = s_.find(end, i_);
    if (e == std::string::npos) fail(std::string("unterminated, expected ") + end);
    i_ = e + std::strlen(end);
  }
  void skip_misc() {
    for (;;) {
      skip_ws();
      if (starts("<!--"))
        skip_until("-->");
      else if (starts("<?"))
        skip_until("?>");
      else
        return;
    }
  }
  void skip_prolog() {
    skip_misc();
    if (starts("<!DOCTYPE")) skip_until(">");
    skip_misc();
  }
  std::string name() {
    const std::size_t b = i_;
    while (i_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[i_])) || s_[i_] == '-' ||
                              s_[i_] == '_' || s_[i_] == ':' || s_[i_] == '.'))
      ++i_;
    if (i_ == b) fail("expected a name");
    return s_.substr(b, i_ - b);
  }
  /// Text with references decoded; a bare '&' is an error.
  std::string decode(const std::string& raw) {
    std::string out;
    for (std::size_t k = 0; k < raw.size(); ++k) {
      if (raw[k] != '&') {
        out += raw[k];
        continue;
      }
      const auto semi = raw.find(';', k);
      if (semi == std::string::npos || semi - k > 10) fail("bare '&' in text or attribute");
      const std::string ref = raw.substr(k + 1, semi - k - 1);
      static const std::map<std::string, std::string> named = {
          {"amp", "&"}, {"lt", "<"}, {"gt", ">"}, {"quot", "\""}, {"apos", "'"}};
      if (auto it = named.find(ref); it != named.end()) {
        out += it->second;
      } else if (!ref.empty() && ref[0] == '#') {
        const long cp = ref.size() > 1 && (ref[1] == 'x' || ref[1] == 'X')
                            ? std::stol(ref.substr(2), nullptr, 16)
                            : std::stol(ref.substr(1));
        if (cp < 0x80)
          out += static_cast<char>(cp);
        else
          out += "?";  // non-ASCII references do not occur in numbers
      } else {
        fail("unknown entity &" + ref + ";");
      }
      k = semi;
    }
    return out;
  }
  Node element() {
    if (!starts("<")) fail("expected '<'");
    ++i_;
    Node n;
    n.tag = name();
    for (;;) {
      skip_ws();
      if (starts("/>")) {
        i_ += 2;
        return n;
      }
      if (starts(">")) {
        ++i_;
        break;
      }
      const std::string a = name();
      skip_ws();
      if (!starts("=")) fail("attribute " + a + " without a value");
      ++i_;
      skip_ws();
      const char q = i_ < s_.size() ? s_[i_] : '\0';
      if (q != '"' && q != '\'') fail("unquoted attribute " + a);
      const auto e = s_.find(q, i_ + 1);
      if (e == std::string::npos) fail("unterminated attribute " + a);
      const std::string raw = s_.substr(i_ + 1, e - i_ - 1);
      if (raw.find('<') != std::string::npos) fail("'<' in attribute " + a);
      if (!n.attrs.emplace(a, decode(raw)).second) fail("duplicate attribute " + a);
      i_ = e + 1;
    }
    // Content. <style> holds CSS: no markup inside by construction, taken as text.
    for (;;) {
      if (i_ >= s_.size()) fail("unclosed <" + n.tag + ">");
      if (starts("</")) {
        i_ += 2;
        const std::string close = name();
        if (close != n.tag) fail("</" + close + "> closes <" + n.tag + ">");
        skip_ws();
        if (!starts(">")) fail("expected '>'");
        ++i_;
        return n;
      }
      if (starts("<!--")) {
        skip_until("-->");
      } else if (starts("<![CDATA[")) {
        const std::size_t b = i_ + 9;
        skip_until("]]>");
        n.text += s_.substr(b, i_ - 3 - b);
      } else if (starts("<")) {
        n.children.push_back(element());
      } else {
        const auto e = s_.find('<', i_);
        if (e == std::string::npos) fail("text runs to the end");
        n.text += decode(s_.substr(i_, e - i_));
        i_ = e;
      }
    }
  }
};

}  // namespace platalign::test
