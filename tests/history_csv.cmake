# history.csv loads as a plain numeric matrix: numpy.loadtxt(f, delimiter=",", skiprows=1)
# (Debian's /usr/bin/python3 with python3-numpy) and GNU Octave csvread(f, 1, 0), and its
# rows hold what run.json says (tests/history_csv_numpy.py, tests/history_csv_octave.m).
#
# include()d from tests/CMakeLists.txt: registers history_csv_numpy and history_csv_octave
# (label unit). A loader missing at configure time gives a test that reports itself
# skipped (ctest: "Skipped", with the reason), never one that passes.
#
# This file is also the test driver, run as
#   cmake -DHC_PLATALIGN=... -DHC_CASE=... -DHC_OUT=... -DHC_LOADER=<python3|octave-cli>
#         -DHC_SCRIPT=<checker> -P history_csv.cmake
# `platalign run-one HC_CASE --out HC_OUT`, then the checker on HC_OUT.

if(CMAKE_SCRIPT_MODE_FILE)
  if(DEFINED HC_SKIP)
    message("SKIPPED: ${HC_SKIP}")
    return()
  endif()
  foreach(v HC_PLATALIGN HC_CASE HC_OUT HC_LOADER HC_SCRIPT)
    if(NOT DEFINED ${v})
      message(FATAL_ERROR "history_csv.cmake -P: ${v} not set")
    endif()
  endforeach()
  file(REMOVE_RECURSE "${HC_OUT}")
  execute_process(COMMAND "${HC_PLATALIGN}" run-one "${HC_CASE}" --out "${HC_OUT}"
                  RESULT_VARIABLE rc)
  if(NOT rc STREQUAL "0")
    message(FATAL_ERROR "platalign run-one exited with '${rc}'")
  endif()
  set(options "")
  if(HC_SCRIPT MATCHES "[.]m$")
    set(options --no-gui)
  endif()
  execute_process(COMMAND "${HC_LOADER}" ${options} "${HC_SCRIPT}" "${HC_OUT}" RESULT_VARIABLE rc)
  if(NOT rc STREQUAL "0")
    message(FATAL_ERROR "${HC_LOADER} ${HC_SCRIPT} ${HC_OUT}: exit status '${rc}' (1: a check failed; "
                        "numpy raises, Octave exits 3, on a field that is not a number)")
  endif()
  return()
endif()

# ---- configure mode ----
set(HC_DIR ${CMAKE_CURRENT_BINARY_DIR}/history_csv)
set(HC_CASE ${PROJECT_SOURCE_DIR}/cases/paper_baseline.json)

# Debian's interpreter first (a pyenv or venv python3 on PATH may lack numpy).
find_program(PLATALIGN_PYTHON3 NAMES python3 HINTS /usr/bin
             DOC "python3 with numpy for the history_csv_numpy test")
set(hc_numpy_missing "")
if(NOT PLATALIGN_PYTHON3)
  set(hc_numpy_missing "python3 not found (apt-get install python3-numpy, as scripts/setup does)")
else()
  execute_process(COMMAND ${PLATALIGN_PYTHON3} -c "import numpy" RESULT_VARIABLE hc_rc
                  OUTPUT_QUIET ERROR_QUIET)
  if(NOT hc_rc STREQUAL "0")
    set(hc_numpy_missing "${PLATALIGN_PYTHON3} cannot import numpy (apt-get install python3-numpy, as scripts/setup does)")
  endif()
endif()
# OCTAVE_CLI: the one the crosscheck uses (top-level CMakeLists.txt), found here when the
# crosscheck is off.
find_program(OCTAVE_CLI octave-cli)
set(hc_octave_missing "")
if(NOT OCTAVE_CLI)
  set(hc_octave_missing "octave-cli not found (apt-get install octave, as scripts/setup does)")
endif()

foreach(kind numpy octave)
  set(name history_csv_${kind})
  if(kind STREQUAL "numpy")
    set(missing "${hc_numpy_missing}")
    set(loader "${PLATALIGN_PYTHON3}")
    set(script ${CMAKE_CURRENT_SOURCE_DIR}/history_csv_numpy.py)
  else()
    set(missing "${hc_octave_missing}")
    set(loader "${OCTAVE_CLI}")
    set(script ${CMAKE_CURRENT_SOURCE_DIR}/history_csv_octave.m)
  endif()
  if(missing)
    message(WARNING "${name} is registered as skipped: ${missing}")
    add_test(NAME ${name}
             COMMAND ${CMAKE_COMMAND} "-DHC_SKIP=${missing}" -P ${CMAKE_CURRENT_LIST_FILE})
    set_tests_properties(${name} PROPERTIES LABELS unit SKIP_REGULAR_EXPRESSION "SKIPPED: ")
  else()
    add_test(NAME ${name}
             COMMAND ${CMAKE_COMMAND} -DHC_PLATALIGN=$<TARGET_FILE:platalign> -DHC_CASE=${HC_CASE}
                     -DHC_OUT=${HC_DIR}/${kind} "-DHC_LOADER=${loader}"
                     -DHC_SCRIPT=${script}
                     -P ${CMAKE_CURRENT_LIST_FILE})
    set_tests_properties(${name} PROPERTIES LABELS unit TIMEOUT 120)
  endif()
endforeach()
