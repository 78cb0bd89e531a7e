# mesogran_dem_io: HDF5/XDMF snapshots, checkpoints and CSV of DEM runs. Kept out of
# mesogran_dem so that the engine itself needs only Eigen. Uses the OpenMPI flavour of
# HDF5, the one deal.II links, so that one program never loads two HDF5 libraries.
set(HDF5_PREFER_PARALLEL TRUE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(MPI REQUIRED COMPONENTS C)
if(NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "mesogran needs the parallel (OpenMPI) HDF5 that deal.II uses: apt-get install libhdf5-openmpi-dev")
endif()
add_library(mesogran_dem_io hdf5_file.cpp output.cpp checkpoint.cpp polygons.cpp)
target_link_libraries(mesogran_dem_io PUBLIC mesogran_dem PRIVATE ${HDF5_C_LIBRARIES} MPI::MPI_C)
target_include_directories(mesogran_dem_io PRIVATE ${HDF5_C_INCLUDE_DIRS})
set_target_properties(mesogran_dem_io PROPERTIES CXX_STANDARD 20)
target_compile_options(mesogran_dem_io PRIVATE ${MESOGRAN_WARNINGS})
