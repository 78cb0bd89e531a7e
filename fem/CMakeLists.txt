# mesogran_fem: the deal.II continuum model. Knows nothing of grains: it must not link dem.
add_library(mesogran_fem constitutive.cpp mohr_coulomb.cpp geometry.cpp solid.cpp solid_output.cpp solid_commit.cpp point_law.cpp load_stepping.cpp collapse.cpp boundary.cpp
            second_gradient.cpp second_gradient_path.cpp collective.cpp cell_checkpoint.cpp path_checkpoint.cpp band_profile.cpp localisation.cpp slope_localisation.cpp dissipation.cpp solid_path.cpp anderson.cpp
            noise_floor.cpp solid_arc_length.cpp arc_length.cpp)
target_include_directories(mesogran_fem PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mesogran_fem mesogran_base)
deal_ii_setup_target(mesogran_fem)
target_compile_options(mesogran_fem PRIVATE ${MESOGRAN_WARNINGS} -Wno-shadow)
