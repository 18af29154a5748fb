#include "io/publish.hpp"

#include <dirent.h>
#include <fcntl.h>  // AT_FDCWD, openat, statx
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>  // renameat2, RENAME_EXCHANGE (glibc >= 2.28)
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <system_error>
#include <utility>

#include "io/files.hpp"
#include "io/random_token.hpp"

namespace platalign {

namespace fs = std::filesystem;

namespace {

// Lock-free, hence safe to store from a signal handler and to read from any thread.
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

std::atomic<void (*)(int)> g_note{nullptr};
static_assert(std::atomic<void (*)(int)>::is_always_lock_free);

void record_signal(int signal) {
  g_signal.store(signal, std::memory_order_relaxed);
  if (void (*note)(int) = g_note.load(std::memory_order_relaxed)) note(signal);
}

std::string signal_name(int signal) {
  if (signal == SIGINT) return "SIGINT";
  if (signal == SIGTERM) return "SIGTERM";
  return "signal " + std::to_string(signal);
}

constexpr const char* kStagingPrefix = ".platalign-";  // + kTokenChars hex digits
constexpr std::size_t kTokenChars = 16;
constexpr const char* kMarkerName = "owner";
constexpr const char* kMarkerMagic = "platalign staging folder 1";

/// A file descriptor closed on scope exit.
struct Fd {
  int fd = -1;
  Fd() = default;
  explicit Fd(int f) : fd(f) {}
  Fd(Fd&& o) noexcept : fd(std::exchange(o.fd, -1)) {}
  Fd& operator=(Fd&& o) noexcept {
    if (this != &o) {
      reset();
      fd = std::exchange(o.fd, -1);
    }
    return *this;
  }
  ~Fd() { reset(); }
  void reset() {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
  explicit operator bool() const { return fd >= 0; }
};

/// What lstat says of an entry, with the mount it is on: statx STATX_MNT_ID (Linux 5.8),
/// else name_to_handle_at's mount id (Linux 2.6.39; the same id). The device alone would
/// miss a bind mount of the same file system, so a mount that cannot be told is foreign.
struct Node {
  bool exists = false;
  mode_t mode = 0;
  dev_t dev = 0;
  ino_t ino = 0;
  std::uint64_t mnt = 0;
  bool mnt_known = false;
};

std::atomic<bool> g_ignore_statx_mount_id{false};  // testing::ignore_statx_mount_id
std::atomic<bool> g_no_rename_noreplace{false};    // testing::no_rename_noreplace

/// lstat of dirfd/name (name "" : dirfd itself). errno kept when it does not exist.
Node node_at(int dirfd, const char* name) {
  Node n;
  struct statx sx {};
  const int empty = *name ? 0 : AT_EMPTY_PATH;
  const int flags = AT_SYMLINK_NOFOLLOW | AT_NO_AUTOMOUNT | empty;
  if (::statx(dirfd, name, flags, STATX_TYPE | STATX_INO | STATX_MNT_ID, &sx) != 0) return n;
  n.exists = true;
  n.mode = sx.stx_mode;
  n.dev = makedev(sx.stx_dev_major, sx.stx_dev_minor);
  n.ino = sx.stx_ino;
  n.mnt_known = (sx.stx_mask & STATX_MNT_ID) != 0 && !g_ignore_statx_mount_id.load();
  n.mnt = sx.stx_mnt_id;
  if (!n.mnt_known) {
    // The mount id is filled in even when the handle does not fit (EOVERFLOW).
    alignas(file_handle) unsigned char buf[sizeof(file_handle) + MAX_HANDLE_SZ];
    auto* handle = reinterpret_cast<file_handle*>(buf);
    handle->handle_bytes = MAX_HANDLE_SZ;
    int mount_id = 0;
    if (::name_to_handle_at(dirfd, name, handle, &mount_id, empty) == 0 || errno == EOVERFLOW) {
      n.mnt = static_cast<std::uint64_t>(mount_id);
      n.mnt_known = true;
    }
  }
  return n;
}

/// Same mount; an entry whose mount is unknown (no statx mount id, a file system without
/// file handles) is taken for another mount: never descended into, emptied or replaced.
bool same_mount(const Node& a, const Node& b) {
  return a.dev == b.dev && a.mnt_known && b.mnt_known && a.mnt == b.mnt;
}

std::string errno_text(int e) {
  std::string s = std::strerror(e);
  if (const char* name = ::strerrorname_np(e)) s += std::string(" (") + name + ")";
  return s;
}

Fd open_dir_at(int dirfd, const char* name) {
  return Fd(::openat(dirfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC));
}

/// The names in the folder open at fd (not . and ..).
std::vector<std::string> names_in(int fd) {
  std::vector<std::string> names;
  const int dup = ::fcntl(fd, F_DUPFD_CLOEXEC, 0);
  if (dup < 0) return names;
  DIR* d = ::fdopendir(dup);
  if (!d) {
    ::close(dup);
    return names;
  }
  while (const dirent* e = ::readdir(d)) {
    const std::string n = e->d_name;
    if (n != "." && n != "..") names.push_back(n);
  }
  ::closedir(d);
  return names;
}

/// Remove dirfd/name and, a folder, everything in it that is on the mount of `root`, no
/// symbolic link followed (a link is removed itself). An entry on another mount (a mount
/// point) is left, with the folders holding it. True when all of it is gone.
bool remove_tree_at(int dirfd, const std::string& name, const Node& root) {
  const Node n = node_at(dirfd, name.c_str());
  if (!n.exists) return true;
  if (!same_mount(n, root)) return false;
  if (!S_ISDIR(n.mode)) return ::unlinkat(dirfd, name.c_str(), 0) == 0 || errno == ENOENT;
  const Fd fd = open_dir_at(dirfd, name.c_str());
  if (!fd) return false;
  const Node self = node_at(fd.fd, "");
  if (self.ino != n.ino || !same_mount(self, root)) return false;  // swapped under us
  bool all = true;
  for (const std::string& child : names_in(fd.fd)) all = remove_tree_at(fd.fd, child, root) && all;
  if (!all) return false;
  return ::unlinkat(dirfd, name.c_str(), AT_REMOVEDIR) == 0 || errno == ENOENT;
}

/// The first entry at or under dirfd/name (shown as `shown`) on another mount than
/// `root`, or "" when there is none. Symbolic links are not followed.
std::string foreign_mount_under(int dirfd, const std::string& name, const Node& root,
                                const std::string& shown) {
  const Node n = node_at(dirfd, name.c_str());
  if (!n.exists) return "";
  if (!same_mount(n, root)) return shown;
  if (!S_ISDIR(n.mode)) return "";
  const Fd fd = open_dir_at(dirfd, name.c_str());
  if (!fd) return "";
  for (const std::string& child : names_in(fd.fd)) {
    const std::string f = foreign_mount_under(fd.fd, child, root, shown + "/" + child);
    if (!f.empty()) return f;
  }
  return "";
}

std::string read_first_line(const char* file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  return line;
}

/// This kernel's boot: the same for every process of every container of this host, another
/// after a reboot. A lock is only proof of life between processes of one boot.
const std::string& boot_id() {
  static const std::string id = read_first_line("/proc/sys/kernel/random/boot_id");
  return id;
}

/// The marker a staging folder's owner writes (and keeps locked): what it is, the token of
/// the folder's name, and who wrote it.
std::string marker_text(const std::string& token) {
  struct utsname u {};
  ::uname(&u);
  struct stat ns {};
  const unsigned long long pidns = ::stat("/proc/self/ns/pid", &ns) == 0 ? ns.st_ino : 0;
  std::ostringstream s;
  s << kMarkerMagic << "\ntoken " << token << "\nboot_id " << boot_id() << "\nhost " << u.nodename
    << "\nmachine_id " << read_first_line("/etc/machine-id") << "\npid_namespace " << pidns
    << "\npid " << ::getpid() << "\n";
  return s.str();
}

/// `key value` of a marker's text ("" when missing).
std::string marker_field(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key + " ", 0) == 0) return line.substr(key.size() + 1);
  return "";
}

bool is_staging_name(const std::string& name) {
  const std::size_t p = std::strlen(kStagingPrefix);
  return name.size() == p + kTokenChars && name.rfind(kStagingPrefix, 0) == 0 &&
         name.find_first_not_of("0123456789abcdef", p) == std::string::npos;
}

/// A staging folder in `dir` (open at dirfd, on mount `root`) is removed only when it is
/// proven to be a dead platalign's: a marker naming the folder and written under this boot,
/// and nobody holding its lock (a live owner holds it, from any PID namespace or container
/// of this host). A folder of another host or boot, or without a readable marker, is left.
void sweep_stale_staging(const fs::path& dir, int dirfd, const Node& root) {
  for (const std::string& name : names_in(dirfd)) {
    if (!is_staging_name(name)) continue;
    const Node n = node_at(dirfd, name.c_str());
    if (!n.exists || !S_ISDIR(n.mode) || !same_mount(n, root)) continue;
    const Fd folder = open_dir_at(dirfd, name.c_str());
    if (!folder) continue;
    const Fd marker(::openat(folder.fd, kMarkerName, O_RDWR | O_NOFOLLOW | O_CLOEXEC));
    if (!marker) continue;                                     // no marker (yet): not provably ours
    if (::flock(marker.fd, LOCK_EX | LOCK_NB) != 0) continue;  // its owner is alive
    char buf[1024];
    const ssize_t len = ::pread(marker.fd, buf, sizeof buf, 0);
    const std::string text = len > 0 ? std::string(buf, static_cast<std::size_t>(len)) : "";
    const bool ours = text.rfind(std::string(kMarkerMagic) + "\n", 0) == 0 &&
                      marker_field(text, "token") == name.substr(std::strlen(kStagingPrefix));
    if (ours && !boot_id().empty() && marker_field(text, "boot_id") == boot_id()) {
      remove_tree_at(dirfd, name, root);  // under its lock: no other sweeper at once
    } else if (ours) {
      std::fprintf(stderr,
                   "platalign: note: %s is the staging folder of a platalign on host %s (pid %s, "
                   "boot %s), not this boot: left as it is (remove it once no run uses it)\n",
                   (dir / name).c_str(), marker_field(text, "host").c_str(),
                   marker_field(text, "pid").c_str(), marker_field(text, "boot_id").c_str());
    }
  }
}

/// The target as an absolute, normal path naming a folder that may be published into.
fs::path resolve_target(const fs::path& target) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(target), ec);
  if (ec) throw OutputError("output folder " + target.string() + ": " + ec.message());
  if (!p.has_filename()) p = p.parent_path();  // a trailing slash
  if (!p.has_filename() || p == p.root_path())
    throw OutputError("output folder " + target.string() + ": cannot be a file system root");
  const fs::path cwd = fs::current_path(ec);
  if (!ec) {
    auto c = cwd.begin(), t = p.begin();
    while (c != cwd.end() && t != p.end() && *c == *t) ++c, ++t;
    if (t == p.end())
      throw OutputError("output folder " + target.string() +
                        ": is the working directory or holds it (choose a folder below it)");
  }
  return p;
}

/// Staging paths and the targets they stand for, for messages (write_file_atomic).
std::mutex g_shown_mutex;
std::vector<std::pair<fs::path, fs::path>> g_shown;

}  // namespace

std::string shown_output_path(const fs::path& path) {
  std::lock_guard<std::mutex> lock(g_shown_mutex);
  for (const auto& [staged, target] : g_shown) {
    const fs::path rel = path.lexically_relative(staged);
    if (!rel.empty() && *rel.begin() != "..") return (rel == "." ? target : target / rel).string();
  }
  return path.string();
}

std::string describe_errno(int error) { return errno_text(error); }

void testing::ignore_statx_mount_id(bool ignore) { g_ignore_statx_mount_id.store(ignore); }

void testing::no_rename_noreplace(bool none) { g_no_rename_noreplace.store(none); }

namespace {

/// Move sfd/from to pfd/to (absent when checked) without replacing what appeared there
/// since: renameat2(RENAME_NOREPLACE). Where the file system has none (EINVAL): a folder
/// replaces an empty folder made for it (mkdir fails on any entry; the rename fails with
/// ENOTEMPTY if it was filled meanwhile); a file is hard-linked (fails with EEXIST on any
/// entry), then its staged name unlinked. On a file system without hard links either, a
/// plain rename: a file that appeared since the check is replaced (the window left).
int move_noreplace(int sfd, const char* from, int pfd, const char* to, bool folder) {
  if (!g_no_rename_noreplace.load()) {
    const int r = ::renameat2(sfd, from, pfd, to, RENAME_NOREPLACE);
    if (r == 0 || errno != EINVAL) return r;
  }
  if (folder) {
    if (::mkdirat(pfd, to, 0700) != 0) return -1;
    if (::renameat(sfd, from, pfd, to) == 0) return 0;
    const int e = errno;
    ::unlinkat(pfd, to, AT_REMOVEDIR);  // ours, unless filled meanwhile (then it stays)
    errno = e;
    return -1;
  }
  if (::linkat(sfd, from, pfd, to, 0) == 0) {
    ::unlinkat(sfd, from, 0);  // a leftover name goes with the staging folder
    return 0;
  }
  if (errno != EPERM && errno != ENOTSUP && errno != EOPNOTSUPP) return -1;
  return ::renameat(sfd, from, pfd, to);
}

/// The folder `rel`'s parent inside the folder open at tfd (on mount root), every component
/// a real folder (no symbolic link) on that mount; created when missing and `create`, else
/// an empty Fd (errno ENOENT) when one is missing. Throws OutputError naming `shown`/... .
Fd parent_in(int tfd, const fs::path& rel, const Node& root, const fs::path& shown, bool create) {
  Fd cur(::fcntl(tfd, F_DUPFD_CLOEXEC, 0));
  fs::path so_far = shown;
  for (const fs::path& comp : rel.parent_path()) {
    so_far /= comp;
    Node n = node_at(cur.fd, comp.c_str());
    if (!n.exists) {
      if (!create) {
        errno = ENOENT;
        return Fd();
      }
      if (::mkdirat(cur.fd, comp.c_str(), 0777) != 0 && errno != EEXIST)
        throw OutputError("cannot create " + so_far.string() + ": " + errno_text(errno));
      n = node_at(cur.fd, comp.c_str());
    }
    if (!S_ISDIR(n.mode))
      throw OutputError(so_far.string() + ": is not a folder (platalign writes " +
                        (shown / rel).string() + "); not replaced: move it away");
    if (!same_mount(n, root))
      throw OutputError(so_far.string() +
                        ": is a mount point; platalign never writes into a mount point inside "
                        "its output folder (unmount it or choose another --out)");
    Fd next = open_dir_at(cur.fd, comp.c_str());
    if (!next) throw OutputError("cannot open " + so_far.string() + ": " + errno_text(errno));
    cur = std::move(next);
  }
  return cur;
}

const char* kind_of(mode_t m) {
  if (S_ISREG(m)) return "file";
  if (S_ISDIR(m)) return "folder";
  if (S_ISLNK(m)) return "symbolic link";
  return "special file";
}

/// The entry at target/rel may be replaced (or removed, `staged` absent) by this command:
/// on the target's mount with nothing of another mount inside, of the kind it writes (a
/// symbolic link is replaced itself, what it points to is not touched). OutputError else.
void check_replaceable(int tfd, const Node& root, const fs::path& rel, const Node& staged,
                       const fs::path& shown) {
  const fs::path entry = shown / rel;
  const Fd parent = parent_in(tfd, rel, root, shown, false);
  if (!parent) return;  // nothing there to replace
  const Node n = node_at(parent.fd, rel.filename().c_str());
  if (!n.exists) return;
  const std::string mount = S_ISDIR(n.mode) || !same_mount(n, root)
                                ? foreign_mount_under(parent.fd, rel.filename(), root, entry)
                                : "";
  if (!mount.empty())
    throw OutputError(
        mount + ": is a mount point; platalign never replaces or empties a mount " + "point" +
        (mount == entry.string() ? std::string()
                                 : " (it would have to replace " + entry.string() + ")") +
        ": unmount it or choose another --out");
  const bool ok = !staged.exists         ? S_ISREG(n.mode) || S_ISDIR(n.mode) || S_ISLNK(n.mode)
                  : S_ISDIR(staged.mode) ? S_ISDIR(n.mode) || S_ISLNK(n.mode)
                                         : S_ISREG(n.mode) || S_ISLNK(n.mode);
  if (!ok)
    throw OutputError(entry.string() + ": is a " + kind_of(n.mode) + " where platalign writes a " +
                      (staged.exists ? kind_of(staged.mode) : "file or folder") +
                      "; not replaced: move it away");
}

}  // namespace

Interrupted::Interrupted(int signal)
    : std::runtime_error("interrupted by " + signal_name(signal) + ": nothing published"),
      signal_(signal) {}

void install_interrupt_handlers() {
  struct sigaction sa {};
  sa.sa_handler = record_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART | SA_RESETHAND;
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
}

int interrupt_signal() { return g_signal.load(std::memory_order_relaxed); }

void set_interrupt_note(void (*note)(int signal)) { g_note.store(note); }

void throw_if_interrupted() {
  if (const int s = interrupt_signal()) throw Interrupted(s);
}

std::string validation_record_text(const std::string& written_by) {
  return std::string(kValidationRecordFile) +
         "\n\n"
         "This folder is a committed validation record of platalign: its outputs are kept under\n"
         "version control as the reference the tests and readers compare against.\n"
         "platalign refuses to write into a folder holding this file (run, run-one, report,\n"
         "compare, bench --out, export-trace --out) unless the command is given --force;\n"
         "with --force --record it regenerates the record and rewrites this file.\n\n"
         "written by: " +
         written_by + "\n";
}

void check_not_protected(const fs::path& folder, bool force, const std::string& shown) {
  if (force) return;
  std::error_code ec;
  const fs::path stamp = folder / kValidationRecordFile;
  if (!fs::exists(fs::symlink_status(stamp, ec))) return;
  throw ProtectedOutputError("output folder " + shown +
                             " is a committed validation record (it holds " +
                             (fs::path(shown) / kValidationRecordFile).string() +
                             "): not overwritten; pass --force to write into it");
}

void check_file_writable(const fs::path& file, bool force) {
  std::error_code ec;
  const fs::path folder = file.has_parent_path() ? file.parent_path() : fs::path(".");
  check_not_protected(folder, force, folder.string());
  if (file.has_parent_path()) fs::create_directories(file.parent_path(), ec);
  if (ec) throw OutputError("cannot create the folder of " + file.string() + ": " + ec.message());
  if (fs::is_directory(file, ec)) throw OutputError(file.string() + ": is a folder");
  // A short name beside it: a legal 255-byte file name must not fail on its probe's.
  const fs::path probe = folder / (kStagingPrefix + random_token() + ".probe");
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw OutputError("cannot write " + file.string() + ": " + errno_text(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

Publication::Publication(const fs::path& target, std::vector<fs::path> owned,
                         const PublishOptions& opt)
    : target_(resolve_target(target)), owned_(std::move(owned)) {
  check_not_protected(target_, opt.force, target.string());  // before anything is written
  if (!opt.record.empty()) owned_.push_back(kValidationRecordFile);
  std::error_code ec;
  const fs::file_status st = fs::status(target_, ec);
  if (fs::exists(st) && !fs::is_directory(st))
    throw OutputError("output folder " + target.string() + ": exists and is not a folder");
  fresh_ = !fs::exists(st);
  // A new folder is built beside where it goes and renamed into place; an existing one
  // (perhaps a mount point) gets the staging folder inside, on its own file system.
  home_ = fresh_ ? target_.parent_path() : target_;
  std::vector<fs::path> missing;  // outermost first
  for (fs::path p = home_; fresh_ && !fs::exists(fs::symlink_status(p, ec)); p = p.parent_path())
    missing.insert(missing.begin(), p);
  for (const fs::path& p : missing) {
    if (::mkdir(p.c_str(), 0777) == 0) {
      created_.push_back(p);  // only what this process made (EEXIST: another one's)
    } else if (errno != EEXIST) {
      const int e = errno;
      remove_created();
      throw OutputError("cannot create output folder " + target.string() + ": " + p.string() +
                        ": " + errno_text(e));
    }
  }
  try {
    const Fd home(::open(home_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
    if (!home)
      throw OutputError("cannot open output folder " + target.string() + ": " + errno_text(errno));
    const Node root = node_at(home.fd, "");
    if (!fresh_)
      for (const fs::path& rel : owned_) check_replaceable(home.fd, root, rel, Node{}, target_);
    sweep_stale_staging(home_, home.fd, root);
    stage_name_ = kStagingPrefix + random_token(kTokenChars);
    if (::mkdirat(home.fd, stage_name_.c_str(), 0700) != 0)
      throw OutputError("cannot write output folder " + target.string() + ": " + errno_text(errno));
    const Fd stage = open_dir_at(home.fd, stage_name_.c_str());
    // Locked before it says anything: a sweeper that takes the lock first reads no valid
    // marker and leaves the folder.
    marker_fd_ = stage ? ::openat(stage.fd, kMarkerName,
                                  O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644)
                       : -1;
    if (marker_fd_ < 0 || ::flock(marker_fd_, LOCK_EX) != 0)
      throw OutputError("cannot write output folder " + target.string() + ": " + errno_text(errno));
    const std::string text = marker_text(stage_name_.substr(std::strlen(kStagingPrefix)));
    if (::pwrite(marker_fd_, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size()))
      throw OutputError("cannot write output folder " + target.string() + ": " + errno_text(errno));
    if (::mkdirat(stage.fd, "new", 0777) != 0)
      throw OutputError("cannot write output folder " + target.string() + ": " + errno_text(errno));
    staging_ = home_ / stage_name_ / "new";
    {
      std::lock_guard<std::mutex> lock(g_shown_mutex);
      g_shown.emplace_back(staging_, target_);
    }
    if (!opt.record.empty())
      write_file_atomic((staging_ / kValidationRecordFile).string(), opt.record);
  } catch (...) {
    discard();
    throw;
  }
}

Publication::~Publication() {
  if (!finished_) discard();
}

void Publication::remove_created() noexcept {
  for (auto it = created_.rbegin(); it != created_.rend(); ++it) ::rmdir(it->c_str());
  created_.clear();
}

void Publication::finish() noexcept {
  if (!staging_.empty()) {
    std::lock_guard<std::mutex> lock(g_shown_mutex);
    g_shown.erase(std::remove_if(g_shown.begin(), g_shown.end(),
                                 [&](const auto& p) { return p.first == staging_; }),
                  g_shown.end());
  }
  if (!stage_name_.empty()) {
    const Fd home(::open(home_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
    if (home) remove_tree_at(home.fd, stage_name_, node_at(home.fd, ""));
  }
  if (marker_fd_ >= 0) ::close(marker_fd_);  // the lock goes with it, after the folder
  marker_fd_ = -1;
  finished_ = true;
}

void Publication::discard() noexcept {
  finish();
  if (!committed_) remove_created();  // only folders it made, and only when empty
}

fs::path Publication::published(const fs::path& path) const {
  const fs::path rel = path.lexically_relative(staging_);
  if (rel.empty() || *rel.begin() == "..") return path;
  return target_ / rel;
}

void Publication::drop(const fs::path& relative) {
  const fs::path p = staging_ / relative;
  const Fd parent(::open(p.parent_path().c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (parent) remove_tree_at(parent.fd, p.filename(), node_at(parent.fd, ""));
}

void Publication::commit() {
  throw_if_interrupted();
  if (fresh_) {
    // The new folder renamed into place whole, unless one appeared meanwhile.
    const int r = move_noreplace(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), true);
    if (r == 0) {
      committed_ = true;
      finish();
      return;
    }
    if (errno != EEXIST && errno != ENOTEMPTY && errno != EINVAL)
      throw fs::filesystem_error("cannot publish", staging_, target_,
                                 std::error_code(errno, std::generic_category()));
  }
  commit_entries();
  committed_ = true;
  finish();
}

namespace {

/// One owned entry's move at commit, to undo it if a later one fails.
struct Move {
  enum Kind { kExchanged, kMovedIn, kMovedOut } kind;
  fs::path rel;
  std::string aside;  // kMovedOut: its name in the staging folder
};

int exchange_or_replace(int sfd, const fs::path& rel, int pfd, const std::string& leaf,
                        const Node& staged, const Node& old) {
  if (::renameat2(sfd, rel.c_str(), pfd, leaf.c_str(), RENAME_EXCHANGE) == 0) return 0;
  if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP) return -1;
  // No exchange on this file system: a file replaces a file in one rename (the old one is
  // then gone, not swapped out: it cannot be restored by a later failure).
  if (S_ISDIR(staged.mode) || S_ISDIR(old.mode)) return 2;  // the old one aside, then in
  return ::renameat(sfd, rel.c_str(), pfd, leaf.c_str()) == 0 ? 1 : -1;
}

}  // namespace

void Publication::commit_entries() {
  const Fd tfd(::open(target_.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC));
  if (!tfd)
    throw OutputError("cannot open output folder " + target_.string() + ": " + errno_text(errno));
  ::flock(tfd.fd, LOCK_EX);  // concurrent publications of one folder commit one at a time
  const Node root = node_at(tfd.fd, "");
  const Fd sfd(::open(staging_.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC));
  if (!sfd) throw OutputError("cannot open " + staging_.string() + ": " + errno_text(errno));
  // Entries not written this time first (their pages disappear), then folders (plots), then
  // files, the validation stamp last.
  std::vector<std::pair<fs::path, Node>> steps;
  for (const fs::path& rel : owned_) steps.emplace_back(rel, node_at(sfd.fd, rel.c_str()));
  auto rank = [](const std::pair<fs::path, Node>& s) {
    if (s.first == kValidationRecordFile) return 3;
    return !s.second.exists ? 0 : S_ISDIR(s.second.mode) ? 1 : 2;
  };
  std::stable_sort(steps.begin(), steps.end(),
                   [&](const auto& a, const auto& b) { return rank(a) < rank(b); });
  for (const auto& [rel, staged] : steps) check_replaceable(tfd.fd, root, rel, staged, target_);
  throw_if_interrupted();
  std::vector<Move> done;
  auto undo = [&] {
    for (auto it = done.rbegin(); it != done.rend(); ++it) {
      const Fd p = parent_in(tfd.fd, it->rel, root, target_, false);
      const std::string leaf = it->rel.filename();
      if (!p) continue;
      if (it->kind == Move::kExchanged)
        ::renameat2(sfd.fd, it->rel.c_str(), p.fd, leaf.c_str(), RENAME_EXCHANGE);
      else if (it->kind == Move::kMovedIn)
        ::renameat(p.fd, leaf.c_str(), sfd.fd, it->rel.c_str());
      else
        ::renameat(sfd.fd, it->aside.c_str(), p.fd, leaf.c_str());
    }
  };
  try {
    int n = 0;
    for (const auto& [rel, staged] : steps) {
      const std::string leaf = rel.filename();
      const Fd p = parent_in(tfd.fd, rel, root, target_, staged.exists);
      const Node old = p ? node_at(p.fd, leaf.c_str()) : Node{};
      int r = 0;
      Move m{Move::kMovedIn, rel, {}};
      if (staged.exists && old.exists) {
        r = exchange_or_replace(sfd.fd, rel, p.fd, leaf, staged, old);
        m.kind = Move::kExchanged;
        if (r == 1) continue;  // replaced for good: nothing to undo
        if (r == 2) {          // between the two renames the entry is absent, never mixed
          Move out{Move::kMovedOut, rel, ".gone-" + std::to_string(n++)};
          if (::renameat(p.fd, leaf.c_str(), sfd.fd, out.aside.c_str()) != 0)
            throw fs::filesystem_error("cannot publish", target_ / rel, staging_ / out.aside,
                                       std::error_code(errno, std::generic_category()));
          done.push_back(std::move(out));
          r = ::renameat(sfd.fd, rel.c_str(), p.fd, leaf.c_str());
          m.kind = Move::kMovedIn;
        }
      } else if (staged.exists) {
        r = move_noreplace(sfd.fd, rel.c_str(), p.fd, leaf.c_str(), S_ISDIR(staged.mode));
      } else if (old.exists) {
        m = {Move::kMovedOut, rel, ".gone-" + std::to_string(n++)};
        r = ::renameat(p.fd, leaf.c_str(), sfd.fd, m.aside.c_str());
      } else {
        continue;
      }
      if (r != 0)
        throw fs::filesystem_error("cannot publish", staging_ / rel, target_ / rel,
                                   std::error_code(errno, std::generic_category()));
      done.push_back(std::move(m));
    }
  } catch (...) {
    undo();
    throw;
  }
}

}  // namespace platalign
