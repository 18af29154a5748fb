# Writes the version header at build time (not only at configure time), so the git
# revision in every output names the commit that was actually built.
#   cmake -DSRC=<repo> -DOUT=<header> -DVERSION=<X.Y.Z> -P version.cmake
# VERSION is the semantic version of project() in the top-level CMakeLists.txt; the
# revision is the abbreviated commit (`-dirty` with uncommitted changes to tracked files),
# "unknown" outside a git checkout.
set(revision "unknown")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --abbrev=7 --exclude=*
                  WORKING_DIRECTORY ${SRC} OUTPUT_VARIABLE described
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
  if(rc EQUAL 0 AND described)
    set(revision "${described}")
  endif()
endif()
set(text "#pragma once
/// Generated at build time by cmake/version.cmake: the version in every output.
namespace platalign {
/// The semantic version (top-level CMakeLists.txt project()).
inline constexpr const char* kProjectVersion = \"${VERSION}\";
/// The git revision built: abbreviated commit, `-dirty` with local changes, or unknown.
inline constexpr const char* kGitRevision = \"${revision}\";
/// Both, as printed by --version and written to every report: `X.Y.Z (git REV)`.
inline constexpr const char* kVersion = \"${VERSION} (git ${revision})\";
}  // namespace platalign
")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
else()
  set(old "")
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
