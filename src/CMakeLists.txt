configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/version.hpp @ONLY)

add_library(platalign_core
  case.cpp
  cvode.cpp
  earth.cpp
  rng.cpp
  rotation.cpp
  sensors.cpp
  truth.cpp
  coarse.cpp
  fine.cpp
  alignment.cpp
  stats.cpp
  montecarlo.cpp
  verdict.cpp
  report.cpp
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

add_executable(platalign cli/main.cpp cli/commands.cpp)
target_link_libraries(platalign PRIVATE platalign_core platalign_warnings CLI11::CLI11)
