# Boost.Test executables, one per src/ module (tests/test_<module>.cpp), labelled.
function(platalign_add_test name label)
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
    return()
  endif()
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE platalign_core platalign_report platalign_warnings Boost::unit_test_framework)
  target_compile_definitions(${name} PRIVATE
    PLATALIGN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PLATALIGN_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name} --log_level=test_suite --report_level=short)
  set_tests_properties(${name} PROPERTIES LABELS "${label}")
endfunction()

foreach(module rotation earth rng case sensors truth cvode coarse fine alignment stats montecarlo report verdict trace html_report cli)
  platalign_add_test(test_${module} unit)
endforeach()
include(${CMAKE_CURRENT_SOURCE_DIR}/crosscheck.cmake OPTIONAL)
platalign_add_test(test_acceptance acceptance)
if(TARGET test_cli)
  add_dependencies(test_cli platalign)  # it runs the executable
endif()
