#include "io/publish.hpp"

#include <fcntl.h>  // AT_FDCWD
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>  // renameat2, RENAME_EXCHANGE (glibc >= 2.28)
#include <cstring>
#include <system_error>

#include "io/files.hpp"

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

/// `*.tmp.<digits>` (write_file_atomic) or `.gnuplot-tmp-*` (plots::render): scratch of a
/// process killed before it could remove it.
bool is_scratch(const std::string& name) {
  if (name.rfind(".gnuplot-tmp-", 0) == 0) return true;
  const auto k = name.rfind(".tmp.");
  if (k == std::string::npos || k + 5 >= name.size()) return false;
  return name.find_first_not_of("0123456789", k + 5) == std::string::npos;
}

enum class Ownership { kNone, kOwned, kHoldsOwned };

/// Whether rel is one of the owned paths, a folder holding one, or neither.
Ownership ownership(const fs::path& rel, const std::vector<fs::path>& owned) {
  Ownership result = Ownership::kNone;
  for (const fs::path& o : owned) {
    if (rel == o) return Ownership::kOwned;
    auto r = rel.begin(), p = o.begin();
    while (r != rel.end() && p != o.end() && *r == *p) ++r, ++p;
    if (r == rel.end()) result = Ownership::kHoldsOwned;  // rel is a proper prefix of o
  }
  return result;
}

void link_or_copy(const fs::path& from, const fs::path& to) {
  using fs::copy_options;
  std::error_code ec;
  fs::copy(from, to,
           copy_options::recursive | copy_options::copy_symlinks | copy_options::create_hard_links,
           ec);
  if (!ec) return;
  fs::remove_all(to, ec);  // hard links refused (another owner, protected_hardlinks): copy
  fs::copy(from, to, copy_options::recursive | copy_options::copy_symlinks, ec);
  if (ec)
    throw OutputError("cannot carry " + from.string() +
                      " into the new output folder: " + ec.message());
}

/// Everything of from/rel that is neither owned nor scratch, into to/rel.
void carry_over(const fs::path& from, const fs::path& to, const fs::path& rel,
                const std::vector<fs::path>& owned) {
  for (const fs::directory_entry& e : fs::directory_iterator(from / rel)) {
    const std::string name = e.path().filename().string();
    const fs::path r = rel / name;
    if (is_scratch(name)) continue;
    switch (ownership(r, owned)) {
      case Ownership::kOwned:
        break;
      case Ownership::kHoldsOwned:
        // A folder holding an owned path: carry its other entries. (Anything else in
        // the way of an owned path is replaced by it.)
        if (e.is_directory() && !e.is_symlink()) {
          fs::create_directory(to / r, from / r);
          carry_over(from, to, r, owned);
        }
        break;
      case Ownership::kNone:
        link_or_copy(e.path(), to / r);
        break;
    }
  }
}

std::string sibling_prefix(const fs::path& target) {
  std::string prefix = ".";  // appended, not `"." + ...`: GCC 12 warns falsely (-Wrestrict)
  prefix += target.filename().string();
  prefix += ".platalign-";
  return prefix;
}

/// Siblings (new or set-aside folders) of target left by processes that no longer exist.
void sweep_stale_siblings(const fs::path& target) {
  const std::string prefix = sibling_prefix(target);
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(target.parent_path(), ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string rest = name.substr(prefix.size());  // new-<pid>-<n> or old-<pid>-<n>
    if (rest.rfind("new-", 0) != 0 && rest.rfind("old-", 0) != 0) continue;
    const long pid = std::strtol(rest.c_str() + 4, nullptr, 10);
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive
    std::error_code ignored;
    fs::remove_all(e.path(), ignored);
  }
}

fs::path sibling(const fs::path& target, const char* kind) {
  static std::atomic<unsigned> counter{0};
  return target.parent_path() / (sibling_prefix(target) + kind + "-" + std::to_string(::getpid()) +
                                 "-" + std::to_string(counter++));
}

/// The target as an absolute, normal path naming a folder that may be swapped.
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
  const fs::path probe = file.string() + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
  if (fd < 0) throw OutputError("cannot write " + file.string() + ": " + std::strerror(errno));
  ::close(fd);
  fs::remove(probe, ec);
}

Publication::Publication(const fs::path& target, std::vector<fs::path> owned,
                         const PublishOptions& opt)
    : target_(resolve_target(target)), owned_(std::move(owned)) {
  check_not_protected(target_, opt.force, target.string());  // before anything is written
  if (!opt.record.empty()) owned_.push_back(kValidationRecordFile);
  std::error_code ec;
  fs::create_directories(target_.parent_path(), ec);
  if (ec) throw OutputError("cannot create output folder " + target.string() + ": " + ec.message());
  const fs::file_status st = fs::status(target_, ec);
  if (fs::exists(st) && !fs::is_directory(st))
    throw OutputError("output folder " + target.string() + ": exists and is not a folder");
  sweep_stale_siblings(target_);
  staging_ = sibling(target_, "new");
  if (!fs::create_directory(staging_, ec) || ec)
    throw OutputError("cannot write output folder " + target.string() + ": " +
                      (ec ? ec.message() : "a stale " + staging_.string() + " is in the way"));
  try {
    if (fs::is_directory(st)) {
      fs::permissions(staging_, st.permissions(), ec);
      carry_over(target_, staging_, {}, owned_);
    }
    if (!opt.record.empty())
      write_file_atomic((staging_ / kValidationRecordFile).string(), opt.record);
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(staging_, ec);
    throw OutputError("cannot read output folder " + target.string() + ": " + e.what());
  } catch (...) {
    fs::remove_all(staging_, ec);
    throw;
  }
}

Publication::~Publication() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

fs::path Publication::published(const fs::path& path) const {
  const fs::path rel = path.lexically_relative(staging_);
  if (rel.empty() || *rel.begin() == "..") return path;
  return target_ / rel;
}

void Publication::drop(const fs::path& relative) {
  std::error_code ec;
  fs::remove_all(staging_ / relative, ec);
}

void Publication::commit() {
  throw_if_interrupted();
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(target_, ec))) {
    fs::rename(staging_, target_);
    committed_ = true;
    return;
  }
#ifdef RENAME_EXCHANGE
  // One atomic exchange: the target is the old folder, then the new one; never absent.
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) == 0) {
    committed_ = true;
    fs::remove_all(staging_, ec);  // now the old outputs
    return;
  }
  if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP)
    throw fs::filesystem_error("cannot publish", staging_, target_,
                               std::error_code(errno, std::generic_category()));
#endif
  // No exchange on this file system: the old folder aside, the new one in (between the
  // two renames the target is absent, never mixed), then the old one removed.
  const fs::path aside = sibling(target_, "old");
  fs::rename(target_, aside);
  try {
    fs::rename(staging_, target_);
  } catch (...) {
    fs::rename(aside, target_, ec);
    throw;
  }
  committed_ = true;
  fs::remove_all(aside, ec);
}

}  // namespace platalign
