#include "io/json_reader.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace platalign {

using nlohmann::json;

namespace {

std::string unescape_token(const std::string& t) {
  std::string out;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] == '~' && i + 1 < t.size() && (t[i + 1] == '0' || t[i + 1] == '1')) {
      out += t[i + 1] == '0' ? '~' : '/';
      ++i;
    } else {
      out += t[i];
    }
  }
  return out;
}

std::string escape_token(const std::string& t) {
  std::string out;
  for (char ch : t) {
    if (ch == '~')
      out += "~0";
    else if (ch == '/')
      out += "~1";
    else
      out += ch;
  }
  return out;
}

bool all_digits(const std::string& s) {
  if (s.empty() || s.size() > 18) return false;
  for (char ch : s)
    if (ch < '0' || ch > '9') return false;
  return true;
}

/// Walk `pointer` from `root`. On failure returns nullptr and sets *at (the pointer of
/// the level that failed) and *why.
const json* walk(const json& root, const std::string& pointer, std::string* at, std::string* why) {
  if (!pointer.empty() && pointer[0] != '/') {
    *at = pointer;
    *why = "bad key path (a JSON pointer starts with /)";
    return nullptr;
  }
  const json* node = &root;
  std::size_t pos = 0;
  while (pos < pointer.size()) {
    const std::size_t next = pointer.find('/', pos + 1);
    const std::string raw =
        pointer.substr(pos + 1, next == std::string::npos ? std::string::npos : next - pos - 1);
    *at = pointer.substr(0, next);
    const std::string token = unescape_token(raw);
    if (node->is_object()) {
      auto it = node->find(token);
      if (it == node->end()) {
        *why = "missing";
        return nullptr;
      }
      node = &*it;
    } else if (node->is_array()) {
      if (!all_digits(token)) {
        *why = "expected an array index";
        return nullptr;
      }
      const std::size_t index = std::stoul(token);
      if (index >= node->size()) {
        *why = "missing (the array has " + std::to_string(node->size()) + " entries)";
        return nullptr;
      }
      node = &(*node)[index];
    } else {
      *why = std::string("missing (parent is a ") + node->type_name() + ")";
      return nullptr;
    }
    if (next == std::string::npos) break;
    pos = next;
  }
  return node;
}

std::string got(const json& v) { return std::string(", got ") + v.type_name(); }

/// Builds the DOM like nlohmann's own DOM parser, and knows the key path of the value
/// being parsed, so an error the parser raises before any key is stored (a number
/// outside double range) can still name it.
class PathTrackingDom : public nlohmann::json_sax<json> {
 public:
  json root;
  std::string error_pointer;  ///< the value (406) or the enclosing container (syntax)
  std::string error_what;
  bool overflow = false;

  bool null() override { return add(json(nullptr)); }
  bool boolean(bool v) override { return add(json(v)); }
  bool number_integer(number_integer_t v) override { return add(json(v)); }
  bool number_unsigned(number_unsigned_t v) override { return add(json(v)); }
  bool number_float(number_float_t v, const string_t&) override { return add(json(v)); }
  bool string(string_t& v) override { return add(json(std::move(v))); }
  bool binary(binary_t& v) override { return add(json::binary(std::move(v))); }
  bool start_object(std::size_t) override { return open(json::object()); }
  bool key(string_t& k) override {
    levels_.back().key = k;
    return true;
  }
  bool end_object() override { return close(); }
  bool start_array(std::size_t) override { return open(json::array()); }
  bool end_array() override { return close(); }
  bool parse_error(std::size_t, const std::string& last_token,
                   const nlohmann::detail::exception& ex) override {
    overflow = ex.id == 406;
    error_pointer = current_pointer(/*include_top=*/overflow);
    error_what = overflow ? "number out of double range (" + last_token + ")" : ex.what();
    return false;
  }

 private:
  struct Level {
    json* node;
    std::string key;
  };
  std::vector<Level> levels_;

  json* place(json v) {
    if (levels_.empty()) {
      root = std::move(v);
      return &root;
    }
    json& top = *levels_.back().node;
    if (top.is_array()) {
      top.push_back(std::move(v));
      return &top.back();
    }
    json& slot = top[levels_.back().key];
    slot = std::move(v);
    return &slot;
  }
  bool add(json v) {
    place(std::move(v));
    return true;
  }
  bool open(json v) {
    json* node = place(std::move(v));
    levels_.push_back({node, ""});
    return true;
  }
  bool close() {
    levels_.pop_back();
    return true;
  }
  /// The key path of the value being parsed (include_top) or of its container.
  std::string current_pointer(bool include_top) const {
    std::string p;
    const std::size_t n = include_top ? levels_.size() : (levels_.empty() ? 0 : levels_.size() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      const json& node = *levels_[i].node;
      const bool top = i + 1 == levels_.size();
      if (node.is_array())
        p += "/" + std::to_string(top ? node.size() : node.size() - 1);
      else
        p += "/" + escape_token(levels_[i].key);
    }
    return p;
  }
};

/// nlohmann's "[json.exception.parse_error.101] parse error at line 1, column 5: what"
/// as "malformed JSON at line 1, column 5 (inside /a): what".
std::string malformed_message(const std::string& what, const std::string& container) {
  const std::string inside = container.empty() ? "" : " (inside " + container + ")";
  const auto at = what.find("parse error at ");
  if (at == std::string::npos) return "malformed JSON" + inside + ": " + what;
  std::string rest = what.substr(at + std::strlen("parse error "));  // "at line 1, column 5: what"
  const auto colon = rest.find(": ");
  if (colon == std::string::npos) return "malformed JSON " + rest + inside;
  return "malformed JSON " + rest.substr(0, colon) + inside + rest.substr(colon);
}

}  // namespace

std::string escape_control_bytes(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto b = static_cast<unsigned char>(ch);
    if (b == 0) {
      out += "\\0";
    } else if ((b < 0x20 && ch != '\n' && ch != '\t') || b == 0x7f) {
      char hex[5];
      std::snprintf(hex, sizeof hex, "\\x%02x", b);
      out += hex;
    } else {
      out += ch;
    }
  }
  return out;
}

JsonReader::JsonReader(json doc, std::string origin)
    : doc_(std::move(doc)), origin_(std::move(origin)) {}

void JsonReader::fail(const std::string& pointer, const std::string& what) const {
  throw InputError(origin_ + ": " + (pointer.empty() ? "/" : pointer) + ": " + what);
}

const json& JsonReader::at(const std::string& pointer) const {
  std::string where, why;
  const json* v = walk(doc_, pointer, &where, &why);
  if (!v) fail(where, why);
  return *v;
}

bool JsonReader::has(const std::string& pointer) const {
  std::string where, why;
  return walk(doc_, pointer, &where, &why) != nullptr;
}

double JsonReader::number(const std::string& pointer) const {
  const json& v = at(pointer);
  if (!v.is_number()) fail(pointer, "expected a number" + got(v));
  return v.get<double>();
}

double JsonReader::number_or_nan(const std::string& pointer) const {
  const json& v = at(pointer);
  if (v.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!v.is_number()) fail(pointer, "expected a number" + got(v));
  return v.get<double>();
}

double JsonReader::finite_number(const std::string& pointer) const {
  const double v = number(pointer);
  if (!std::isfinite(v)) fail(pointer, "must be finite");
  return v;
}

long long JsonReader::integer(const std::string& pointer) const {
  const json& v = at(pointer);
  if (!v.is_number_integer()) fail(pointer, "expected an integer" + got(v));
  if (v.is_number_unsigned() &&
      v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<long long>::max()))
    fail(pointer, "integer out of range (above 2^63 - 1)");
  return v.get<long long>();
}

std::uint64_t JsonReader::uint64(const std::string& pointer) const {
  const json& v = at(pointer);
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0))
    fail(pointer, "expected a non-negative integer below 2^64");
  return v.get<std::uint64_t>();
}

std::string JsonReader::text(const std::string& pointer) const {
  const json& v = at(pointer);
  if (!v.is_string()) fail(pointer, "expected a string" + got(v));
  return v.get<std::string>();
}

bool JsonReader::boolean(const std::string& pointer) const {
  const json& v = at(pointer);
  if (!v.is_boolean()) fail(pointer, "expected true or false" + got(v));
  return v.get<bool>();
}

std::vector<double> JsonReader::numbers(const std::string& pointer) const {
  const json& v = at(pointer);
  if (!v.is_array()) fail(pointer, "expected an array of numbers" + got(v));
  std::vector<double> out;
  out.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number()) fail(json_child(pointer, i), "expected a number" + got(v[i]));
    out.push_back(v[i].get<double>());
  }
  return out;
}

std::vector<double> JsonReader::numbers_or_nan(const std::string& pointer) const {
  const json& v = at(pointer);
  if (!v.is_array()) fail(pointer, "expected an array of numbers" + got(v));
  std::vector<double> out;
  out.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i].is_null())
      out.push_back(std::numeric_limits<double>::quiet_NaN());
    else if (v[i].is_number())
      out.push_back(v[i].get<double>());
    else
      fail(json_child(pointer, i), "expected a number" + got(v[i]));
  }
  return out;
}

std::size_t JsonReader::size(const std::string& pointer) const {
  const json& v = at(pointer);
  if (!v.is_array()) fail(pointer, "expected an array" + got(v));
  return v.size();
}

std::string JsonReader::choice(const std::string& pointer,
                               const std::vector<std::string>& options) const {
  const std::string v = text(pointer);
  for (const auto& o : options)
    if (v == o) return v;
  std::string list;
  for (const auto& o : options) list += (list.empty() ? "" : ", ") + o;
  fail(pointer, "unknown value \"" + v + "\" (expected one of: " + list + ")");
}

std::string json_child(const std::string& pointer, const std::string& token) {
  return pointer + "/" + escape_token(token);
}

std::string json_child(const std::string& pointer, std::size_t index) {
  return pointer + "/" + std::to_string(index);
}

JsonReader parse_json_text(const std::string& text, const std::string& origin) {
  PathTrackingDom dom;
  const bool ok = json::sax_parse(text, &dom, json::input_format_t::json, /*strict=*/true,
                                  /*ignore_comments=*/false);
  if (!ok) {
    if (dom.overflow)
      throw InputError(origin + ": " + (dom.error_pointer.empty() ? "/" : dom.error_pointer) +
                       ": " + dom.error_what);
    throw InputError(origin + ": " + malformed_message(dom.error_what, dom.error_pointer));
  }
  return JsonReader(std::move(dom.root), origin);
}

JsonReader load_json_file(const std::filesystem::path& file, const std::string& what) {
  const std::string origin = file.string();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(origin + ": cannot open the " + what + ": " + std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw InputError(origin + ": cannot read the " + what);
  return parse_json_text(s.str(), origin);
}

}  // namespace platalign
