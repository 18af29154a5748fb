# Boost.Test executables, one per src/ module (tests/test_<module>.cpp), labelled.
# A listed module without its file is a configure error, not a silently missing test.
function(platalign_add_test name label)
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
    message(FATAL_ERROR "platalign_add_test(${name}): tests/${name}.cpp does not exist. "
                        "Add the file or remove ${name} from the list in tests/CMakeLists.txt.")
  endif()
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE platalign_core platalign_warnings Boost::unit_test_framework)
  target_compile_definitions(${name} PRIVATE
    PLATALIGN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PLATALIGN_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name} --log_level=test_suite --report_level=short)
  set_tests_properties(${name} PROPERTIES LABELS "${label}")
endfunction()

# alignment and trace have no module test of their own yet (covered through
# test_montecarlo, test_acceptance and the crosscheck's export-trace tests).
foreach(module rotation earth rng case sensors truth cvode coarse fine_model fine stats montecarlo report verdict html_report cli)
  platalign_add_test(test_${module} unit)
endforeach()
if(PLATALIGN_CROSSCHECK)
  include(${CMAKE_CURRENT_SOURCE_DIR}/crosscheck.cmake)
endif()
platalign_add_test(test_acceptance acceptance)
if(TARGET test_cli)
  add_dependencies(test_cli platalign)  # it runs the executable
endif()
