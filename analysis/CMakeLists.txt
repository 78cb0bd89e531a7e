# mesogran_analysis: meso-analysis of DEM states (grain loops, meso stress/strain, bursts).
# Uses dem only. Its content arrives with the meso-analysis issue; the target exists now
# so that the dependency rules are enforced from the start.
add_library(mesogran_analysis INTERFACE)
target_link_libraries(mesogran_analysis INTERFACE mesogran_dem)
