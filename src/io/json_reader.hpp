#pragma once
/// \file json_reader.hpp
/// The one reader of JSON input (case files, report.json): a document with its origin
/// (the file name) and typed accessors by JSON pointer (RFC 6901). Every error is an
/// InputError whose message is `origin: /json/pointer: what`, e.g.
/// `r.json: /verdicts/0/id: missing` or `c.json: /site/latitude_deg: expected a number,
/// got string`. The CLI maps InputError to exit status 2.
///
/// null: `number()` rejects it; `number_or_nan()` reads it as NaN, which is what the
/// report schema means by null ("the value does not exist", docs/report-schema.md).
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace platalign {

/// `text` with its control bytes shown: NUL as \0, the others but tab and newline (and
/// DEL) as \xNN, so that a message quoting a field of an input file is never cut at a NUL
/// byte nor moves the terminal. Other bytes (UTF-8 included) are kept as they are.
std::string escape_control_bytes(const std::string& text);

/// Bad input: unreadable file, malformed JSON, a missing key, a wrong type or value.
/// The message names the file and the key path; its control bytes are escaped here, once
/// for every message (escape_control_bytes), since it quotes field text.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(escape_control_bytes(what)) {}
  explicit InputError(const char* what) : InputError(std::string(what)) {}
};

class JsonReader {
 public:
  JsonReader(nlohmann::json doc, std::string origin);

  const nlohmann::json& doc() const { return doc_; }
  const std::string& origin() const { return origin_; }

  /// Throws InputError("origin: pointer: what"); the empty pointer prints as "/".
  [[noreturn]] void fail(const std::string& pointer, const std::string& what) const;

  /// The value at `pointer`. A missing level is reported at that level (the first
  /// missing key or the out-of-range index), not at the leaf.
  const nlohmann::json& at(const std::string& pointer) const;
  bool has(const std::string& pointer) const;

  double number(const std::string& pointer) const;         ///< a number; null is an error
  double number_or_nan(const std::string& pointer) const;  ///< a number, or null as NaN
  double finite_number(const std::string& pointer) const;  ///< a finite number
  long long integer(const std::string& pointer) const;     ///< an integer within int64
  std::uint64_t uint64(const std::string& pointer) const;  ///< an integer in [0, 2^64)
  std::string text(const std::string& pointer) const;      ///< a string
  bool boolean(const std::string& pointer) const;          ///< true or false
  /// An array of numbers; null entries are an error.
  std::vector<double> numbers(const std::string& pointer) const;
  /// An array of numbers; null entries read as NaN.
  std::vector<double> numbers_or_nan(const std::string& pointer) const;
  std::size_t size(const std::string& pointer) const;  ///< the length of an array
  /// A string that must be one of `options`.
  std::string choice(const std::string& pointer, const std::vector<std::string>& options) const;

 private:
  nlohmann::json doc_;
  std::string origin_;
};

/// `pointer` + "/" + `token` with the token escaped (RFC 6901: ~ as ~0, / as ~1).
std::string json_child(const std::string& pointer, const std::string& token);
std::string json_child(const std::string& pointer, std::size_t index);

/// Read and parse a JSON file (no comments). Errors (InputError) name the file:
/// `f: cannot open the <what>: <reason>`, `f: malformed JSON at line L, column C: ...`,
/// and a number outside double range (1e400) as `f: /key/path: number out of double
/// range (1e400)`.
JsonReader load_json_file(const std::filesystem::path& file, const std::string& what = "file");

/// The same parse of text already in memory; `origin` names it in messages.
JsonReader parse_json_text(const std::string& text, const std::string& origin);

}  // namespace platalign
