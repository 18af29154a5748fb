#pragma once
/// \file files.hpp
/// Output files and process facts shared by the simulator side and the report layer.
#include <string>

namespace platalign {

/// Write text to path atomically: a temporary file in the same directory, flushed,
/// then renamed over the target (an interrupted run leaves no half file). Parent
/// directories are created. The temporary (`.platalign-<16 random hex digits>.tmp`, a short name)
/// is removed on every failure. A write that fails (a full disk: ENOSPC) throws OutputError
/// (io/publish.hpp; CLI exit 2) naming the file as published and the error; throws
/// Interrupted, writing nothing, once SIGINT/SIGTERM was received.
void write_file_atomic(const std::string& path, const std::string& text);

/// Peak resident set size of this process (MB), from /proc/self/status (VmHWM).
double peak_rss_mb();

}  // namespace platalign
