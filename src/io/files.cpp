#include "io/files.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "io/publish.hpp"
#include "io/random_token.hpp"

namespace platalign {

void write_file_atomic(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  throw_if_interrupted();
  const fs::path target(path);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (target.has_parent_path()) fs::create_directories(folder, ec);
  if (ec)
    throw OutputError("cannot create the folder of " + shown_output_path(target) + ": " +
                      describe_errno(ec.value()));
  // A short temporary name (a legal 255-byte file name must not fail on its temporary's),
  // random: a pid and a counter repeat across containers (pid 1), so a leftover of a
  // killed run would collide with every later write. EEXIST (a chance in 2^64) retried.
  fs::path tmp;
  int fd = -1;
  for (int attempt = 0; attempt < 8 && fd < 0; ++attempt) {
    tmp = folder / (".platalign-" + random_token() + ".tmp");
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0 && errno != EEXIST) break;
  }
  if (fd < 0)
    throw OutputError("cannot write " + shown_output_path(target) + ": " + describe_errno(errno));
  const char* p = text.data();
  std::size_t left = text.size();
  int error = 0;
  while (left > 0 && error == 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error = n < 0 ? errno : EIO;
    } else {
      p += n;
      left -= static_cast<std::size_t>(n);
    }
  }
  if (::close(fd) != 0 && error == 0) error = errno;  // NFS reports a full disk here
  if (error != 0) {
    ::unlink(tmp.c_str());  // nothing half written left behind
    throw OutputError("cannot write " + shown_output_path(target) + ": " + describe_errno(error) +
                      "; nothing was published");
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    ::unlink(tmp.c_str());  // no temporary left behind
    throw fs::filesystem_error("cannot rename", tmp, target, ec);
  }
}

double peak_rss_mb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream s(line.substr(6));
      double kb = 0;
      s >> kb;
      return kb / 1024.0;
    }
  }
  return 0.0;
}

}  // namespace platalign
