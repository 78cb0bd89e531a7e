# apps: the `mesogran` program on top of every library. Uses deal.II's ParameterHandler for
# scene files, hence deal.II's flags (C++17).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_executable(mesogran
  main.cpp parameters.cpp run_directory.cpp plots.cpp bench.cpp rev_study.cpp
  scenes/common.cpp scenes/scene_run.cpp scenes/meso_run.cpp scenes/meso_outputs.cpp scenes/meso_analyze.cpp
  scenes/biaxial.cpp scenes/tilt.cpp scenes/slope.cpp scenes/multiscale.cpp scenes/multiscale_outputs.cpp
  verify/verification.cpp verify/fem_cases.cpp)
target_include_directories(mesogran PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(mesogran mesogran_dem mesogran_dem_io mesogran_analysis mesogran_fem mesogran_coupling CLI11::CLI11
  nlohmann_json::nlohmann_json)
deal_ii_setup_target(mesogran)
target_compile_options(mesogran PRIVATE -Wno-shadow)
