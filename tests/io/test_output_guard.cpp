#define BOOST_TEST_MODULE output_guard
// io/output_guard: an output never replaces an input (by device and inode, through links),
// and an input path that is not UTF-8 is refused.
#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "io/output_guard.hpp"
#include "io/publish.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using platalign::InputError;
using platalign::OutputError;
using platalign::OutputGuard;
using platalign::test::TempDir;

namespace {

fs::path put(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
  return file;
}

std::string message(const OutputGuard& g) {
  try {
    g.check();
  } catch (const OutputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

BOOST_AUTO_TEST_CASE(an_output_file_that_is_an_input_is_refused_naming_both) {
  TempDir d;
  const fs::path in = put(d.path / "case.json", "{}");
  fs::create_symlink(in, d.path / "link.json");
  fs::create_hard_link(in, d.path / "hard.json");
  for (const char* out : {"case.json", "link.json", "hard.json"}) {
    const std::string m = message(OutputGuard().input(in).file(d.path / out));
    BOOST_TEST(m.find((d.path / out).string()) != std::string::npos, m);
    BOOST_TEST(m.find(in.string()) != std::string::npos, m);
  }
  // The input named through the link, the output the file itself: the same.
  BOOST_TEST(!message(OutputGuard().input(d.path / "link.json").file(in)).empty());
  BOOST_CHECK_NO_THROW(OutputGuard().input(in).file(d.path / "other.json").check());
  BOOST_CHECK_NO_THROW(OutputGuard().input(in).file(d.path / "new" / "t.json").check());
}

BOOST_AUTO_TEST_CASE(owned_entries_and_owned_folders_are_checked_the_rest_is_not) {
  TempDir d;
  const fs::path out = d.path / "out";
  const fs::path rep = put(out / "report.json", "{}");
  const fs::path in_plots = put(out / "plots" / "case.json", "{}");
  const fs::path beside = put(out / "notes.json", "{}");
  const std::vector<fs::path> owned = {"report.json", "index.html", "plots"};
  BOOST_TEST(!message(OutputGuard().input(rep).folder(out, owned)).empty());
  const std::string m = message(OutputGuard().input(in_plots).folder(out, owned));
  BOOST_TEST(m.find("holds the input") != std::string::npos, m);
  fs::create_symlink(in_plots, d.path / "elsewhere.json");  // through a link: the same
  BOOST_TEST(!message(OutputGuard().input(d.path / "elsewhere.json").folder(out, owned)).empty());
  // Not an owned entry (report DIR reads DIR/report.json and writes its pages beside it).
  BOOST_CHECK_NO_THROW(OutputGuard().input(beside).folder(out, owned).check());
  BOOST_CHECK_NO_THROW(OutputGuard().input(rep).folder(out, {"index.html", "plots"}).check());
  // VALIDATION_RECORD is always one the command may write; the folder itself an input.
  const fs::path stamp = put(out / "VALIDATION_RECORD", "x");
  BOOST_TEST(!message(OutputGuard().input(stamp).folder(out, {})).empty());
  BOOST_TEST(!message(OutputGuard().input(rep).folder(rep, {})).empty());
  BOOST_CHECK_NO_THROW(OutputGuard().input(rep).folder(d.path / "fresh", owned).check());
}

BOOST_AUTO_TEST_CASE(utf8_is_validated_strictly_and_shown_escaped) {
  using platalign::invalid_utf8_at;
  const auto npos = std::string::npos;
  BOOST_TEST(invalid_utf8_at("plain/ascii.json") == npos);
  BOOST_TEST(invalid_utf8_at("caf\xc3\xa9/\xe2\x82\xac/\xf0\x9f\x98\x80") == npos);
  BOOST_TEST(invalid_utf8_at("a\xff") == 1u);
  BOOST_TEST(invalid_utf8_at("a\xc0\xaf") == 1u);          // overlong '/'
  BOOST_TEST(invalid_utf8_at("a\xed\xa0\x80") == 1u);      // a UTF-16 surrogate
  BOOST_TEST(invalid_utf8_at("a\xf4\x90\x80\x80") == 1u);  // beyond U+10FFFF
  BOOST_TEST(invalid_utf8_at("ab\xe2\x82") == 2u);         // cut short
  BOOST_TEST(platalign::utf8_escaped("x\xff/\xc3\xa9\xfe") == "x\\xFF/\xc3\xa9\\xFE");
  TempDir d;
  const fs::path in = put(d.path / "case\xff.json", "{}");
  try {
    OutputGuard().input(in).folder(d.path / "out", {"report.json"}).check();
    BOOST_ERROR("a path that is not UTF-8 accepted");
  } catch (const InputError& e) {
    const std::string m = e.what();
    BOOST_TEST(m.find("case\\xFF.json") != std::string::npos, m);
    BOOST_TEST(m.find("not valid UTF-8") != std::string::npos, m);
  }
  // An output path is never recorded: any bytes.
  const fs::path good = put(d.path / "case.json", "{}");
  BOOST_CHECK_NO_THROW(OutputGuard().input(good).folder(d.path / "out\xff", {"a"}).check());
}
