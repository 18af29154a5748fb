#pragma once
/// \file publish.hpp
/// The one way a command publishes its output folder, and the interrupt flag every
/// long step checks.
///
/// A command's outputs are published as one unit, and publishing removes nothing it
/// cannot prove it made. A `Publication` builds the outputs in a hidden staging folder
/// `.platalign-<16 hex digits>` (a short name: any legal output name works), then
/// `commit()` puts them in place:
///  * a target that does not exist yet is built beside it (same parent) and renamed into
///    place whole: it appears complete or not at all;
///  * into an existing target (perhaps a mount point: the container's `--out /out`) the
///    staging folder is made inside it, on its own file system, and only the command's own
///    entries (`owned`, e.g. report.json, index.html, report.md, plots/) are swapped in, one
///    renameat2(RENAME_EXCHANGE) each: every owned entry is the old one or the new one,
///    whole, never absent, never half written. Between the first and the last exchange (a
///    few renames, microseconds) a reader can see some owned entries new and others old;
///    concurrent publications of one folder commit one after the other (flock on it), so
///    two runs never mix. Where the file system has no exchange, a file replaces a file in
///    one rename and a folder is moved aside, then the new one in (absent in between);
///  * an owned entry not written this time (--no-html, --no-plots) is removed instead of
///    standing stale beside the new ones;
///  * nothing else in the target is moved, copied, linked or removed: the user's files and
///    folders, whatever their names, and mount points. An owned entry that is (or holds) a
///    mount point, or a special file, is refused (OutputError): at construction, before any
///    work, and again at commit. One that is a folder where a file goes (or the reverse) is
///    refused at commit, once the kind written is known (after the work; the target as it
///    was). A symbolic link at an owned path is replaced itself; what it points to is not
///    touched;
///  * removing (the swapped-out old entries, the staging folder) never crosses a mount:
///    every entry is checked for its device and mount (statx; before Linux 5.8 the mount id
///    of name_to_handle_at; a mount that cannot be told is taken for foreign) before it is
///    unlinked or descended into, by openat/unlinkat, no symbolic link followed;
///  * if the command fails or is interrupted before commit(), the destructor removes the
///    staging folder (and the folders it created for a new target): the target is as it was.
/// Proof of ownership: the staging folder holds a marker `owner` (a fixed first line, the
/// token of the folder's name, this kernel's boot id from /proc/sys/kernel/random/boot_id,
/// host name, machine id, PID namespace, pid) that the process locks (flock) for the Publication's
/// life. Another publication removes a staging folder only when the marker is valid, names
/// the same boot, and its lock can be taken: a live owner in any PID namespace or container
/// of this host holds it. A staging folder of another host or boot (flock over NFS is not
/// reliable across hosts) or without a valid marker is never removed (a note names it). A
/// SIGKILLed process's folder is removed by the next publication into the same folder.
/// The staging folder is created (and the target and its owned entries checked) when the
/// Publication is constructed, so an unwritable output location is reported before any
/// work; the target's missing parents are created then (construct it after the inputs are
/// read and accepted, see io/output_guard.hpp).
///
/// A folder holding a `VALIDATION_RECORD` file is a committed validation record (e.g.
/// reports/paper_baseline): publishing into it is refused (ProtectedOutputError, before
/// anything is written) unless PublishOptions::force. With PublishOptions::record the
/// publication writes (or rewrites) that file itself; without it an existing one is kept,
/// so a folder once stamped stays protected.
#include <csignal>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/json_reader.hpp"  // InputError

namespace platalign {

/// SIGINT or SIGTERM was received: the command stops at its next check, removes its
/// scratch and publishes nothing. CLI exit status 128 + signal (130, 143).
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(int signal);
  int signal() const { return signal_; }

 private:
  int signal_;
};

/// Install the SIGINT/SIGTERM handlers: they only record the signal (async-signal-safe);
/// a second signal of the same kind gets the default action (terminates at once).
void install_interrupt_handlers();

/// A function the handler calls with the signal when it records one (null: none). It runs
/// in the signal handler: it must be async-signal-safe (write(2) of a prepared buffer).
/// The MPI backend names the work in flight with it when the launcher stops the job.
void set_interrupt_note(void (*note)(int signal));

/// The signal received since install_interrupt_handlers(), or 0.
int interrupt_signal();

/// Throws Interrupted if a signal was received.
void throw_if_interrupted();

/// The output folder cannot be created or written (a file in the way, permissions, a
/// read-only file system), or is the working directory itself. Bad input: CLI exit 2.
class OutputError : public InputError {
 public:
  using InputError::InputError;
};

/// The output folder is a committed validation record (it holds VALIDATION_RECORD) and
/// the command was not told --force. Bad input: CLI exit 2, nothing written.
class ProtectedOutputError : public OutputError {
 public:
  using OutputError::OutputError;
};

/// The stamp file that marks a folder as a committed validation record.
inline constexpr const char* kValidationRecordFile = "VALIDATION_RECORD";

/// How a command may publish into a validation record.
struct PublishOptions {
  bool force = false;  ///< publish even into a folder holding VALIDATION_RECORD (--force)
  /// Non-empty: write this text as the folder's VALIDATION_RECORD (--record); see
  /// validation_record_text().
  std::string record;
};

/// The text of a VALIDATION_RECORD: what the file is, `written_by` (the tool version and
/// the command line that wrote the folder), and that platalign refuses to overwrite the
/// folder without --force. No date: regenerating the record with the same version and
/// command gives the same file.
std::string validation_record_text(const std::string& written_by);

/// Throws ProtectedOutputError when `folder` holds VALIDATION_RECORD and `force` is
/// false. `shown` is the folder as the user named it (for the message).
void check_not_protected(const std::filesystem::path& folder, bool force, const std::string& shown);

/// The single output file `file` can be written: its parent folders are created and a
/// probe file beside it is created and removed. Throws OutputError; ProtectedOutputError
/// (before anything is created) when its folder is a validation record and `force` is
/// false. For commands whose one output file (written by write_file_atomic) comes after
/// long work.
void check_file_writable(const std::filesystem::path& file, bool force = false);

/// For a message: `path` inside a Publication's staging folder as it will be named once
/// published (other paths unchanged).
std::string shown_output_path(const std::filesystem::path& path);

/// strerror(error) and its symbolic name: "No space left on device (ENOSPC)".
std::string describe_errno(int error);

namespace testing {
/// Test hook: ignore statx's STATX_MNT_ID, as on Linux < 5.8, so the mount id comes from
/// the fallback (name_to_handle_at). Not for production use.
void ignore_statx_mount_id(bool ignore);
/// Test hook: act as on a file system without renameat2(RENAME_NOREPLACE).
void no_rename_noreplace(bool none);
}  // namespace testing

class Publication {
 public:
  /// Prepare to publish `target` (created with its parents if missing). `owned`: the
  /// paths, relative to target, that this command writes (files or whole folders).
  /// Throws OutputError when the location cannot be written, ProtectedOutputError (with
  /// nothing created or removed) when it is a validation record and !opt.force. With
  /// opt.record, VALIDATION_RECORD is one of the owned outputs, written into dir() now.
  Publication(const std::filesystem::path& target, std::vector<std::filesystem::path> owned,
              const PublishOptions& opt = {});
  ~Publication();
  Publication(const Publication&) = delete;
  Publication& operator=(const Publication&) = delete;

  /// The folder to build the outputs in.
  const std::filesystem::path& dir() const { return staging_; }
  /// The target folder (as resolved).
  const std::filesystem::path& target() const { return target_; }
  /// `path` inside dir() as it will be named once published.
  std::filesystem::path published(const std::filesystem::path& path) const;
  /// Remove an owned output from dir() (a step that failed: publish without it).
  void drop(const std::filesystem::path& relative);
  /// Put dir()'s owned entries into place. Throws Interrupted (nothing published) if a
  /// signal arrived, OutputError if an owned entry cannot be replaced (nothing published),
  /// std::filesystem::filesystem_error if a rename fails (the entries already moved are
  /// then moved back).
  void commit();

 private:
  void commit_entries();
  void finish() noexcept;   // the staging folder removed, its lock released
  void discard() noexcept;  // finish(), and the folders made for a new target removed
  void remove_created() noexcept;

  std::filesystem::path target_;
  std::filesystem::path home_;     // the folder holding the staging folder
  std::string stage_name_;         // .platalign-<token>
  std::filesystem::path staging_;  // home_/stage_name_/new: dir()
  std::vector<std::filesystem::path> owned_;
  std::vector<std::filesystem::path> created_;  // target's parents made here, outermost first
  int marker_fd_ = -1;
  bool fresh_ = false;  // no target at construction: built beside it, renamed into place
  bool committed_ = false;
  bool finished_ = false;
};

}  // namespace platalign
