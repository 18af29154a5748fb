# version.hpp: the semantic version and the git revision built, refreshed at every build.
set(PLATALIGN_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/version.hpp)
add_custom_target(platalign_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${PLATALIGN_VERSION_HEADER}
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${PLATALIGN_VERSION_HEADER}
  COMMENT "platalign version header")

# The paper's Table 2 (data/paper_table2.json) and its claims (data/paper_claims.json)
# are data, compiled in as strings.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/data/paper_table2.json PLATALIGN_PAPER_TABLE2)
configure_file(data/paper_table2.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/paper_table2.hpp @ONLY)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/data/paper_claims.json PLATALIGN_PAPER_CLAIMS)
configure_file(data/paper_claims.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/paper_claims.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS data/paper_table2.json
                                                              data/paper_claims.json)

# The sensor grade presets (cases/grades/*.json, the value of /grade) are data files,
# compiled in the same way so that the binary needs no data directory.
file(GLOB PLATALIGN_GRADE_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/cases/grades/*.json)
list(SORT PLATALIGN_GRADE_FILES)
set(PLATALIGN_GRADE_ENTRIES "")
foreach(grade_file IN LISTS PLATALIGN_GRADE_FILES)
  get_filename_component(grade_name ${grade_file} NAME_WE)
  file(READ ${grade_file} grade_text)
  string(APPEND PLATALIGN_GRADE_ENTRIES
         "    {\"${grade_name}\", R\"PLATALIGN_JSON(${grade_text})PLATALIGN_JSON\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${grade_file})
endforeach()
configure_file(data/grades.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/grades.hpp @ONLY)

# The input/output floor shared by the simulator and the report layer: the one JSON
# reader, the number formatter, atomic file writes. Depends on nlohmann_json only.
add_library(platalign_io
  io/json_reader.cpp
  io/format.cpp
  io/files.cpp
  io/output_guard.cpp
  io/publish.cpp
  io/random_token.cpp
  io/report_schema.cpp
)
target_include_directories(platalign_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(platalign_io PUBLIC nlohmann_json::nlohmann_json PRIVATE platalign_warnings)
target_compile_features(platalign_io PUBLIC cxx_std_20)

add_library(platalign_core
  case.cpp
  case_ranges.cpp
  case_reference.cpp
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
  fine_augmented.cpp
  scoring.cpp
  alignment.cpp
  shard.cpp
  stats.cpp
  heap.cpp
  mc_stats.cpp
  montecarlo.cpp
  montecarlo_memory.cpp
  progress.cpp
  verdict.cpp
  report_check.cpp
  claims.cpp
  predictions.cpp
  covariance_analysis.cpp
  observability.cpp
  observability_report.cpp
  design.cpp
  covariance_report.cpp
  tuning.cpp
  report.cpp
  run_record.cpp
  trace.cpp
  recording.cpp
  recording_consistency.cpp
  bench.cpp
  study.cpp
  sweep.cpp
  sweep_covariance.cpp
  budget.cpp
)
target_include_directories(platalign_core PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(platalign_core
  PUBLIC platalign_io Eigen3::Eigen nlohmann_json::nlohmann_json SUNDIALS::cvode SUNDIALS::nvecserial
         Threads::Threads
  PRIVATE platalign_warnings)
target_compile_features(platalign_core PUBLIC cxx_std_20)
add_dependencies(platalign_core platalign_version)

# The reporting layer: report.json -> HTML/Markdown pages and gnuplot figures. It reads
# the document through platalign_io only; nothing of the simulator (no case.hpp,
# montecarlo.hpp, cvode.hpp, Eigen, SUNDIALS) is visible to it.
add_library(platalign_report
  report/page.cpp
  report/cells.cpp
  report/layout.cpp
  report/figures.cpp
  report/case_page.cpp
  report/compare_page.cpp
  report/study_page.cpp
  report/html_report.cpp
  report/plots.cpp
  report/budget_page.cpp
  report/observability_page.cpp
  report/design_page.cpp
)
target_include_directories(platalign_report PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(platalign_report PUBLIC platalign_io PRIVATE platalign_warnings)
target_compile_features(platalign_report PUBLIC cxx_std_20)
add_dependencies(platalign_report platalign_version)

# The MPI backend (distributed.hpp): with MPI when PLATALIGN_MPI is ON, else the same
# interface for a job of one process.
if(PLATALIGN_MPI)
  add_executable(platalign cli/main.cpp cli/commands.cpp distributed_mpi.cpp)
  target_link_libraries(platalign PRIVATE MPI::MPI_CXX)
  target_compile_definitions(platalign PRIVATE PLATALIGN_MPI=1)
else()
  add_executable(platalign cli/main.cpp cli/commands.cpp distributed_serial.cpp)
endif()
target_link_libraries(platalign PRIVATE platalign_core platalign_report platalign_warnings CLI11::CLI11)
install(TARGETS platalign RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
