// Unit tests of src/io/json_reader.hpp and src/io/format.hpp: every error of the one
// JSON reader is an InputError "file: /json/pointer: what", numbers outside double
// range are named by their key, null reads as NaN only where asked.
#define BOOST_TEST_MODULE json_reader
#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "io/format.hpp"
#include "io/json_reader.hpp"

using namespace platalign;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

/// The message of the InputError that `f` throws ("" and a test failure if none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    BOOST_TEST_MESSAGE("rejected: " << e.what());
    return e.what();
  }
  BOOST_ERROR("no InputError thrown");
  return "";
}

JsonReader sample() {
  return JsonReader(json::parse(R"({"verdicts":[{"id":"a","bound":5,"t":null,"ok":true}],
                                    "v":[1,null,2.5],"name":"x","k":3,"big":18446744073709551615,
                                    "neg":-4,"a/b":{"~c":1}})"),
                    "r.json");
}

fs::path temp_file(const std::string& stem, const std::string& text) {
  const fs::path p =
      fs::temp_directory_path() / (stem + "_" + std::to_string(::getpid()) + ".json");
  std::ofstream(p) << text;
  return p;
}

}  // namespace

BOOST_AUTO_TEST_CASE(typed_reads) {
  const JsonReader r = sample();
  BOOST_TEST(r.text("/verdicts/0/id") == "a");
  BOOST_TEST(r.number("/verdicts/0/bound") == 5.0);
  BOOST_TEST(r.finite_number("/verdicts/0/bound") == 5.0);
  BOOST_TEST(r.integer("/k") == 3);
  BOOST_TEST(r.integer("/neg") == -4);
  BOOST_TEST(r.uint64("/big") == 18446744073709551615ull);
  BOOST_TEST(r.boolean("/verdicts/0/ok"));
  BOOST_TEST(r.size("/v") == 3u);
  BOOST_TEST(r.choice("/name", {"y", "x"}) == "x");
  BOOST_TEST(r.has("/verdicts/0/id"));
  BOOST_TEST(!r.has("/verdicts/1/id"));
  BOOST_TEST(!r.has("/nope/deeper"));
  BOOST_TEST(r.at("").is_object());
  BOOST_TEST(r.number("/a~1b/~0c") == 1.0);  // RFC 6901 escapes
  BOOST_TEST(json_child("/x", "a/b") == "/x/a~1b");
}

BOOST_AUTO_TEST_CASE(null_is_nan_only_where_asked) {
  const JsonReader r = sample();
  BOOST_TEST(std::isnan(r.number_or_nan("/verdicts/0/t")));
  const std::vector<double> v = r.numbers_or_nan("/v");
  BOOST_TEST(v.size() == 3u);
  BOOST_TEST(std::isnan(v[1]));
  BOOST_TEST(v[2] == 2.5);
  BOOST_TEST(error_of([&] { (void)r.number("/verdicts/0/t"); }) ==
             "r.json: /verdicts/0/t: expected a number, got null");
  BOOST_TEST(error_of([&] { (void)r.numbers("/v"); }) ==
             "r.json: /v/1: expected a number, got null");
}

BOOST_AUTO_TEST_CASE(missing_keys_are_named_at_the_level_that_is_missing) {
  const JsonReader r = sample();
  BOOST_TEST(error_of([&] { (void)r.at("/verdicts/0/margin"); }) ==
             "r.json: /verdicts/0/margin: missing");
  BOOST_TEST(error_of([&] { (void)r.number("/phases/fine/t_s"); }) == "r.json: /phases: missing");
  BOOST_TEST(error_of([&] { (void)r.text("/verdicts/3/id"); }) ==
             "r.json: /verdicts/3: missing (the array has 1 entries)");
  BOOST_TEST(error_of([&] { (void)r.text("/verdicts/x"); }) ==
             "r.json: /verdicts/x: expected an array index");
  BOOST_TEST(error_of([&] { (void)r.text("/name/first"); }) ==
             "r.json: /name/first: missing (parent is a string)");
  BOOST_TEST(error_of([&] { (void)r.at("name"); }).find("bad key path") != std::string::npos);
  BOOST_TEST(error_of([&] { r.fail("", "top"); }) == "r.json: /: top");
}

BOOST_AUTO_TEST_CASE(wrong_types_say_what_was_expected_and_found) {
  const JsonReader r = sample();
  BOOST_TEST(error_of([&] { (void)r.number("/name"); }) ==
             "r.json: /name: expected a number, got string");
  BOOST_TEST(error_of([&] { (void)r.text("/k"); }) == "r.json: /k: expected a string, got number");
  BOOST_TEST(error_of([&] { (void)r.integer("/verdicts/0/id"); }) ==
             "r.json: /verdicts/0/id: expected an integer, got string");
  BOOST_TEST(error_of([&] { (void)r.integer("/big"); }).find("out of range") != std::string::npos);
  BOOST_TEST(error_of([&] { (void)r.uint64("/neg"); }) ==
             "r.json: /neg: expected a non-negative integer below 2^64");
  BOOST_TEST(error_of([&] { (void)r.boolean("/k"); }) ==
             "r.json: /k: expected true or false, got number");
  BOOST_TEST(error_of([&] { (void)r.size("/name"); }) ==
             "r.json: /name: expected an array, got string");
  BOOST_TEST(error_of([&] {
               (void)r.choice("/name", {"p", "q"});
             }) == "r.json: /name: unknown value \"x\" (expected one of: p, q)");
}

BOOST_AUTO_TEST_CASE(numbers_outside_double_range_are_named_by_key) {
  BOOST_TEST(error_of([] {
               (void)parse_json_text(R"({"site": {"latitude_deg": 1e400}})", "c.json");
             }) == "c.json: /site/latitude_deg: number out of double range (1e400)");
  BOOST_TEST(error_of([] { (void)parse_json_text(R"({"v": [1, 2, -1e999]})", "c.json"); }) ==
             "c.json: /v/2: number out of double range (-1e999)");
  BOOST_TEST(error_of([] {
               (void)parse_json_text(R"({"a": [{"b": 1}, {"c": [0, 1e400]}]})", "c.json");
             }) == "c.json: /a/1/c/1: number out of double range (1e400)");
  BOOST_TEST(error_of([] { (void)parse_json_text("1e400", "c.json"); }) ==
             "c.json: /: number out of double range (1e400)");
  // The DOM it builds is nlohmann's: same document, integers stay integers.
  const std::string text =
      R"({"a": [1, -2, 3.5, "s", null, true, {"b": [[], {}]}], "u": 18446744073709551615})";
  const JsonReader r = parse_json_text(text, "t");
  BOOST_TEST(r.doc() == json::parse(text));
  BOOST_TEST(r.at("/a/0").is_number_integer());
}

BOOST_AUTO_TEST_CASE(files_malformed_and_missing) {
  const fs::path bad = temp_file("platalign_reader_bad", "{\n  \"site\": {\"x\": 1,,\n}");
  const std::string m = error_of([&] { (void)load_json_file(bad, "case file"); });
  BOOST_TEST(m.rfind(bad.string() + ": malformed JSON at line 2, column ", 0) == 0, m);
  BOOST_TEST(m.find("(inside /site)") != std::string::npos, m);
  const fs::path big = temp_file("platalign_reader_big", "{\"site\": {\"latitude_deg\": 1e400}}");
  BOOST_TEST(error_of([&] { (void)load_json_file(big); }) ==
             big.string() + ": /site/latitude_deg: number out of double range (1e400)");
  const fs::path none = fs::temp_directory_path() / "platalign_reader_no_such_file.json";
  BOOST_TEST(error_of([&] {
               (void)load_json_file(none, "report");
             }).rfind(none.string() + ": cannot open the report", 0) == 0);
  const fs::path ok = temp_file("platalign_reader_ok", "{\"k\": 2}");
  const JsonReader r = load_json_file(ok);
  BOOST_TEST(r.origin() == ok.string());
  BOOST_TEST(r.integer("/k") == 2);
  for (const auto& p : {bad, big, ok}) fs::remove(p);
}

BOOST_AUTO_TEST_CASE(number_formatting) {
  BOOST_TEST(format_number(210.65465636933513) == "210.7");
  BOOST_TEST(format_number(0.05710737500504218) == "0.05711");
  BOOST_TEST(format_number(NAN) == "n/a");
  BOOST_TEST(format_number(INFINITY) == "n/a");
  BOOST_TEST(format_number(-1.1155, 6) == "-1.1155");
  BOOST_TEST(format_number(0.1, 10) == "0.1");
}
