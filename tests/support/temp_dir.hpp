#pragma once
/// Shared test support: scratch directories under the system temp directory.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace platalign::test {

/// temp/<prefix><stem>_<pid>: one fixed name per test process and stem, so a test can
/// rebuild the name to clean up after itself.
inline std::filesystem::path process_temp_path(const std::string& prefix, const std::string& stem) {
  return std::filesystem::temp_directory_path() /
         (prefix + stem + "_" + std::to_string(::getpid()));
}

/// process_temp_path(prefix, stem), emptied and created; the caller removes it.
inline std::filesystem::path fresh_dir(const std::string& prefix, const std::string& stem) {
  const std::filesystem::path d = process_temp_path(prefix, stem);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// A new empty directory, unique within the process, removed with everything in it when
/// the object goes out of scope.
struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& prefix = "platalign_tmp_") {
    path = std::filesystem::temp_directory_path() /
           (prefix + std::to_string(::getpid()) + "_" + std::to_string(counter()++));
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  static int& counter() {
    static int c = 0;
    return c;
  }
  /// Write `text` to path/name; returns the file's path.
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name) << text;
    return (path / name).string();
  }
};

/// The whole content of a text file ("" if it cannot be read).
inline std::string slurp(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace platalign::test
