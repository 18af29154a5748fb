#pragma once
/// \file output_guard.hpp
/// An output never replaces an input, and every path is one platalign can record.
///
/// Every command that writes declares, after reading and accepting its inputs and before
/// it creates anything or starts the work, every file it read (case, recording, study and
/// its base case, shard, report files) and everything it will write or replace: an output
/// folder with the entries of it the command owns (io/publish.hpp; VALIDATION_RECORD is
/// always counted), or single output files. check() compares them by file identity
/// (device and inode, through symbolic links, so a symlink or a hard link to the input is
/// the input) and refuses, naming both paths:
///  * an output file that is an input;
///  * an owned entry of the output folder that is an input, or an owned folder (plots/)
///    that holds an input (it is replaced whole);
///  * an output folder that is an input.
/// Entries of the output folder the command does not own are never touched
/// (`report DIR` reads DIR/report.json and writes DIR/index.html beside it).
/// Input paths go into the JSON documents (/case/file, a shard's identity, run.json): an
/// input path that is not valid UTF-8 is refused (JSON cannot hold it; the old code crashed
/// after the whole run), its bad byte shown as \xNN. Output paths are never recorded: any
/// bytes work. Refusals are OutputError (InputError for an input's path): CLI exit 2,
/// nothing written.
#include <filesystem>
#include <string>
#include <vector>

namespace platalign {

class OutputGuard {
 public:
  /// A file (or folder) the command read.
  OutputGuard& input(const std::filesystem::path& path);
  OutputGuard& inputs(const std::vector<std::string>& paths);
  /// An output folder and its entries (relative paths) the command writes or replaces.
  OutputGuard& folder(const std::filesystem::path& dir,
                      const std::vector<std::filesystem::path>& owned);
  /// A single output file the command writes or replaces.
  OutputGuard& file(const std::filesystem::path& path);
  /// Throws OutputError when an output would replace an input, InputError when an input's
  /// path is not valid UTF-8.
  void check() const;

 private:
  struct Folder {
    std::filesystem::path dir;
    std::vector<std::filesystem::path> owned;
  };
  std::vector<std::filesystem::path> inputs_;
  std::vector<Folder> folders_;
  std::vector<std::filesystem::path> files_;
};

/// The offset of the first byte of `text` that is not part of valid UTF-8, or npos.
std::size_t invalid_utf8_at(const std::string& text);

/// `text` with every byte that is not valid UTF-8 written as \xNN (for messages).
std::string utf8_escaped(const std::string& text);

}  // namespace platalign
