# mesogran_coupling: DEM samples at the Gauss points of the FEM model. The only place
# where dem, analysis and fem meet.
find_package(OpenMP REQUIRED COMPONENTS CXX)
add_library(mesogran_coupling rev.cpp rev_library.cpp rev_meso.cpp rev_law.cpp rev_envelope.cpp)
target_include_directories(mesogran_coupling PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mesogran_coupling mesogran_dem mesogran_dem_io mesogran_analysis mesogran_fem
  OpenMP::OpenMP_CXX)
deal_ii_setup_target(mesogran_coupling)
target_compile_options(mesogran_coupling PRIVATE ${MESOGRAN_WARNINGS} -Wno-shadow)
