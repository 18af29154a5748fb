#include "io/output_guard.hpp"

#include <sys/stat.h>

#include <cstdio>
#include <utility>

#include "io/publish.hpp"  // OutputError, kValidationRecordFile

namespace platalign {

namespace fs = std::filesystem;

namespace {

struct Identity {
  dev_t dev = 0;
  ino_t ino = 0;
  bool operator==(const Identity& o) const { return dev == o.dev && ino == o.ino; }
};

/// stat (through symbolic links) of p, or false when it does not exist.
bool identity_of(const fs::path& p, Identity& id) {
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) return false;
  id = {st.st_dev, st.st_ino};
  return true;
}

/// The folders an input lies in: the parents of its absolute path as written and of its
/// real path, each by identity.
std::vector<Identity> folders_holding(const fs::path& input) {
  std::vector<Identity> out;
  std::error_code ec;
  const fs::path as_written = fs::absolute(input, ec).lexically_normal();
  const fs::path real = fs::weakly_canonical(input, ec);
  for (const fs::path& start : {as_written, real}) {
    if (start.empty()) continue;
    for (fs::path p = start.parent_path(); !p.empty(); p = p.parent_path()) {
      Identity id;
      if (identity_of(p, id)) out.push_back(id);
      if (p == p.root_path()) break;
    }
  }
  return out;
}

std::string shown(const fs::path& p) { return utf8_escaped(p.string()); }

/// An input's path goes into the documents (/case/file, a shard's identity, run.json): JSON
/// cannot hold a byte that is not UTF-8 (an output's path is never recorded).
void require_utf8(const fs::path& p) {
  const std::string s = p.string();
  const std::size_t at = invalid_utf8_at(s);
  if (at == std::string::npos) return;
  char byte[8];
  std::snprintf(byte, sizeof byte, "\\x%02X", static_cast<unsigned char>(s[at]));
  throw InputError("input " + shown(p) + ": the path is not valid UTF-8 (byte " + byte +
                   " at offset " + std::to_string(at) +
                   "); platalign records paths in its JSON documents: rename it or "
                   "name it through a link whose path is UTF-8");
}

}  // namespace

std::size_t invalid_utf8_at(const std::string& text) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned char c = s[i];
    std::size_t len = 0;
    unsigned lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
    if (c < 0x80)
      len = 1;
    else if (c >= 0xC2 && c <= 0xDF)
      len = 2;
    else if (c >= 0xE0 && c <= 0xEF)
      len = 3, lo = c == 0xE0 ? 0xA0 : 0x80, hi = c == 0xED ? 0x9F : 0xBF;
    else if (c >= 0xF0 && c <= 0xF4)
      len = 4, lo = c == 0xF0 ? 0x90 : 0x80, hi = c == 0xF4 ? 0x8F : 0xBF;
    else
      return i;
    if (i + len > n) return i;
    for (std::size_t k = 1; k < len; ++k) {
      const unsigned b = s[i + k];
      if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xBF)) return i;
    }
    i += len;
  }
  return std::string::npos;
}

std::string utf8_escaped(const std::string& text) {
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    const std::size_t bad = invalid_utf8_at(text.substr(i));
    if (bad == std::string::npos) {
      out += text.substr(i);
      break;
    }
    out += text.substr(i, bad);
    char byte[8];
    std::snprintf(byte, sizeof byte, "\\x%02X", static_cast<unsigned char>(text[i + bad]));
    out += byte;
    i += bad + 1;
  }
  return out;
}

OutputGuard& OutputGuard::input(const fs::path& path) {
  inputs_.push_back(path);
  return *this;
}

OutputGuard& OutputGuard::inputs(const std::vector<std::string>& paths) {
  for (const std::string& p : paths) inputs_.emplace_back(p);
  return *this;
}

OutputGuard& OutputGuard::folder(const fs::path& dir, const std::vector<fs::path>& owned) {
  Folder f{dir, owned};
  f.owned.emplace_back(kValidationRecordFile);  // --record writes it
  folders_.push_back(std::move(f));
  return *this;
}

OutputGuard& OutputGuard::file(const fs::path& path) {
  files_.push_back(path);
  return *this;
}

void OutputGuard::check() const {
  for (const fs::path& p : inputs_) require_utf8(p);
  struct Read {
    const fs::path* path;
    Identity id;
    std::vector<Identity> holders;
  };
  std::vector<Read> read;
  for (const fs::path& p : inputs_) {
    Identity id;
    if (identity_of(p, id)) read.push_back({&p, id, folders_holding(p)});
  }
  auto refuse = [](const std::string& what, const fs::path& out, const std::string& how,
                   const fs::path& in) {
    throw OutputError(what + shown(out) + how + shown(in) +
                      ": an output never replaces an input; choose another output path");
  };
  for (const fs::path& f : files_) {
    Identity id;
    if (!identity_of(f, id)) continue;
    for (const Read& r : read)
      if (r.id == id) refuse("output file ", f, " is the input ", *r.path);
  }
  for (const Folder& f : folders_) {
    Identity dir;
    if (!identity_of(f.dir, dir)) continue;  // a new folder holds nothing yet
    for (const Read& r : read)
      if (r.id == dir) refuse("output folder ", f.dir, " is the input ", *r.path);
    for (const fs::path& rel : f.owned) {
      const fs::path entry = f.dir / rel;
      Identity id;
      if (!identity_of(entry, id)) continue;
      for (const Read& r : read) {
        if (r.id == id)
          refuse("output ", entry, " (this command replaces it) is the input ", *r.path);
        for (const Identity& h : r.holders)
          if (h == id)
            refuse("output folder ", entry, " (this command replaces it whole) holds the input ",
                   *r.path);
      }
    }
  }
}

}  // namespace platalign
