# Writes the version header at build time (not only at configure time), so the
# `git describe` in every report names the commit that was actually built.
#   cmake -DSRC=<repo> -DOUT=<header> -DFALLBACK=<vX.Y.Z> -P version.cmake
set(version "${FALLBACK}")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --tags
                  WORKING_DIRECTORY ${SRC} OUTPUT_VARIABLE described
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
  if(rc EQUAL 0 AND described)
    set(version "${described}")
  endif()
endif()
set(text "#pragma once\n/// Generated at build time by cmake/version.cmake: the version in every output.\nnamespace platalign {\ninline constexpr const char* kVersion = \"${version}\";\ninline constexpr const char* kProjectVersion = \"${FALLBACK}\";\n}  // namespace platalign\n")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
else()
  set(old "")
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
