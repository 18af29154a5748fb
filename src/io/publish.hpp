#pragma once
/// \file publish.hpp
/// The one way a command publishes its output folder, and the interrupt flag every
/// long step checks.
///
/// A command's outputs are published as one unit: a `Publication` builds them in a
/// hidden sibling folder of the target (same parent, so renames are atomic), then
/// `commit()` swaps it into place. Readers of the target see the old outputs or the new
/// ones, never a mix:
///  * the swap is one renameat2(RENAME_EXCHANGE) where the file system supports it (no
///    window at all), else two renames (old aside, new in) with a window of one rename
///    during which the target is absent, never mixed;
///  * the command's own outputs (`owned`, e.g. report.json, index.html, plots/) are
///    never carried over: an output it does not write this time (--no-html, --no-plots)
///    disappears instead of standing stale beside the new ones;
///  * anything else already in the target (a user's notes, benchmark.json, report.json
///    for `report DIR`) is carried into the new folder by hard links, except our own
///    scratch (`*.tmp.<pid>`, `.gnuplot-tmp-*`) left by a killed process;
///  * if the command fails or is interrupted before commit(), the destructor removes the
///    sibling and the target is untouched. A sibling left by a SIGKILLed process is
///    removed by the next publication of the same target (its process is gone).
/// The sibling is created (and the target checked) when the Publication is constructed,
/// so an unwritable output location is reported before any work.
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
  /// Swap dir() into place as the target. Throws Interrupted (nothing published) if a
  /// signal arrived, std::filesystem::filesystem_error if a rename fails (the old target
  /// is then restored).
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path staging_;
  std::vector<std::filesystem::path> owned_;
  bool committed_ = false;
};

}  // namespace platalign
