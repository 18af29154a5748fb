# version.hpp: `git describe` of the tree being built, refreshed at every build.
set(PLATALIGN_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/version.hpp)
add_custom_target(platalign_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${PLATALIGN_VERSION_HEADER}
          -DFALLBACK=v${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${PLATALIGN_VERSION_HEADER}
  COMMENT "platalign version header")

# The paper's Table 2 is data (data/paper_table2.json), compiled in as a string.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/data/paper_table2.json PLATALIGN_PAPER_TABLE2)
configure_file(data/paper_table2.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/paper_table2.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS data/paper_table2.json)

add_library(platalign_core
  case.cpp
  timeline.cpp
  cvode.cpp
  earth.cpp
  rng.cpp
  rotation.cpp
  sensors.cpp
  truth.cpp
  coarse.cpp
  fine_model.cpp
  fine.cpp
  scoring.cpp
  alignment.cpp
  stats.cpp
  montecarlo.cpp
  verdict.cpp
  claims.cpp
  predictions.cpp
  report.cpp
  run_record.cpp
  trace.cpp
  plots.cpp
  html_report.cpp
)
target_include_directories(platalign_core PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(platalign_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json SUNDIALS::cvode SUNDIALS::nvecserial
         Threads::Threads
  PRIVATE platalign_warnings)
target_compile_features(platalign_core PUBLIC cxx_std_20)
add_dependencies(platalign_core platalign_version)

add_executable(platalign cli/main.cpp cli/commands.cpp)
target_link_libraries(platalign PRIVATE platalign_core platalign_warnings CLI11::CLI11)
