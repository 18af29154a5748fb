# Cross-check of the C++ against the independent GNU Octave reference (reference/README.md).
#
# include()d from tests/CMakeLists.txt when PLATALIGN_CROSSCHECK is ON (target `platalign`
# exists, PROJECT_SOURCE_DIR = repo root).  All tests carry LABELS crosscheck:  ctest -L crosscheck --output-on-failure  (-V
# shows the measured worst differences of the passing tests too).
#
# This file is ALSO the wrapper script of the perturbation tests, run as
#   cmake -DXC_OCTAVE=... -DXC_SCRIPT=... -DXC_TRACE=... -DXC_PERTURB=... -P crosscheck.cmake
# A perturbed run must exit with status exactly 1 (= "a check failed").  crosscheck.m exits
# 3 on an Octave error and 2 on a usage error, so a crash is never counted as "detected".

if(CMAKE_SCRIPT_MODE_FILE)
  # ---- script mode: run crosscheck.m with a perturbation, require exit status 1 ----
  foreach(v XC_OCTAVE XC_SCRIPT XC_TRACE XC_PERTURB)
    if(NOT DEFINED ${v})
      message(FATAL_ERROR "crosscheck.cmake -P: ${v} not set")
    endif()
  endforeach()
  execute_process(
    COMMAND "${XC_OCTAVE}" --no-gui "${XC_SCRIPT}" "${XC_TRACE}" "--perturb=${XC_PERTURB}"
    RESULT_VARIABLE xc_rc)
  if(xc_rc STREQUAL "1")
    message(STATUS "perturbation ${XC_PERTURB}: crosscheck FAILED with exit status 1, as required (detected)")
  else()
    message(FATAL_ERROR "perturbation ${XC_PERTURB}: crosscheck exit status '${xc_rc}', expected exactly 1 "
                        "(0 = not detected; 2/3/other = usage error or crash, not a detection)")
  endif()
  return()
endif()

# ---- configure mode: register the tests ----
# OCTAVE_CLI: found (or configure stopped) in the top CMakeLists.txt, PLATALIGN_CROSSCHECK.

set(XC_REF ${PROJECT_SOURCE_DIR}/reference)
set(XC_TRACES ${CMAKE_CURRENT_BINARY_DIR}/traces)
file(MAKE_DIRECTORY ${XC_TRACES})

# Relative tolerance of the filter 1-sigma values.  1e-9 is NOT reachable between two
# correct implementations on torqued cases: a 1e-13 rad change of the initial attitude,
# or 1-ulp changes of the samples, move sigma by 2-5e-9 relative on the 480 s cases and
# by ~1e-7 on a 20 deg/s tilted-axis case (measured, reference/README.md).  "auto" makes
# the reference calibrate itself: 10 x its own disagreement under other rounding.
set(PLATALIGN_XC_TOL_SIGMA auto CACHE STRING "crosscheck: relative tolerance of the fine 1-sigma values (number or auto)")

# 1. the %!test blocks of the reference (exit 1 on any failure)
add_test(NAME octave_unit_tests
         COMMAND ${OCTAVE_CLI} --no-gui ${XC_REF}/run_tests.m
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(octave_unit_tests PROPERTIES LABELS crosscheck TIMEOUT 120)

# 2. traces exported by the C++ and cross-checked by the reference.
set(XC_CASES
  still      ${PROJECT_SOURCE_DIR}/tests/cases/still_errors_off.json
  baseline   ${PROJECT_SOURCE_DIR}/cases/paper_baseline.json
  multi_axis ${PROJECT_SOURCE_DIR}/cases/multi_axis.json
  full_error ${PROJECT_SOURCE_DIR}/cases/full_error_model.json
  period_mean ${PROJECT_SOURCE_DIR}/tests/cases/period_mean_rotating.json
  augmented  ${PROJECT_SOURCE_DIR}/cases/full_error_model_augmented.json)
list(LENGTH XC_CASES xc_n)
math(EXPR xc_last "${xc_n} - 1")
foreach(i RANGE 0 ${xc_last} 2)
  math(EXPR j "${i} + 1")
  list(GET XC_CASES ${i} name)
  list(GET XC_CASES ${j} case)
  set(trace ${XC_TRACES}/${name}.json)
  add_test(NAME export_trace_${name}
           COMMAND $<TARGET_FILE:platalign> export-trace ${case} --out ${trace})
  set_tests_properties(export_trace_${name} PROPERTIES
           LABELS crosscheck FIXTURES_SETUP trace_${name} TIMEOUT 60)
  add_test(NAME crosscheck_${name}
           COMMAND ${OCTAVE_CLI} --no-gui ${XC_REF}/crosscheck.m ${trace}
                   --tol-sigma=${PLATALIGN_XC_TOL_SIGMA})
  set_tests_properties(crosscheck_${name} PROPERTIES
           LABELS crosscheck FIXTURES_REQUIRED trace_${name} TIMEOUT 120)
endforeach()
# The augmented (48-state) trace is the slow one: measured 30 s on one core with
# --tol-sigma=auto (two reference runs, the second with expm: 6 s + 20 s, truth checks 4 s),
# 10 s with a numeric tolerance.  The others take 1-4 s.
set_tests_properties(crosscheck_augmented PROPERTIES TIMEOUT 300)

# 3. the cross-check must be able to fail: perturbed Octave side on the baseline trace,
#    exit status exactly 1 required (wrapper = this file in script mode)
foreach(p accel_bump feedback_sign)
  if(p STREQUAL "accel_bump")
    set(tname crosscheck_detects_accel_bump)
  else()
    set(tname crosscheck_detects_feedback_sign)
  endif()
  add_test(NAME ${tname}
           COMMAND ${CMAKE_COMMAND} -DXC_OCTAVE=${OCTAVE_CLI} -DXC_SCRIPT=${XC_REF}/crosscheck.m
                   -DXC_TRACE=${XC_TRACES}/baseline.json -DXC_PERTURB=${p}
                   -P ${CMAKE_CURRENT_LIST_FILE})
  set_tests_properties(${tname} PROPERTIES
           LABELS crosscheck FIXTURES_REQUIRED trace_baseline TIMEOUT 120)
endforeach()

# 4. independent truth check of the still trace (closed-form C_p_n and f_p, cone)
add_test(NAME truthcheck_still
         COMMAND ${OCTAVE_CLI} --no-gui ${XC_REF}/truthcheck.m ${XC_TRACES}/still.json)
set_tests_properties(truthcheck_still PROPERTIES
         LABELS crosscheck FIXTURES_REQUIRED trace_still TIMEOUT 60)
