# mesogran_analysis: analyses of DEM states (grain stresses, layer and slope measures, grain
# loops and their meso quantities, bursts, lifespans). Uses dem only: no deal.II, no HDF5.
add_library(mesogran_analysis grain_stress.cpp slope.cpp loops.cpp evolution.cpp
                              geometry.cpp meso_state.cpp meso_increment.cpp meso_map.cpp domain_stats.cpp bursts.cpp
                              burst_catalogue.cpp burst_statistics.cpp lifespan.cpp)
target_link_libraries(mesogran_analysis PUBLIC mesogran_dem)
target_compile_features(mesogran_analysis PUBLIC cxx_std_17)
set_target_properties(mesogran_analysis PROPERTIES CXX_STANDARD 20)
target_compile_options(mesogran_analysis PRIVATE ${MESOGRAN_WARNINGS})
