# Boost.Test executables, one per src/ module, labelled. By default tests/<name>.cpp
# linked with the whole library; SOURCE names a file in a subdirectory (tests mirror
# src/: tests/io/ for src/io/) and LIBS the libraries it needs (the io tests link
# platalign_io alone, which proves the layer stands on its own).
# In Release and RelWithDebInfo builds the test files are compiled at -Og: they are glue around
# the library (built at -O3, as shipped), and -O3's code generation for the templates they
# instantiate (json, Boost.Test, Eigen) was most of their compile time (test_cli.cpp: 33 s
# at -O3, 14 s at -Og). Without -ffast-math or -march the level changes no floating-point
# result. (A precompiled header of Boost.Test, Eigen and json was measured too: no gain,
# parsing is a tenth of a test's compile time.)
set(PLATALIGN_TEST_OPTIONS $<$<CONFIG:Release,RelWithDebInfo>:-Og>)

function(platalign_add_test name label)
  cmake_parse_arguments(PARSE_ARGV 2 ARG "" "SOURCE" "LIBS")
  if(NOT ARG_SOURCE)
    set(ARG_SOURCE ${name}.cpp)
  endif()
  if(NOT ARG_LIBS)
    set(ARG_LIBS platalign_core platalign_report)
  endif()
  # A listed module without its file is a configure error, not a silently missing test.
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${ARG_SOURCE})
    message(FATAL_ERROR "platalign_add_test(${name}): tests/${ARG_SOURCE} does not exist. "
                        "Add the file or remove ${name} from the list in tests/CMakeLists.txt.")
  endif()
  add_executable(${name} ${ARG_SOURCE})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} platalign_warnings Boost::unit_test_framework)
  target_compile_definitions(${name} PRIVATE
    PLATALIGN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PLATALIGN_BINARY_DIR="${PROJECT_BINARY_DIR}")
  target_compile_options(${name} PRIVATE ${PLATALIGN_TEST_OPTIONS})
  add_test(NAME ${name} COMMAND ${name} --log_level=test_suite --report_level=short)
  set_tests_properties(${name} PROPERTIES LABELS "${label}")
endfunction()

platalign_add_test(test_json_reader unit SOURCE io/test_json_reader.cpp LIBS platalign_io)
platalign_add_test(test_publish unit SOURCE io/test_publish.cpp LIBS platalign_io)
platalign_add_test(test_output_guard unit SOURCE io/test_output_guard.cpp LIBS platalign_io)
platalign_add_test(test_html_report unit SOURCE report/test_html_report.cpp)
foreach(module rotation earth rng heap case case_reference timeline sensors sensor_noise tuning truth cvode
               linalg coarse fine_model fine fine_augmented scoring alignment stats
               mc_stats montecarlo progress verdict claims predictions covariance_analysis observability report
               run_record trace recording design bench budget cli sweep sweep_cli shard)
  platalign_add_test(test_${module} unit)
endforeach()
# docs/case.schema.json checked by an independent JSON Schema implementation
# (python3-jsonschema for Debian's python3, installed by scripts/setup); the test skips
# (exit 77, with a message) where the module is missing.
find_program(PLATALIGN_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(PLATALIGN_SYSTEM_PYTHON3)
  add_test(NAME test_case_schema_jsonschema
           COMMAND ${PLATALIGN_SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/case_schema_check.py
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(test_case_schema_jsonschema PROPERTIES LABELS unit SKIP_RETURN_CODE 77)
  # The HTML report rendered by headless Chromium (tests/report/page_render_check.py) and
  # checked as a reader sees it at 1400 and 412 px: height, size, figures inside their cells,
  # captions, smallest text, figures side by side / stacked. The baseline page is written
  # afresh from the committed report.json; the fixture tests prove the checker can fail.
  # All skip (exit 77, with a message) without chromium.
  set(PLATALIGN_RENDER_CHECK ${PLATALIGN_SYSTEM_PYTHON3}
                             ${CMAKE_CURRENT_SOURCE_DIR}/report/page_render_check.py)
  add_test(NAME test_report_render
           COMMAND ${PLATALIGN_RENDER_CHECK} --platalign $<TARGET_FILE:platalign>
                   --report-json ${PROJECT_SOURCE_DIR}/reports/paper_baseline/report.json
                   --workdir ${CMAKE_CURRENT_BINARY_DIR}/report-render --min-figures 24)
  # A second page, another case's (its long name, its designed schedule): the layout
  # checks only (the height and size limits are the baseline's).
  add_test(NAME test_report_render_designed
           COMMAND ${PLATALIGN_RENDER_CHECK} --platalign $<TARGET_FILE:platalign>
                   --report-json
                   ${PROJECT_SOURCE_DIR}/reports/designs/full_error_model_designed/report.json
                   --workdir ${CMAKE_CURRENT_BINARY_DIR}/report-render-designed
                   --max-height 100000 --max-bytes 100000000 --min-figures 24)
  add_test(NAME test_report_render_rejects_bad_page
           COMMAND ${PLATALIGN_RENDER_CHECK}
                   --html ${CMAKE_CURRENT_SOURCE_DIR}/report/fixtures/bad_page.html --max-height 3000
                   --expect-fail overflow,phone_overflow,caption,text,height)
  add_test(NAME test_report_render_accepts_good_page
           COMMAND ${PLATALIGN_RENDER_CHECK}
                   --html ${CMAKE_CURRENT_SOURCE_DIR}/report/fixtures/good_page.html --max-height 3000)
  set_tests_properties(test_report_render test_report_render_designed
                       test_report_render_rejects_bad_page
                       test_report_render_accepts_good_page
                       PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 300)
else()
  message(STATUS "no /usr/bin/python3: test_case_schema_jsonschema and test_report_render* are not registered")
endif()
if(PLATALIGN_CROSSCHECK)
  include(${CMAKE_CURRENT_SOURCE_DIR}/crosscheck.cmake)
endif()
# The layers of src/ (io <- core <- report; estimators blind to the truth), on the
# sources' include lines.
add_test(NAME test_layering COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR}/src
                                    -P ${CMAKE_CURRENT_SOURCE_DIR}/layering.cmake)
set_tests_properties(test_layering PROPERTIES LABELS unit)
# history.csv loads with numpy.loadtxt and Octave csvread (skipped, saying why, without them).
include(${CMAKE_CURRENT_SOURCE_DIR}/history_csv.cmake)
# `cmake --install` into a scratch prefix: the binary, the cases, the docs, LICENSE.
add_test(NAME test_install COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR}
                                   -DSRC=${PROJECT_SOURCE_DIR}
                                   -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/install-test
                                   -P ${CMAKE_CURRENT_SOURCE_DIR}/install.cmake)
set_tests_properties(test_install PROPERTIES LABELS unit TIMEOUT 120)
platalign_add_test(test_robustness robustness)
platalign_add_test(test_robustness_reports robustness)
if(TARGET test_robustness_reports)
  add_dependencies(test_robustness_reports platalign)  # it runs the executable
endif()
if(TARGET test_robustness)
  add_dependencies(test_robustness platalign)  # it runs the executable
endif()
# The output folder and files (issue 33: ownership, mount points, inputs never replaced).
platalign_add_test(test_robustness_outputs robustness)
if(TARGET test_robustness_outputs)
  add_dependencies(test_robustness_outputs platalign)
endif()
# Recordings a careless user or a real logger gives to align and run-one (issue 33).
platalign_add_test(test_recording_consistency unit)
platalign_add_test(test_robustness_recording robustness)
if(TARGET test_robustness_recording)
  add_dependencies(test_robustness_recording platalign)  # it runs the executable
endif()
platalign_add_test(test_acceptance acceptance)
# Shards, merge and (with the MPI backend) mpirun -np 1, 2, 3 through the executable.
platalign_add_test(test_distributed distributed)
if(TARGET test_distributed)
  add_dependencies(test_distributed platalign)
  # Open MPI refuses root without these (CI runs as root); harmless otherwise.
  set_tests_properties(test_distributed PROPERTIES TIMEOUT 600
                       ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  if(PLATALIGN_MPI)
    target_compile_definitions(test_distributed PRIVATE
                               PLATALIGN_TEST_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  endif()
endif()
foreach(cli_test test_cli test_sweep_cli)
  if(TARGET ${cli_test})
    add_dependencies(${cli_test} platalign)  # it runs the executable
  endif()
endforeach()
