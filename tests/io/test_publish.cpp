#define BOOST_TEST_MODULE publish
// io/publish: a folder published as one unit, and write_file_atomic
// leaving no temporary behind.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <csignal>
#include <cstdlib>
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

// Owned entries are replaced (or removed when not written this time); everything else is
// left as it was, names that look like scratch (`*.tmp.<digits>`, `.gnuplot-tmp-*`)
// included: a name proves nothing about who made it.
BOOST_AUTO_TEST_CASE(owned_outputs_are_replaced_everything_else_kept) {
  TempDir d;
  const fs::path target = d.path / "out";
  for (const char* f :
       {"a.txt", "b.txt", "plots/p.svg", "plots/.gnuplot-tmp-1-0/x.dat", "a.txt.tmp.4242",
        ".gnuplot-tmp-9/u.dat", "sub/mine.txt", "cmp/keep.svg", "cmp/c.svg"})
    put(target / f, "OLD");
  put(target / "notes.txt", "mine");
  {
    Publication pub(target, {"a.txt", "b.txt", "plots", "cmp/c.svg"});
    put(pub.dir() / "a.txt", "new");
    BOOST_TEST(slurp(target / "b.txt") == "OLD");  // untouched until commit
    pub.commit();
  }
  BOOST_TEST(slurp(target / "a.txt") == "new");
  // b.txt and plots not rewritten: removed; the rest as it was.
  BOOST_TEST(listing(target) == ".gnuplot-tmp-9 a.txt a.txt.tmp.4242 cmp notes.txt sub ");
  BOOST_TEST(listing(target / "cmp") == "keep.svg ");
  BOOST_TEST(slurp(target / "notes.txt") == "mine");
  BOOST_TEST(slurp(target / "a.txt.tmp.4242") == "OLD");
  BOOST_TEST(slurp(target / ".gnuplot-tmp-9" / "u.dat") == "OLD");
  BOOST_TEST(slurp(target / "sub" / "mine.txt") == "OLD");
  BOOST_TEST(listing(d.path) == "out ");  // no staging folder left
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

namespace {

/// A staging folder `.platalign-<token>` in dir with the marker its owner writes.
fs::path staging_folder(const fs::path& dir, const std::string& token, const std::string& boot) {
  const fs::path f = dir / (".platalign-" + token);
  put(f / "new" / "report.json", "half");
  put(f / "owner", "platalign staging folder 1\ntoken " + token + "\nboot_id " + boot +
                       "\nhost elsewhere\npid_namespace 1\npid 999999999\n");
  return f;
}

std::string this_boot() {
  std::ifstream in("/proc/sys/kernel/random/boot_id");
  std::string id;
  std::getline(in, id);
  return id;
}

}  // namespace

// A staging folder is removed only when proven a dead platalign's of this boot: valid
// marker, lock free. Its pid (999999999, beyond any pid_max) proves nothing: a live owner
// in another PID namespace holds the lock; another boot's or host's is never removed.
BOOST_AUTO_TEST_CASE(only_a_dead_owners_staging_is_removed) {
  TempDir d;
  const fs::path target = d.path / "out";
  put(target / "keep.txt", "mine");
  const fs::path dead = staging_folder(target, "00000000000000d1", this_boot());
  const fs::path live = staging_folder(target, "00000000000000a1", this_boot());
  const fs::path other_boot = staging_folder(target, "00000000000000b1", "not-this-boot");
  const fs::path forged = staging_folder(target, "00000000000000f1", this_boot());
  put(forged / "owner", "platalign staging folder 1\ntoken 0000000000000000\n");  // not its name
  put(target / ".platalign-00000000000000e1" / "x", "no marker");
  put(d.path / ".out.platalign-new-999999999-0" / "x", "an old version's: not provably ours");
  // The live owner's lock (flock is per open file: this open stands for another process).
  const int held = ::open((live / "owner").c_str(), O_RDWR);
  BOOST_REQUIRE(held >= 0);
  BOOST_REQUIRE(::flock(held, LOCK_EX) == 0);
  {
    Publication pub(target, {"a"});
    pub.commit();
  }
  ::close(held);
  BOOST_TEST(!fs::exists(dead));
  BOOST_TEST(slurp(live / "new" / "report.json") == "half");
  BOOST_TEST(fs::exists(other_boot / "owner"));
  BOOST_TEST(fs::exists(forged / "owner"));
  BOOST_TEST(fs::exists(target / ".platalign-00000000000000e1" / "x"));
  BOOST_TEST(fs::exists(d.path / ".out.platalign-new-999999999-0" / "x"));
  BOOST_TEST(slurp(target / "keep.txt") == "mine");
}

BOOST_AUTO_TEST_CASE(write_file_atomic_is_not_blocked_by_a_leftover_temporary) {
  TempDir d;
  // What the old scheme (.platalign-<pid>-<counter>.tmp) would name this process's next
  // temporaries, and one looking like the new scheme: all left by a killed run.
  for (int n = 0; n < 512; ++n)
    put(d.path / (".platalign-" + std::to_string(::getpid()) + "-" + std::to_string(n) + ".tmp"),
        "left");
  put(d.path / ".platalign-0123456789abcdef.tmp", "left");
  const std::string before = listing(d.path);
  for (int i = 0; i < 3; ++i)
    BOOST_CHECK_NO_THROW(platalign::write_file_atomic((d.path / "t.json").string(), "{}"));
  BOOST_TEST(slurp(d.path / "t.json") == "{}");
  fs::remove(d.path / "t.json");
  BOOST_TEST(listing(d.path) == before);
  BOOST_TEST(slurp(d.path / ".platalign-0123456789abcdef.tmp") == "left");
}

BOOST_AUTO_TEST_CASE(write_file_atomic_leaves_no_temporary_when_the_rename_fails) {
  TempDir d;
  put(d.path / "report.json" / "x", "a folder in the way");
  BOOST_CHECK_THROW(platalign::write_file_atomic((d.path / "report.json").string(), "{}"),
                    std::exception);
  BOOST_TEST(listing(d.path) == "report.json ");
}

namespace {

/// Every file under dir (relative path: content), folders as "path/".
std::string tree(const fs::path& dir) {
  std::set<std::string> entries;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = e.path().lexically_relative(dir).string();
    entries.insert(e.is_directory() ? rel + "/" : rel + ": " + slurp(e.path()));
  }
  std::string s;
  for (const auto& n : entries) s += n + "\n";
  return s;
}

}  // namespace

// A folder holding VALIDATION_RECORD is refused before anything is created or removed
// (not even a sibling, nor a stale one swept), with a message naming it and --force.
BOOST_AUTO_TEST_CASE(a_validation_record_is_refused_without_force) {
  TempDir d;
  const fs::path target = d.path / "rec";
  put(target / platalign::kValidationRecordFile, "stamp");
  put(target / "a.txt", "OLD");
  put(target / "plots" / "p.svg", "OLD");
  put(d.path / ".rec.platalign-new-999999999-0" / "x", "stale");
  const std::string before = tree(d.path);
  try {
    Publication pub(target, {"a.txt", "plots"});
    BOOST_ERROR("published into a validation record");
  } catch (const platalign::ProtectedOutputError& e) {
    const std::string m = e.what();
    BOOST_TEST(m.find(target.string()) != std::string::npos, m);
    BOOST_TEST(m.find("VALIDATION_RECORD") != std::string::npos, m);
    BOOST_TEST(m.find("--force") != std::string::npos, m);
  }
  BOOST_CHECK_THROW(Publication(target, {"a.txt"}, {false, "record"}),
                    platalign::ProtectedOutputError);  // --record alone is no licence
  BOOST_CHECK_THROW(platalign::check_file_writable(target / "benchmark.json"),
                    platalign::ProtectedOutputError);
  BOOST_TEST(tree(d.path) == before);
  // Bad input (CLI exit 2), like every other output location that must not be written.
  BOOST_CHECK_THROW(Publication(target, {"a.txt"}), platalign::InputError);
  BOOST_TEST(tree(d.path) == before);
}

BOOST_AUTO_TEST_CASE(force_publishes_and_keeps_the_stamp_record_rewrites_it) {
  TempDir d;
  const fs::path target = d.path / "rec";
  put(target / platalign::kValidationRecordFile, "stamp");
  put(target / "a.txt", "OLD");
  {
    Publication pub(target, {"a.txt"}, {true, ""});
    put(pub.dir() / "a.txt", "new");
    pub.commit();
  }
  BOOST_TEST(slurp(target / "a.txt") == "new");
  BOOST_TEST(slurp(target / platalign::kValidationRecordFile) == "stamp");  // still protected
  BOOST_CHECK_THROW(Publication(target, {"a.txt"}), platalign::ProtectedOutputError);
  BOOST_CHECK_NO_THROW(platalign::check_file_writable(target / "benchmark.json", true));
  const std::string text =
      platalign::validation_record_text("platalign 9.9.9 (git abc), command: x");
  {
    Publication pub(target, {"a.txt"}, {true, text});
    BOOST_TEST(slurp(target / platalign::kValidationRecordFile) == "stamp");  // until commit
    pub.commit();
  }
  BOOST_TEST(slurp(target / platalign::kValidationRecordFile) == text);
  BOOST_TEST(!fs::exists(target / "a.txt"));  // owned, not written this time
  // A fresh folder stamped by --record (no --force needed), and then protected.
  const fs::path fresh = d.path / "fresh";
  {
    Publication pub(fresh, {"a.txt"}, {false, text});
    pub.commit();
  }
  BOOST_TEST(slurp(fresh / platalign::kValidationRecordFile) == text);
  BOOST_CHECK_THROW(Publication(fresh, {"a.txt"}), platalign::ProtectedOutputError);
  BOOST_TEST(listing(d.path) == "fresh rec ");
}

BOOST_AUTO_TEST_CASE(the_stamp_says_what_it_is_and_who_wrote_it) {
  const std::string t = platalign::validation_record_text("platalign 9.9.9 (git abc), command: y");
  BOOST_TEST(t.rfind("VALIDATION_RECORD\n", 0) == 0, t);
  BOOST_TEST(t.find("committed validation record") != std::string::npos, t);
  BOOST_TEST(t.find("--force") != std::string::npos, t);
  BOOST_TEST(t.find("written by: platalign 9.9.9 (git abc), command: y\n") != std::string::npos, t);
}

namespace {

/// A --bind mount of `from` at `at`, unmounted (lazily) when it goes out of scope.
struct BindMount {
  fs::path at;
  bool ok = false;
  BindMount(const fs::path& from, const fs::path& where) : at(where) {
    fs::create_directories(at);
    ok = std::system(("mount --bind '" + from.string() + "' '" + at.string() + "'").c_str()) == 0;
  }
  ~BindMount() {
    if (ok) std::system(("umount -l '" + at.string() + "'").c_str());
  }
  BindMount(const BindMount&) = delete;
  BindMount& operator=(const BindMount&) = delete;
};

/// ignore_statx_mount_id(true) for a scope.
struct NoStatxMountId {
  NoStatxMountId() { platalign::testing::ignore_statx_mount_id(true); }
  ~NoStatxMountId() { platalign::testing::ignore_statx_mount_id(false); }
};

}  // namespace

// Without statx's mount id (Linux < 5.8, RHEL 8) a bind mount of the same file system has
// the device of its surroundings: the mount id from name_to_handle_at still tells it, so a
// bind mount inside an owned folder (plots/data bound to the user's data) is refused, not
// emptied with the old plots/.
BOOST_AUTO_TEST_CASE(a_same_filesystem_bind_mount_is_told_without_statx_mount_id) {
  if (::geteuid() != 0) {
    BOOST_TEST_MESSAGE("not root: bind mount test skipped");
    return;
  }
  TempDir d;
  put(d.path / "src" / "data.txt", "the user's data");
  put(d.path / "out" / "report.json", "old");
  BindMount bind(d.path / "src", d.path / "out" / "plots" / "data");
  if (!bind.ok) {
    BOOST_TEST_MESSAGE("mount --bind not permitted: skipped");
    return;
  }
  const NoStatxMountId no_mnt_id;
  bool refused = false;
  try {
    Publication pub(d.path / "out", {"report.json", "plots"});
    put(pub.dir() / "report.json", "new");
    put(pub.dir() / "plots" / "a.svg", "svg");
    pub.commit();
  } catch (const OutputError& e) {
    refused = std::string(e.what()).find("mount point") != std::string::npos;
  }
  BOOST_TEST(refused);
  BOOST_TEST(slurp(d.path / "src" / "data.txt") == "the user's data");
  BOOST_TEST(slurp(d.path / "out" / "plots" / "data" / "data.txt") == "the user's data");
  BOOST_TEST(slurp(d.path / "out" / "report.json") == "old");
}

// Without RENAME_NOREPLACE (forced) a new folder and new entries of an existing one are
// still published (a folder over an empty one made for it, a file by link and unlink), a
// target that appeared since construction is published into, not replaced.
BOOST_AUTO_TEST_CASE(publishing_works_without_rename_noreplace) {
  struct NoNoreplace {
    NoNoreplace() { platalign::testing::no_rename_noreplace(true); }
    ~NoNoreplace() { platalign::testing::no_rename_noreplace(false); }
  } const forced;
  TempDir d;
  {
    Publication pub(d.path / "new", {"report.json", "plots"});
    put(pub.dir() / "report.json", "1");
    put(pub.dir() / "plots" / "a.svg", "a");
    pub.commit();
  }
  BOOST_TEST(listing(d.path) == "new ");
  BOOST_TEST(listing(d.path / "new") == "plots report.json ");
  fs::remove_all(d.path / "new" / "plots");
  fs::remove(d.path / "new" / "report.json");
  {
    Publication pub(d.path / "new", {"report.json", "plots"});
    put(pub.dir() / "report.json", "2");
    put(pub.dir() / "plots" / "b.svg", "b");
    pub.commit();
  }
  BOOST_TEST(listing(d.path / "new") == "plots report.json ");
  BOOST_TEST(slurp(d.path / "new" / "report.json") == "2");
  BOOST_TEST(slurp(d.path / "new" / "plots" / "b.svg") == "b");
  {
    Publication pub(d.path / "late", {"report.json"});
    put(d.path / "late" / "mine.txt", "the user's");  // appears before the commit
    put(pub.dir() / "report.json", "3");
    pub.commit();
  }
  BOOST_TEST(listing(d.path / "late") == "mine.txt report.json ");
  BOOST_TEST(slurp(d.path / "late" / "mine.txt") == "the user's");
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
