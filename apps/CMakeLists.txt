# apps: the `mesogran` program on top of every library. Uses deal.II's ParameterHandler for
# scene files, hence deal.II's flags (C++17).
find_package(CLI11 REQUIRED)

# The commit and the floating-point flags of this build, recorded by every run.
set(MESOGRAN_GIT_COMMIT "unknown")
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/.git)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --abbrev=12
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE MESOGRAN_GIT_COMMIT
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(EXISTS ${PROJECT_SOURCE_DIR}/.git/logs/HEAD)
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/.git/logs/HEAD)
  endif()
endif()
string(TOUPPER "${CMAKE_BUILD_TYPE}" _bt)
set(MESOGRAN_FLOAT_FLAGS "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_bt}}")
if(MESOGRAN_NATIVE)
  string(APPEND MESOGRAN_FLOAT_FLAGS " -march=native")
endif()
string(STRIP "${MESOGRAN_FLOAT_FLAGS}" MESOGRAN_FLOAT_FLAGS)
configure_file(build_info.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/apps/build_info.hpp @ONLY)
find_package(nlohmann_json 3 REQUIRED)
add_executable(mesogran
  main.cpp parameters.cpp run_directory.cpp plots.cpp bench.cpp ensemble.cpp rev_study.cpp localisation_study.cpp localisation_rev.cpp slope_localisation_study.cpp study_checkpoints.cpp
  scenes/common.cpp scenes/sections.cpp scenes/scene_run.cpp scenes/meso_run.cpp scenes/meso_parameters.cpp scenes/meso_catalogue.cpp scenes/meso_outputs.cpp scenes/meso_analyze.cpp scenes/meso_state_io.cpp
  scenes/biaxial.cpp scenes/tilt.cpp scenes/tilt_outputs.cpp scenes/continuum_run.cpp scenes/slope.cpp scenes/multiscale.cpp scenes/multiscale_input.cpp scenes/multiscale_outputs.cpp scenes/multiscale_report.cpp scenes/multiscale_envelope.cpp scenes/multiscale_library.cpp
  verify/verification.cpp verify/case_tools.cpp verify/fem_cases.cpp
  verify/rolling_cases.cpp)
target_include_directories(mesogran PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(mesogran mesogran_dem mesogran_dem_io mesogran_analysis mesogran_fem mesogran_coupling CLI11::CLI11
  nlohmann_json::nlohmann_json)
deal_ii_setup_target(mesogran)
target_compile_options(mesogran PRIVATE -Wno-shadow)
