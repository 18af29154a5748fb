#define BOOST_TEST_MODULE publish
// io/publish: a folder published as one unit, and write_file_atomic
// leaving no temporary behind.
#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "io/files.hpp"
#include "io/publish.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using platalign::Interrupted;
using platalign::OutputError;
using platalign::Publication;
using platalign::test::slurp;
using platalign::test::TempDir;

namespace {

void put(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

/// Names in dir (not recursive), sorted.
std::string listing(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  std::string s;
  for (const auto& n : names) s += n + " ";
  return s;
}

}  // namespace

BOOST_AUTO_TEST_CASE(a_new_folder_appears_only_at_commit) {
  TempDir d;
  const fs::path target = d.path / "out";
  {
    Publication pub(target, {"a.txt"});
    put(pub.dir() / "a.txt", "new");
    BOOST_TEST(!fs::exists(target));
    BOOST_TEST(pub.published(pub.dir() / "a.txt") == fs::weakly_canonical(target) / "a.txt");
    pub.commit();
  }
  BOOST_TEST(slurp(target / "a.txt") == "new");
  BOOST_TEST(listing(d.path) == "out ");
}

BOOST_AUTO_TEST_CASE(owned_outputs_are_replaced_others_kept_scratch_dropped) {
  TempDir d;
  const fs::path target = d.path / "out";
  for (const char* f : {"a.txt", "b.txt", "plots/p.svg", "plots/.gnuplot-tmp-1-0/x.dat",
                        "a.txt.tmp.4242", "sub/mine.txt", "cmp/keep.svg", "cmp/c.svg"})
    put(target / f, "OLD");
  put(target / "notes.txt", "mine");
  {
    Publication pub(target, {"a.txt", "b.txt", "plots", "cmp/c.svg"});
    put(pub.dir() / "a.txt", "new");
    BOOST_TEST(slurp(target / "b.txt") == "OLD");  // untouched until commit
    pub.commit();
  }
  BOOST_TEST(slurp(target / "a.txt") == "new");
  BOOST_TEST(listing(target) == "a.txt cmp notes.txt sub ");  // b.txt and plots not rewritten
  BOOST_TEST(listing(target / "cmp") == "keep.svg ");
  BOOST_TEST(slurp(target / "notes.txt") == "mine");
  BOOST_TEST(slurp(target / "sub" / "mine.txt") == "OLD");
  BOOST_TEST(listing(d.path) == "out ");  // no sibling left
}

BOOST_AUTO_TEST_CASE(without_commit_nothing_changes_and_nothing_is_left) {
  TempDir d;
  const fs::path target = d.path / "out";
  put(target / "a.txt", "OLD");
  {
    Publication pub(target, {"a.txt"});
    put(pub.dir() / "a.txt", "new");
  }
  BOOST_TEST(slurp(target / "a.txt") == "OLD");
  BOOST_TEST(listing(d.path) == "out ");
  { Publication pub(d.path / "fresh", {"a.txt"}); }
  BOOST_TEST(listing(d.path) == "out ");
}

BOOST_AUTO_TEST_CASE(a_location_that_cannot_be_written_is_refused_up_front) {
  TempDir d;
  put(d.path / "file", "x");
  BOOST_CHECK_THROW(Publication(d.path / "file", {"a"}), OutputError);
  BOOST_CHECK_THROW(Publication(d.path / "file" / "sub", {"a"}), OutputError);
  BOOST_CHECK_THROW(Publication(fs::current_path(), {"a"}), OutputError);
  BOOST_CHECK_THROW(Publication(".", {"a"}), OutputError);
  BOOST_CHECK_THROW(Publication("/", {"a"}), OutputError);
  BOOST_CHECK_THROW(platalign::check_file_writable(d.path / "file" / "t.json"), OutputError);
  BOOST_CHECK_NO_THROW(platalign::check_file_writable(d.path / "new" / "t.json"));
  BOOST_TEST(listing(d.path) == "file new ");
  BOOST_TEST(fs::is_empty(d.path / "new"));
}

BOOST_AUTO_TEST_CASE(siblings_of_a_killed_process_are_removed) {
  TempDir d;
  const fs::path stale = d.path / ".out.platalign-new-999999999-0";  // beyond any pid_max
  put(stale / "report.json", "half");
  const fs::path live = d.path / (".out.platalign-new-" + std::to_string(::getppid()) + "-0");
  put(live / "report.json", "a live process's");
  {
    Publication pub(d.path / "out", {"a"});
    pub.commit();
  }
  BOOST_TEST(!fs::exists(stale));
  BOOST_TEST(fs::exists(live));
}

BOOST_AUTO_TEST_CASE(write_file_atomic_leaves_no_temporary_when_the_rename_fails) {
  TempDir d;
  put(d.path / "report.json" / "x", "a folder in the way");
  BOOST_CHECK_THROW(platalign::write_file_atomic((d.path / "report.json").string(), "{}"),
                    std::exception);
  BOOST_TEST(listing(d.path) == "report.json ");
}

// Last: the interrupt flag stays set for the rest of the process.
BOOST_AUTO_TEST_CASE(an_interrupt_publishes_nothing) {
  TempDir d;
  const fs::path target = d.path / "out";
  put(target / "a.txt", "OLD");
  platalign::install_interrupt_handlers();
  BOOST_TEST(platalign::interrupt_signal() == 0);
  {
    Publication pub(target, {"a.txt"});
    put(pub.dir() / "a.txt", "new");
    BOOST_REQUIRE(std::raise(SIGTERM) == 0);  // recorded, not fatal
    BOOST_TEST(platalign::interrupt_signal() == SIGTERM);
    try {
      pub.commit();
      BOOST_ERROR("published after SIGTERM");
    } catch (const Interrupted& e) {
      BOOST_TEST(e.signal() == SIGTERM);
    }
  }
  BOOST_TEST(slurp(target / "a.txt") == "OLD");
  BOOST_TEST(listing(d.path) == "out ");
  BOOST_CHECK_THROW(platalign::write_file_atomic((d.path / "b.txt").string(), "x"), Interrupted);
  BOOST_TEST(!fs::exists(d.path / "b.txt"));
}
