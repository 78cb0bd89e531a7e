# mesogran_dem: the DEM engine. Needs only Eigen: no deal.II, no HDF5.
add_library(mesogran_dem
  grains.cpp neighbor_list.cpp forces.cpp integrator.cpp timestep.cpp
  simulation.cpp packing.cpp preparation.cpp contacts.cpp contact/model.cpp)
target_include_directories(mesogran_dem PUBLIC ${PROJECT_SOURCE_DIR})
find_package(OpenMP REQUIRED COMPONENTS CXX)
target_link_libraries(mesogran_dem PUBLIC mesogran_base Eigen3::Eigen PRIVATE OpenMP::OpenMP_CXX)
target_compile_features(mesogran_dem PUBLIC cxx_std_17)
set_target_properties(mesogran_dem PROPERTIES CXX_STANDARD 20)
# No errno from sqrt: lets the integrator vectorise and keeps branches out of the force loop.
target_compile_options(mesogran_dem PRIVATE ${MESOGRAN_WARNINGS} -fno-math-errno)
# GCC tunes this CPU as znver1 and keeps vectors at 128 bits; 256 makes the integrator 15% faster.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-mprefer-vector-width=256 MESOGRAN_HAS_VECTOR_WIDTH)
if(MESOGRAN_NATIVE AND MESOGRAN_HAS_VECTOR_WIDTH)
  target_compile_options(mesogran_dem PRIVATE -mprefer-vector-width=256)
endif()

if(NOT MESOGRAN_SANITIZE)
  add_subdirectory(io)
endif()
