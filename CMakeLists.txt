cmake_minimum_required(VERSION 3.25)
project(platalign VERSION 1.0.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PLATALIGN_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(PLATALIGN_CROSSCHECK "Register the GNU Octave cross-check tests (label crosscheck; needs octave-cli)" ON)

# ccache, where installed (scripts/setup does): a rebuild of unchanged sources, in this
# checkout or another clone, is a cache hit. PLATALIGN_CCACHE=OFF builds without it.
find_program(PLATALIGN_CCACHE_PROGRAM ccache)
option(PLATALIGN_CCACHE "Compile through ccache when it is installed" ON)
if(PLATALIGN_CCACHE AND PLATALIGN_CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${PLATALIGN_CCACHE_PROGRAM})
endif()

include(CTest)
include(GNUInstallDirs)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED COMPONENTS cvode nvecserial)
find_package(nlohmann_json 3.2 REQUIRED)
find_package(Boost 1.74 REQUIRED CONFIG COMPONENTS unit_test_framework)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# The MPI backend (src/distributed.hpp, docs/distributed.md): ON where MPI is found
# (scripts/setup installs Open MPI); OFF builds and passes all the same, with one process.
# The C API from C++ (no deprecated C++ bindings).
set(MPI_CXX_SKIP_MPICXX TRUE)
find_package(MPI COMPONENTS CXX QUIET)
option(PLATALIGN_MPI "Build the MPI backend (mpirun -np N platalign run)" ${MPI_CXX_FOUND})
if(PLATALIGN_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "PLATALIGN_MPI is ON but no MPI was found. Install Open MPI (libopenmpi-dev, "
                      "openmpi-bin: scripts/setup does), or configure with -DPLATALIGN_MPI=OFF.")
endif()
message(STATUS "platalign: MPI backend ${PLATALIGN_MPI}")
if(BUILD_TESTING AND PLATALIGN_CROSSCHECK)
  find_program(OCTAVE_CLI octave-cli)
  if(NOT OCTAVE_CLI)
    message(FATAL_ERROR "PLATALIGN_CROSSCHECK is ON but octave-cli was not found. Install GNU Octave "
                        "(scripts/setup does), or configure with -DPLATALIGN_CROSSCHECK=OFF to build and "
                        "run the C++ tests without the Octave cross-check.")
  endif()
endif()

add_library(platalign_warnings INTERFACE)
target_compile_options(platalign_warnings INTERFACE -Wall -Wextra -Wpedantic)
# No fused multiply-adds formed by the compiler, whatever -march a builder adds: the runs
# side by side in vector registers (src/fine_kernel.hpp, src/linalg.hpp) give each run's
# scalar numbers bit for bit only if both paths round every product (GCC contracts by
# default once FMA instructions are enabled, even with -std=c++20).
target_compile_options(platalign_warnings INTERFACE -ffp-contract=off)
if(PLATALIGN_SANITIZE)
  target_compile_options(platalign_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(platalign_warnings INTERFACE -fsanitize=address,undefined)
endif()

add_subdirectory(src)

# `cmake --install build --prefix P`: P/bin/platalign (src/CMakeLists.txt), every case file
# (cases/**/*.json, the grades included) in P/share/platalign/cases, and README.md,
# LICENSE and docs/ in P/share/doc/platalign (tests/install.cmake checks the tree).
install(DIRECTORY cases/ DESTINATION ${CMAKE_INSTALL_DATADIR}/platalign/cases
        FILES_MATCHING PATTERN "*.json")
install(FILES README.md LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)

if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
