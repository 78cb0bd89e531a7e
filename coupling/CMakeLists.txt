# mesogran_coupling: DEM samples at the Gauss points of the FEM model. The only place
# where dem, analysis and fem meet.
add_library(mesogran_coupling INTERFACE)
target_link_libraries(mesogran_coupling INTERFACE mesogran_dem mesogran_analysis mesogran_fem)
