# mesogran_fem: the deal.II continuum model. Knows nothing of grains: it must not link dem.
add_library(mesogran_fem INTERFACE)
target_link_libraries(mesogran_fem INTERFACE deal.ii)
target_include_directories(mesogran_fem INTERFACE ${DEAL_II_INCLUDE_DIRS})
