#define BOOST_TEST_MODULE robustness_outputs
// The output folder and output files, tried as a careless or hostile user would (issue 33,
// points 1, 2 and 5): publishing removes only what the process made (mount points inside the
// output folder, user entries named like scratch, a live run's staging folder of another PID
// namespace all survive), an output folder that is a mount point works, an output never
// replaces an input (through a symlink or a hard link too), no output folder is created for
// bad input, a full disk is named, a 250-byte output name works, and a path that is not
// UTF-8 is refused before the work. The tests that mount or unshare need root and skip
// with a message otherwise.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "support/run_cli.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using platalign::test::CliResult;
using platalign::test::run_cli;
using platalign::test::run_shell;
using platalign::test::slurp;
using platalign::test::TempDir;

namespace {

/// A tiny case: 8 runs of 40 s (10 s coarse).
json tiny_case() {
  return {{"name", "outputs_tiny"},
          {"site", {{"latitude_deg", 28.2}, {"longitude_deg", 112.9}}},
          {"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 40.0}}},
          {"claims", json::array()},
          {"monte_carlo", {{"seed", 3}, {"runs", 8}}}};
}

void put(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
}

/// Shell-quoted (single quotes) for run_cli's command line.
std::string q(const fs::path& p) {
  std::string s = "'";
  for (const char ch : p.string()) s += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return s + "'";
}

/// Mounting needs root (and a kernel that lets us): a message and false otherwise.
bool can_mount() {
  if (::geteuid() != 0) {
    BOOST_TEST_MESSAGE("not root: mount test skipped");
    return false;
  }
  TempDir d;
  const CliResult r =
      run_shell("mount -t tmpfs -o size=64k tmpfs " + q(d.path) + " && umount " + q(d.path));
  if (r.status != 0) BOOST_TEST_MESSAGE("mount not permitted here (" << r.output << "): skipped");
  return r.status == 0;
}

/// A mount (tmpfs, or --bind of a folder) unmounted (lazily) when it goes out of scope:
/// declared after the TempDir holding it, so it is gone before the folder is removed.
struct Mount {
  fs::path at;
  bool ok = false;
  Mount(const fs::path& where, const std::string& how) : at(where) {
    fs::create_directories(at);
    const CliResult r = run_shell("mount " + how + " " + q(at));
    ok = r.status == 0;
    BOOST_REQUIRE_MESSAGE(ok, "mount " << how << " " << at << ": " << r.output);
  }
  ~Mount() {
    if (ok) run_shell("umount -l " + q(at));
  }
  Mount(const Mount&) = delete;
  Mount& operator=(const Mount&) = delete;
};

/// Every file under dir (relative path: content), folders as "path/", symlinks as "-> x".
std::string tree(const fs::path& dir) {
  std::vector<std::string> rows;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator();
       ++it) {
    const std::string rel = it->path().lexically_relative(dir).string();
    if (it->is_symlink())
      rows.push_back(rel + " -> " + fs::read_symlink(it->path()).string());
    else if (it->is_directory())
      rows.push_back(rel + "/");
    else
      rows.push_back(rel + ": " + slurp(it->path()));
  }
  std::sort(rows.begin(), rows.end());
  std::string s;
  for (const auto& r : rows) s += r + "\n";
  return s;
}

std::string bytes_of(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// No staging folder or temporary of platalign left in dir (not recursive).
void expect_no_staging(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    BOOST_TEST(e.path().filename().string().rfind(".platalign-", 0) != 0,
               "left behind: " << e.path());
}

}  // namespace

// ---------------------------------------------------------------------------------------
// 1. Publishing deletes only what this process created.

// A tmpfs mounted inside the output folder keeps its contents (the old publisher copied it
// into the new folder, then removed the old folder recursively, into the mount); a mount at
// an owned path (plots/) is refused before the work with its contents intact.
BOOST_AUTO_TEST_CASE(a_mount_point_inside_the_output_folder_survives) {
  if (!can_mount()) return;
  TempDir d;
  const std::string file = d.write("case.json", tiny_case().dump());
  const fs::path out = d.path / "out";
  put(out / "notes.txt", "mine\n");
  Mount data(out / "data", "-t tmpfs -o size=1m tmpfs");
  put(out / "data" / "volume.txt", "the user's volume\n");
  put(out / "data" / "sub" / "deep.txt", "deep\n");
  const std::string before = tree(out / "data");
  for (int i = 0; i < 2; ++i) {  // into a folder without, then with, earlier outputs
    const CliResult r = run_cli("run " + q(file) + " --quiet --out " + q(out));
    BOOST_TEST(r.status == 0, r.output);
    BOOST_TEST(tree(out / "data") == before);
    BOOST_TEST(slurp(out / "notes.txt") == "mine\n");
    BOOST_TEST(fs::exists(out / "report.json"));
  }
  const CliResult no_html = run_cli("run " + q(file) + " --quiet --no-html --out " + q(out));
  BOOST_TEST(no_html.status == 0, no_html.output);
  BOOST_TEST(tree(out / "data") == before);
  expect_no_staging(out);
  // A mount where an owned output goes: refused before the work, nothing changed.
  const fs::path out2 = d.path / "out2";
  Mount plots(out2 / "plots", "-t tmpfs -o size=1m tmpfs");
  put(out2 / "plots" / "mine.svg", "the user's\n");
  const CliResult r = run_cli("run " + q(file) + " --out " + q(out2));
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(r.output.find("mount point") != std::string::npos, r.output);
  BOOST_TEST(r.output.find((out2 / "plots").string()) != std::string::npos, r.output);
  BOOST_TEST(r.output.find("runs/s") == std::string::npos, "the Monte Carlo ran: " << r.output);
  BOOST_TEST(slurp(out2 / "plots" / "mine.svg") == "the user's\n");
  expect_no_staging(out2);
}

// The container case, `-v host:/out --out /out`: the output folder itself a mount point
// (a tmpfs, and a bind mount of another folder) is published into (the old publisher
// renamed the folder itself: EBUSY after the whole Monte Carlo).
BOOST_AUTO_TEST_CASE(an_output_folder_that_is_a_mount_point_works) {
  if (!can_mount()) return;
  TempDir d;
  const std::string file = d.write("case.json", tiny_case().dump());
  const fs::path host = d.path / "host";
  put(host / "theirs.txt", "theirs\n");
  Mount tmpfs(d.path / "tmpfs_out", "-t tmpfs -o size=4m tmpfs");
  Mount bind(d.path / "bind_out", "--bind " + q(host));
  for (const fs::path& out : {tmpfs.at, bind.at}) {
    put(out / "user.txt", "mine\n");
    for (const char* extra : {"", " --no-html"}) {
      const CliResult r = run_cli("run " + q(file) + " --quiet --out " + q(out) + extra);
      BOOST_TEST(r.status == 0, out << ": " << r.output);
      BOOST_TEST(fs::exists(out / "report.json"), out);
      BOOST_TEST(slurp(out / "user.txt") == "mine\n");
      expect_no_staging(out);
    }
    BOOST_TEST(!fs::exists(out / "index.html"));  // not written by the last run: removed
  }
  BOOST_TEST(slurp(host / "theirs.txt") == "theirs\n");
  BOOST_TEST(fs::exists(host / "report.json"));  // through the bind mount
}

namespace {

std::string this_boot() {
  std::ifstream in("/proc/sys/kernel/random/boot_id");
  std::string id;
  std::getline(in, id);
  return id;
}

/// `unshare -p -f --kill-child --mount-proc flock -x FILE sleep 60` in the background: a live
/// process of another PID namespace holding FILE's lock (until this object kills it). Waits
/// until the lock is taken.
struct LockHolder {
  pid_t pid = -1;
  fs::path file;
  explicit LockHolder(const fs::path& f) : file(f) {
    pid = ::fork();
    if (pid == 0) {
      const int null = ::open("/dev/null", O_RDWR);  // not the test's pipes
      ::dup2(null, STDOUT_FILENO);
      ::dup2(null, STDERR_FILENO);
      ::execlp("unshare", "unshare", "-p", "-f", "--kill-child", "--mount-proc", "flock", "-x",
               file.c_str(), "sleep", "60", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    for (int i = 0; i < 500; ++i) {  // until our own try to lock fails: it is held
      const int fd = ::open(file.c_str(), O_RDONLY);
      const bool held = fd >= 0 && ::flock(fd, LOCK_EX | LOCK_NB) != 0;
      if (fd >= 0) ::close(fd);
      if (held) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    BOOST_FAIL("the lock holder in another PID namespace did not take the lock");
  }
  ~LockHolder() {
    if (pid > 0) {
      ::kill(pid, SIGKILL);  // --kill-child: its child (PID 1 there) and the namespace go too
      ::waitpid(pid, nullptr, 0);
      for (int i = 0; i < 500; ++i) {  // until the lock is free
        const int fd = ::open(file.c_str(), O_RDONLY);
        const bool free = fd >= 0 && ::flock(fd, LOCK_EX | LOCK_NB) == 0;
        if (fd >= 0) ::close(fd);
        if (free) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
  }
};

bool can_unshare() {
  if (::geteuid() != 0) {
    BOOST_TEST_MESSAGE("not root: PID namespace test skipped");
    return false;
  }
  const CliResult r = run_shell("unshare -p -f --mount-proc true");
  if (r.status != 0) BOOST_TEST_MESSAGE("unshare not permitted (" << r.output << "): skipped");
  return r.status == 0;
}

}  // namespace

// A live run's staging folder, seen from another PID namespace: its pid (999999999) does not
// exist here (kill gives ESRCH), but its owner, alive in another namespace, holds the lock.
// Under the old naming (`.out.platalign-new-<pid>-<n>` beside OUT) and the marker of today's
// (`.platalign-<token>/owner` inside OUT), it survives a publication into the same folder.
BOOST_AUTO_TEST_CASE(a_live_staging_folder_of_another_pid_namespace_is_kept) {
  if (!can_unshare()) return;
  TempDir d;
  const std::string file = d.write("case.json", tiny_case().dump());
  const fs::path out = d.path / "out";
  put(out / "report.json", "an earlier run's\n");
  const fs::path old_style = d.path / ".out.platalign-new-999999999-0";
  put(old_style / "report.json", "a live run's outputs\n");
  put(old_style / "owner", "");
  const std::string token = "0123456789abcdef";
  const fs::path staging = out / (".platalign-" + token);
  put(staging / "new" / "report.json", "a live run's outputs\n");
  put(staging / "owner", "platalign staging folder 1\ntoken " + token + "\nboot_id " + this_boot() +
                             "\nhost elsewhere\npid_namespace 1\npid 999999999\n");
  {
    LockHolder a(old_style / "owner"), b(staging / "owner");
    const CliResult r = run_cli("run " + q(file) + " --quiet --no-html --out " + q(out));
    BOOST_TEST(r.status == 0, r.output);
    BOOST_TEST(slurp(old_style / "report.json") == "a live run's outputs\n");
    BOOST_TEST(slurp(staging / "new" / "report.json") == "a live run's outputs\n");
  }
  // Its owner gone (the lock free, same boot): the next publication removes it.
  const CliResult r = run_cli("run " + q(file) + " --quiet --no-html --out " + q(out));
  BOOST_TEST(r.status == 0, r.output);
  BOOST_TEST(!fs::exists(staging));
}

// User entries whose names merely look like scratch (`*.tmp.<digits>`, `.gnuplot-tmp-*`),
// files and folders, are the user's: kept as they were.
BOOST_AUTO_TEST_CASE(user_entries_named_like_scratch_survive) {
  TempDir d;
  const std::string file = d.write("case.json", tiny_case().dump());
  const fs::path out = d.path / "out";
  put(out / "a.tmp.123", "file\n");
  put(out / "b.tmp.124" / "x.txt", "folder\n");
  put(out / ".gnuplot-tmp-x", "file\n");
  put(out / ".gnuplot-tmp-y" / "x.dat", "folder\n");
  put(out / "report.json.tmp.4242", "mine\n");
  const std::string before = tree(out);
  for (const char* extra : {"", " --no-html"}) {
    const CliResult r = run_cli("run " + q(file) + " --quiet --out " + q(out) + extra);
    BOOST_TEST(r.status == 0, r.output);
    for (const auto& e : fs::directory_iterator(out)) {
      const std::string n = e.path().filename().string();
      if (n == "report.json" || n == "index.html" || n == "report.md" || n == "plots") continue;
      BOOST_TEST(before.find(n) != std::string::npos, "new entry " << n);
    }
    for (const char* f : {"a.tmp.123", "b.tmp.124/x.txt", ".gnuplot-tmp-x", ".gnuplot-tmp-y/x.dat",
                          "report.json.tmp.4242"})
      BOOST_TEST(fs::exists(out / f), f << " removed");
  }
  BOOST_TEST(slurp(out / "b.tmp.124" / "x.txt") == "folder\n");
  BOOST_TEST(slurp(out / ".gnuplot-tmp-y" / "x.dat") == "folder\n");
}

// ---------------------------------------------------------------------------------------
// 2. An output never overwrites an input.

namespace {

/// `platalign <args>` must be refused (exit 2) naming `input`, with `input` unchanged.
void expect_refused(const std::string& args, const fs::path& input) {
  const std::string bytes = bytes_of(input);
  const CliResult r = run_cli(args);
  BOOST_TEST(r.status == 2, args << ": exit " << r.status << ": " << r.output);
  BOOST_TEST(r.output.find("never replaces an input") != std::string::npos, args << r.output);
  BOOST_TEST(r.output.find(input.filename().string()) != std::string::npos, args << r.output);
  BOOST_TEST(bytes_of(input) == bytes, args << ": the input changed");
}

}  // namespace

BOOST_AUTO_TEST_CASE(an_output_never_replaces_an_input) {
  TempDir d;
  const fs::path c = d.write("case.json", tiny_case().dump());
  fs::create_symlink(c, d.path / "link.json");
  fs::create_hard_link(c, d.path / "hard.json");
  for (const char* out : {"case.json", "link.json", "hard.json"}) {
    expect_refused("export-trace " + q(c) + " --out " + q(d.path / out), c);
    expect_refused("bench " + q(c) + " --runs 10 --pairs 1 --out " + q(d.path / out), c);
    expect_refused("run " + q(c) + " --quiet --out " + q(d.path / out), c);
  }
  // align DIR/history.csv --out DIR: the recording is an owned output of align.
  const fs::path al = d.path / "al";
  const CliResult ex = run_cli("export-trace " + q(c) + " --out " + q(al / "history.csv"));
  BOOST_REQUIRE_MESSAGE(ex.status == 0, ex.output);
  expect_refused("align " + q(al / "history.csv") + " --case " + q(c) + " --out " + q(al),
                 al / "history.csv");
  fs::create_symlink(al / "history.csv", d.path / "rec.json");
  expect_refused("align " + q(d.path / "rec.json") + " --case " + q(c) + " --out " + q(al),
                 al / "history.csv");
  // run DIR/report.json --out DIR (a case named report.json), and a case inside the plots/
  // folder that run replaces whole.
  const fs::path rd = d.path / "rd";
  put(rd / "report.json", tiny_case().dump());
  expect_refused("run " + q(rd / "report.json") + " --quiet --out " + q(rd), rd / "report.json");
  put(rd / "plots" / "case.json", tiny_case().dump());
  expect_refused("run " + q(rd / "plots" / "case.json") + " --quiet --out " + q(rd),
                 rd / "plots" / "case.json");
  fs::create_symlink(rd / "plots" / "case.json", d.path / "elsewhere.json");
  expect_refused("run " + q(d.path / "elsewhere.json") + " --quiet --out " + q(rd),
                 d.path / "elsewhere.json");  // a link to rd/plots/case.json
  // report DIR reads DIR/report.json and writes beside it: not a conflict.
  const fs::path rep = d.path / "rep";
  BOOST_REQUIRE(run_cli("run " + q(c) + " --quiet --no-html --out " + q(rep)).status == 0);
  const CliResult r = run_cli("report " + q(rep) + " --no-plots");
  BOOST_TEST(r.status == 0, r.output);
}

// ---------------------------------------------------------------------------------------
// 5. Output paths: nothing created for bad input, a full disk named, long and non-UTF-8
// names.

BOOST_AUTO_TEST_CASE(no_output_folder_is_created_when_the_input_is_bad) {
  TempDir d;
  const fs::path c = d.write("case.json", tiny_case().dump());
  const fs::path rec = d.write("bad.csv", "t_s,this is not a recording\n1,2\n");
  const fs::path out = d.path / "new" / "sub" / "out";
  const CliResult a = run_cli("align " + q(rec) + " --case " + q(c) + " --out " + q(out));
  BOOST_TEST(a.status == 2, a.output);
  BOOST_TEST(a.output.find("bad.csv") != std::string::npos, a.output);
  const fs::path bad_case = d.write("bad_case.json", R"({"name": "x", "timing": 5})");
  for (const std::string& cmd :
       {"run " + q(bad_case), "run-one " + q(bad_case), "export-trace " + q(bad_case),
        "align " + q(rec) + " --case " + q(bad_case)}) {
    const CliResult r =
        run_cli(cmd + " --out " + q(cmd.rfind("export", 0) == 0 ? out / "t.json" : out));
    BOOST_TEST(r.status == 2, cmd << ": " << r.output);
  }
  BOOST_TEST(!fs::exists(d.path / "new"), "an output folder was created for bad input");
}

BOOST_AUTO_TEST_CASE(a_full_disk_is_named_and_nothing_half_written_is_left) {
  if (!can_mount()) return;
  TempDir d;
  const std::string file = d.write("case.json", tiny_case().dump());
  Mount small(d.path / "small", "-t tmpfs -o size=64k tmpfs");
  for (const fs::path& out : {small.at / "new", small.at}) {  // a new folder, the mount itself
    const CliResult r = run_cli("run " + q(file) + " --quiet --out " + q(out));
    BOOST_TEST(r.status == 2, r.output);
    BOOST_TEST(r.output.find("No space left on device (ENOSPC)") != std::string::npos, r.output);
    BOOST_TEST(r.output.find((out / "report.json").string()) != std::string::npos, r.output);
    BOOST_TEST(fs::is_empty(small.at), tree(small.at));
  }
  const CliResult t = run_cli("export-trace " + q(file) + " --out " + q(small.at / "t.json"));
  BOOST_TEST(t.status == 2, t.output);
  BOOST_TEST(t.output.find("ENOSPC") != std::string::npos, t.output);
  BOOST_TEST(t.output.find((small.at / "t.json").string()) != std::string::npos, t.output);
  BOOST_TEST(fs::is_empty(small.at), tree(small.at));
}

BOOST_AUTO_TEST_CASE(a_250_character_output_name_works) {
  TempDir d;
  const std::string file = d.write("case.json", tiny_case().dump());
  const std::string name(250, 'n');
  const CliResult r = run_cli("run " + q(file) + " --quiet --out " + q(d.path / name));
  BOOST_TEST(r.status == 0, r.output);
  BOOST_TEST(fs::exists(d.path / name / "report.json"));
  const CliResult again =
      run_cli("run " + q(file) + " --quiet --no-html --out " + q(d.path / name));
  BOOST_TEST(again.status == 0, again.output);
  const std::string trace = std::string(250, 't') + ".json";  // 255 bytes: NAME_MAX
  const CliResult t = run_cli("export-trace " + q(file) + " --out " + q(d.path / trace));
  BOOST_TEST(t.status == 0, t.output);
  BOOST_TEST(fs::exists(d.path / trace));
  expect_no_staging(d.path);
}

// A case or recording path that is not UTF-8 (byte 0xFF) is refused up front: it goes into
// the JSON documents (the old code crashed after the whole run dumping it). An output path
// is never recorded: any bytes work, end to end.
BOOST_AUTO_TEST_CASE(a_path_that_is_not_utf8) {
  TempDir d;
  const fs::path bad_case = d.write("case\xff.json", tiny_case().dump());
  const fs::path good_case = d.write("case.json", tiny_case().dump());
  const fs::path out = d.path / "out";
  auto expect = [&](const std::string& args, const char* what) {
    const CliResult r = run_cli(args);
    BOOST_TEST(r.status == 2, what << ": exit " << r.status << ": " << r.output);
    BOOST_TEST(r.output.find("not valid UTF-8") != std::string::npos, what << ": " << r.output);
    BOOST_TEST(r.output.find("\\xFF") != std::string::npos, what << ": " << r.output);
    BOOST_TEST(r.output.find("internal error") == std::string::npos, what << ": " << r.output);
  };
  expect("run " + q(bad_case) + " --quiet --out " + q(out), "case path");
  expect("run-one " + q(bad_case) + " --out " + q(out), "case path (run-one)");
  const fs::path rec = d.path / "rec\xff.json";
  BOOST_REQUIRE(run_cli("export-trace " + q(good_case) + " --out " + q(rec)).status == 0);
  expect("align " + q(rec) + " --case " + q(good_case) + " --out " + q(out), "recording path");
  BOOST_TEST(!fs::exists(out));
  // Output paths: a folder and a file.
  const fs::path odd = d.path / "out\xff";
  const CliResult r = run_cli("run " + q(good_case) + " --quiet --out " + q(odd));
  BOOST_TEST(r.status == 0, r.output);
  BOOST_TEST(fs::exists(odd / "report.json"));
  BOOST_TEST(fs::exists(odd / "index.html"));
  const CliResult again = run_cli("run " + q(good_case) + " --quiet --no-html --out " + q(odd));
  BOOST_TEST(again.status == 0, again.output);
  BOOST_TEST(fs::exists(rec));
  expect_no_staging(d.path);
}

// A leftover temporary of a killed run (the old name `.platalign-<pid>-<counter>.tmp` repeats
// in every container: pid 1, counter 0) does not stop later writes into the folder, and is
// left as it is. platalign runs as pid 1 of a new PID namespace, as in a container.
BOOST_AUTO_TEST_CASE(a_leftover_temporary_does_not_block_later_writes) {
  if (!can_unshare()) return;
  TempDir d;
  const std::string file = d.write("case.json", tiny_case().dump());
  const fs::path out = d.path / "out";
  put(out / ".platalign-1-0.tmp", "old scheme");
  put(out / ".platalign-0123456789abcdef.tmp", "new scheme");
  for (int i = 0; i < 2; ++i) {
    const CliResult r = run_shell("unshare -p -f --mount-proc " + platalign::test::cli_path() +
                                  " export-trace " + q(file) + " --out " + q(out / "t.json"));
    BOOST_TEST(r.status == 0, r.output);
    BOOST_TEST(fs::exists(out / "t.json"));
  }
  BOOST_TEST(slurp(out / ".platalign-1-0.tmp") == "old scheme");
  BOOST_TEST(slurp(out / ".platalign-0123456789abcdef.tmp") == "new scheme");
}

// A bind mount of a folder of the same file system (same st_dev: only the mount id tells it)
// inside an existing output folder's plots/ is refused before the work, naming the mount;
// the bound folder's contents are intact.
BOOST_AUTO_TEST_CASE(a_same_filesystem_bind_mount_inside_plots_survives) {
  if (!can_mount()) return;
  TempDir d;
  const std::string file = d.write("case.json", tiny_case().dump());
  const fs::path out = d.path / "out";
  BOOST_REQUIRE(run_cli("run " + q(file) + " --quiet --out " + q(out)).status == 0);
  BOOST_REQUIRE(fs::is_directory(out / "plots"));
  put(d.path / "src" / "data.txt", "the user's data\n");
  Mount bind(out / "plots" / "data", "--bind " + q(d.path / "src"));
  const CliResult r = run_cli("run " + q(file) + " --out " + q(out));
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(r.output.find((out / "plots" / "data").string()) != std::string::npos, r.output);
  BOOST_TEST(r.output.find("runs/s") == std::string::npos, "the Monte Carlo ran: " << r.output);
  BOOST_TEST(slurp(d.path / "src" / "data.txt") == "the user's data\n");
  BOOST_TEST(slurp(out / "plots" / "data" / "data.txt") == "the user's data\n");
  expect_no_staging(out);
}

// merge with --out a shard's folder (the shard at an owned path) or a shard file itself is
// refused, exit 2, before the merge: a sweep's shards of an edited study (which the merge
// would refuse for its fingerprint) are refused for the output, not for the study.
BOOST_AUTO_TEST_CASE(merge_never_replaces_a_shard_and_refuses_before_the_merge) {
  TempDir d;
  const std::string file = d.write("case.json", tiny_case().dump());
  const fs::path out = d.path / "out", p0 = out / "report.json", p1 = d.path / "p1";
  for (const auto& [i, p] : {std::pair{0, p0}, std::pair{1, p1}})
    BOOST_REQUIRE(
        run_cli("run " + q(file) + " --quiet --shard " + std::to_string(i) + "/2 --out " + q(p))
            .status == 0);
  const std::string b0 = bytes_of(p0), b1 = bytes_of(p1);
  for (const fs::path& target : {out, p0, p1}) {
    const CliResult r = run_cli("merge " + q(p0) + " " + q(p1) + " --quiet --out " + q(target));
    BOOST_TEST(r.status == 2, target << ": " << r.output);
    BOOST_TEST(r.output.find("never replaces an input") != std::string::npos, r.output);
  }
  BOOST_TEST(bytes_of(p0) == b0);
  BOOST_TEST(bytes_of(p1) == b1);
  BOOST_TEST(tree(out) == "report.json: " + b0 + "\n");
  // A sweep.
  d.write("study.json", R"({"schema": "platalign-study/1", "name": "merge-guard",
      "base_case": "case.json", "axes": [{"key": "/coarse/solver", "values": ["paper", "triad"]}],
      "combine": "grid", "runs": 8})");
  const fs::path s0 = d.path / "s0", s1 = d.path / "s1";
  for (const auto& [i, p] : {std::pair{0, s0}, std::pair{1, s1}})
    BOOST_REQUIRE(run_cli("sweep " + q(d.path / "study.json") + " --quiet --shard " +
                          std::to_string(i) + "/2 --out " + q(p))
                      .status == 0);
  d.write("study.json", R"({"schema": "platalign-study/1", "name": "merge-guard",
      "base_case": "case.json", "axes": [{"key": "/coarse/solver", "values": ["paper", "triad"]}],
      "combine": "grid", "runs": 16})");
  const std::string c0 = bytes_of(s0);
  const CliResult r = run_cli("merge " + q(s0) + " " + q(s1) + " --quiet --out " + q(s0));
  BOOST_TEST(r.status == 2, r.output);
  BOOST_TEST(r.output.find("never replaces an input") != std::string::npos, r.output);
  BOOST_TEST(r.output.find("study_fingerprint") == std::string::npos, "merged first: " << r.output);
  BOOST_TEST(bytes_of(s0) == c0);
}
