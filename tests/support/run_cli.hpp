#pragma once
/// Shared test support: run the built `platalign` executable and capture what it did.
/// Needs PLATALIGN_BINARY_DIR (set for every test by tests/CMakeLists.txt).
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace platalign::test {

/// The executable under test.
inline std::string cli_path() { return PLATALIGN_BINARY_DIR "/src/platalign"; }

struct CliResult {
  int status = -1;     ///< exit status; -1 if it did not exit normally
  std::string output;  ///< stdout + stderr, interleaved as written
};

/// A shell command line (e.g. `ulimit -v N; <cli_path()> ...`), stdout and stderr captured
/// together.
inline CliResult run_shell(const std::string& command) {
  CliResult r;
  const std::string cmd = "{ " + command + " ; } 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) throw std::runtime_error("cannot start: " + cmd);
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) r.output += buf;
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

/// `platalign <args>` through the shell (args are pasted as they are), stdout and stderr
/// captured together.
inline CliResult run_cli(const std::string& args) {
  std::string command = cli_path();  // appended, not a + chain: no GCC 12 false -Wrestrict
  command += ' ';
  command += args;
  return run_shell(command);
}

/// run_cli under coreutils `timeout`: killed after `seconds` (status 124, or 137 if it
/// ignored SIGTERM for 5 s more), so a hang is a failed assertion, not a stuck suite.
inline CliResult run_cli_with_timeout(const std::string& args, int seconds) {
  return run_shell("timeout -k 5 " + std::to_string(seconds) + " " + cli_path() + " " + args);
}

/// The exit status of `platalign <args>` alone, its output discarded.
inline int cli_status(const std::string& args) { return run_cli(args).status; }

}  // namespace platalign::test
