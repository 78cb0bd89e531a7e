find_package(GTest REQUIRED)
include(GoogleTest)

# Pure-C++ engine tests: these also run under ASan+UBSan (MESOGRAN_SANITIZE).
add_executable(dem_tests test_contact_law.cpp test_neighbors.cpp test_timestep.cpp test_energy.cpp
  test_periodic_gravity.cpp test_preparation.cpp test_rolling.cpp)
target_link_libraries(dem_tests PRIVATE mesogran_dem GTest::gtest_main)
target_compile_options(dem_tests PRIVATE ${MESOGRAN_WARNINGS})
gtest_discover_tests(dem_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "dem.")

add_executable(analysis_tests test_analysis.cpp test_loops.cpp test_meso.cpp test_bursts.cpp)
target_link_libraries(analysis_tests PRIVATE mesogran_analysis GTest::gtest_main)
target_compile_options(analysis_tests PRIVATE ${MESOGRAN_WARNINGS})
gtest_discover_tests(analysis_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "analysis.")

if(MESOGRAN_SANITIZE)
  return()
endif()

if(MESOGRAN_SANITIZED_TESTS_DIR)
  add_test(NAME sanitize.dem_tests COMMAND ${MESOGRAN_SANITIZED_TESTS_DIR}/tests/dem_tests)
  add_test(NAME sanitize.analysis_tests COMMAND ${MESOGRAN_SANITIZED_TESTS_DIR}/tests/analysis_tests)
  set_tests_properties(sanitize.dem_tests sanitize.analysis_tests PROPERTIES
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
endif()

add_executable(io_tests test_restart.cpp test_hdf5_threads.cpp test_output.cpp)
target_link_libraries(io_tests PRIVATE mesogran_dem_io GTest::gtest_main)
gtest_discover_tests(io_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "io.")

if(NOT MESOGRAN_WITH_DEALII)
  return()
endif()

# Continuum model: constitutive laws and their tangents.
add_executable(fem_tests test_constitutive.cpp test_load_stepping.cpp test_dissipation.cpp
  test_band_profile.cpp)
target_link_libraries(fem_tests mesogran_fem GTest::gtest_main)
deal_ii_setup_target(fem_tests)
target_compile_options(fem_tests PRIVATE ${MESOGRAN_WARNINGS} -Wno-shadow)
gtest_discover_tests(fem_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "fem.")

# The plane-strain solver against exact solutions, serial and on two MPI ranks.
add_executable(fem_solver_tests test_solid.cpp test_updated_lagrangian.cpp test_slope_path.cpp)
target_link_libraries(fem_solver_tests mesogran_fem GTest::gtest)
deal_ii_setup_target(fem_solver_tests)
target_compile_options(fem_solver_tests PRIVATE ${MESOGRAN_WARNINGS} -Wno-shadow)
gtest_discover_tests(fem_solver_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "fem.")
add_executable(fem_localisation_tests test_localisation.cpp test_slope_localisation.cpp)
target_link_libraries(fem_localisation_tests mesogran_fem GTest::gtest)
deal_ii_setup_target(fem_localisation_tests)
target_compile_options(fem_localisation_tests PRIVATE ${MESOGRAN_WARNINGS} -Wno-shadow)
gtest_discover_tests(fem_localisation_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "fem."
                     PROPERTIES TIMEOUT 900)
add_executable(fem_second_gradient_tests test_second_gradient.cpp)
target_link_libraries(fem_second_gradient_tests mesogran_fem GTest::gtest)
deal_ii_setup_target(fem_second_gradient_tests)
target_compile_options(fem_second_gradient_tests PRIVATE ${MESOGRAN_WARNINGS} -Wno-shadow)
gtest_discover_tests(fem_second_gradient_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "fem.")
# Checkpoints of a followed path: a stopped and resumed slope run is the uninterrupted one.
add_executable(fem_path_checkpoint_tests test_path_checkpoint.cpp)
target_link_libraries(fem_path_checkpoint_tests mesogran_fem GTest::gtest)
deal_ii_setup_target(fem_path_checkpoint_tests)
target_compile_options(fem_path_checkpoint_tests PRIVATE ${MESOGRAN_WARNINGS} -Wno-shadow)
gtest_discover_tests(fem_path_checkpoint_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "fem.")
find_package(MPI REQUIRED COMPONENTS CXX)
# A gtest program on 2 MPI ranks (as root, more ranks than cores allowed): it passes when
# every rank ran all `count` tests; a rank left waiting on another (a hang) fails it in 300 s
# (these take 1-11 s).
function(add_two_rank_test name target count)
  add_test(NAME ${name}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 ${MPIEXEC_PREFLAGS}
                   $<TARGET_FILE:${target}> ${MPIEXEC_POSTFLAGS})
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    PASS_REGULAR_EXPRESSION "PASSED.*${count} tests" FAIL_REGULAR_EXPRESSION "FAILED"
    TIMEOUT 300)
endfunction()
add_two_rank_test(fem.path_checkpoint_on_2_ranks fem_path_checkpoint_tests 7)
add_two_rank_test(fem.solver_on_2_ranks fem_solver_tests 14)
add_two_rank_test(fem.second_gradient_on_2_ranks fem_second_gradient_tests 5)

# mesogran slope: the default scene serial and on 2 ranks; the factor of safety of the
# Griffiths & Lane slope.
add_test(NAME scene.slope COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DMPIEXEC=${MPIEXEC_EXECUTABLE} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/scene_slope
         -DCSV_COMPARE=$<TARGET_FILE:csv_compare>
         -P ${CMAKE_CURRENT_SOURCE_DIR}/scene_slope.cmake)
foreach(case associated nonassociated)
  add_test(NAME scene.slope_factor_of_safety_${case} COMMAND ${CMAKE_COMMAND}
           -DMESOGRAN=$<TARGET_FILE:mesogran> -DSCENES=${PROJECT_SOURCE_DIR}/scenes -DCASE=${case}
           -DWORK=${CMAKE_CURRENT_BINARY_DIR}/scene_slope -P ${CMAKE_CURRENT_SOURCE_DIR}/scene_slope_fs.cmake)
endforeach()
add_test(NAME scene.slope_arc_length COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DMPIEXEC=${MPIEXEC_EXECUTABLE} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/scene_slope_path
         -DCSV_COMPARE=$<TARGET_FILE:csv_compare>
         -P ${CMAKE_CURRENT_SOURCE_DIR}/scene_slope_path.cmake)
add_test(NAME scene.layer_tilt COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DMPIEXEC=${MPIEXEC_EXECUTABLE} -DSCENES=${PROJECT_SOURCE_DIR}/scenes
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/scene_slope -P ${CMAKE_CURRENT_SOURCE_DIR}/scene_layer_tilt.cmake)
add_test(NAME cli.resume_slope COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DSCENE=slope -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_resume_slope
         -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_resume.cmake)
set_tests_properties(scene.slope scene.slope_arc_length scene.slope_factor_of_safety_associated
  scene.slope_factor_of_safety_nonassociated scene.layer_tilt cli.resume_slope PROPERTIES
  ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")

# Verification cases of `mesogran verify`, one test each: the program exits non-zero when a
# case misses its tolerance.
foreach(c a b c d e f g h i j)
  add_test(NAME verify.${c} COMMAND mesogran verify --case ${c})
  set_tests_properties(verify.${c} PROPERTIES PASS_REGULAR_EXPRESSION "1 passed, 0 failed")
endforeach()

# Command-line behaviour: end-to-end runs, bad input, blow-up, interruption and resume.
add_test(NAME cli.bad_input COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_bad_input -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_bad_input.cmake)
add_test(NAME cli.folder_lock COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_folder_lock -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_folder_lock.cmake)
add_test(NAME cli.localisation COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DSCENES=${PROJECT_SOURCE_DIR}/scenes
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_localisation -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_localisation.cmake)
add_test(NAME cli.localisation_resume COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DMPIEXEC=${MPIEXEC_EXECUTABLE}
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_localisation_resume -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_localisation_resume.cmake)
set_tests_properties(cli.localisation_resume PROPERTIES
  ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
add_test(NAME cli.resume_every_output COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_resume_all -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_resume_all.cmake)
add_test(NAME cli.preparation_targets COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_preparation -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_preparation.cmake)
add_test(NAME cli.disk_full COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_disk_full -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_disk_full.cmake)
# Mutated scene files through --check: exit 0 or 2 with a message, never a crash or a hang.
add_executable(fuzz_scenes fuzz_scenes.cpp)
set_target_properties(fuzz_scenes PROPERTIES CXX_STANDARD 20)
target_compile_options(fuzz_scenes PRIVATE ${MESOGRAN_WARNINGS})
add_test(NAME cli.fuzz_scenes COMMAND fuzz_scenes $<TARGET_FILE:mesogran> ${PROJECT_SOURCE_DIR}/scenes
         ${CMAKE_CURRENT_BINARY_DIR}/fuzz_scenes_work 520 1 2)
add_test(NAME cli.default_scene COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_default -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_default_scene.cmake)
foreach(scene biaxial tilt)
  add_test(NAME cli.resume_${scene} COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
           -DSCENE=${scene} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_resume_${scene}
           -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_resume.cmake)
endforeach()
add_test(NAME cli.blow_up COMMAND mesogran run --quiet --overwrite --out ${CMAKE_CURRENT_BINARY_DIR}/cli_blowup
         --set "Time/Timestep fraction=10" --set "Time/Allow unstable=true")
set_tests_properties(cli.blow_up PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.blow_up_message COMMAND mesogran run --quiet --overwrite --out ${CMAKE_CURRENT_BINARY_DIR}/cli_blowup2
         --set "Time/Timestep fraction=10" --set "Time/Allow unstable=true")
set_tests_properties(cli.blow_up_message PROPERTIES PASS_REGULAR_EXPRESSION "numerical blow-up at step")

# A JSON scene file (deal.II's short JSON form) runs like a .prm one.
add_test(NAME cli.json_scene COMMAND mesogran run ${CMAKE_CURRENT_SOURCE_DIR}/data/biaxial_tiny.json
         --quiet --overwrite --out ${CMAKE_CURRENT_BINARY_DIR}/cli_json)
set_tests_properties(cli.json_scene PROPERTIES PASS_REGULAR_EXPRESSION "completed [0-9]+ steps")
add_test(NAME cli.stiffness_reading COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_stiffness -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_stiffness.cmake)
# Every shipped scene file parses (effective parameters printed without running).
file(GLOB scene_files ${PROJECT_SOURCE_DIR}/scenes/*.prm)
foreach(f ${scene_files})
  get_filename_component(n ${f} NAME_WE)
  add_test(NAME scene_file.${n} COMMAND mesogran run ${f} --print-parameters)
  set_tests_properties(scene_file.${n} PROPERTIES PASS_REGULAR_EXPRESSION "set Scene")
endforeach()
add_test(NAME scene_file.builtin_defaults COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DSCENES=${PROJECT_SOURCE_DIR}/scenes -P ${CMAKE_CURRENT_SOURCE_DIR}/scene_defaults.cmake)
# Thesis behaviour of the small biaxial defaults (dense / loose, in parallel), then the
# comparison of their critical states and the --sample reuse.
foreach(kind dense loose)
  add_test(NAME scene.biaxial_${kind} COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
           -DKIND=${kind} -DSCENES=${PROJECT_SOURCE_DIR}/scenes
           -DWORK=${CMAKE_CURRENT_BINARY_DIR}/scene_biaxial -P ${CMAKE_CURRENT_SOURCE_DIR}/scene_biaxial.cmake)
  set_tests_properties(scene.biaxial_${kind} PROPERTIES FIXTURES_SETUP biaxial_${kind})
  # The same assertions for two more packings: what a test asserts of a chaotic 3,200-grain
  # trajectory must hold whatever the seed (and the -march flags) draw.
  foreach(seed 2 3)
    add_test(NAME scene.biaxial_${kind}_seed${seed} COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
             -DKIND=${kind} -DSEED=${seed} -DSCENES=${PROJECT_SOURCE_DIR}/scenes
             -DWORK=${CMAKE_CURRENT_BINARY_DIR}/scene_biaxial -P ${CMAKE_CURRENT_SOURCE_DIR}/scene_biaxial.cmake)
  endforeach()
endforeach()
add_test(NAME scene.biaxial_critical_state COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DSCENES=${PROJECT_SOURCE_DIR}/scenes -DWORK=${CMAKE_CURRENT_BINARY_DIR}/scene_biaxial
         -P ${CMAKE_CURRENT_SOURCE_DIR}/scene_critical_state.cmake)
set_tests_properties(scene.biaxial_critical_state PROPERTIES FIXTURES_REQUIRED "biaxial_dense;biaxial_loose")
add_test(NAME scene.meso_biaxial COMMAND ${CMAKE_COMMAND} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/scene_biaxial
         -P ${CMAKE_CURRENT_SOURCE_DIR}/scene_meso.cmake)
set_tests_properties(scene.meso_biaxial PROPERTIES FIXTURES_REQUIRED biaxial_dense)
add_test(NAME cli.analyze COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DSCENES=${PROJECT_SOURCE_DIR}/scenes -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_analyze
         -DSAMPLE=${CMAKE_CURRENT_BINARY_DIR}/scene_biaxial/dense/sample.h5
         -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_analyze.cmake)
set_tests_properties(cli.analyze PROPERTIES FIXTURES_REQUIRED biaxial_dense FIXTURES_SETUP analyze_run)
# ParaView opens the XDMF files (grains, loop polygons, map) of that run, where it is installed.
find_program(PVPYTHON pvpython)
if(PVPYTHON)
  add_test(NAME io.paraview_reads_xdmf
           COMMAND ${PVPYTHON} --force-offscreen-rendering ${CMAKE_CURRENT_SOURCE_DIR}/paraview_xdmf.py
                   ${CMAKE_CURRENT_BINARY_DIR}/cli_analyze/analyze_run)
  set_tests_properties(io.paraview_reads_xdmf PROPERTIES FIXTURES_REQUIRED analyze_run)
  # and the Gauss-point and mesh fields of the 2-rank multiscale run.
  add_test(NAME io.paraview_reads_gauss_points
           COMMAND ${PVPYTHON} --force-offscreen-rendering ${CMAKE_CURRENT_SOURCE_DIR}/paraview_gauss.py
                   ${CMAKE_CURRENT_BINARY_DIR}/scene_multiscale/ms_2 32)
  set_tests_properties(io.paraview_reads_gauss_points PROPERTIES FIXTURES_REQUIRED multiscale_run)
endif()
# The small pbc tilt default: columns, plots and the detected inertial transition.
add_test(NAME scene.tilt_pbc COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DSCENES=${PROJECT_SOURCE_DIR}/scenes -DWORK=${CMAKE_CURRENT_BINARY_DIR}/scene_tilt
         -P ${CMAKE_CURRENT_SOURCE_DIR}/scene_tilt.cmake)
set_tests_properties(scene.tilt_pbc PROPERTIES FIXTURES_SETUP tilt_pbc)
foreach(seed 2 3)
  add_test(NAME scene.tilt_pbc_seed${seed} COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
           -DSEED=${seed} -DSCENES=${PROJECT_SOURCE_DIR}/scenes
           -DWORK=${CMAKE_CURRENT_BINARY_DIR}/scene_tilt_seed${seed} -P ${CMAKE_CURRENT_SOURCE_DIR}/scene_tilt.cmake)
endforeach()
add_test(NAME scene.meso_tilt COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DSCENES=${PROJECT_SOURCE_DIR}/scenes -DWORK=${CMAKE_CURRENT_BINARY_DIR}/scene_tilt
         -P ${CMAKE_CURRENT_SOURCE_DIR}/scene_meso_tilt.cmake)
set_tests_properties(scene.meso_tilt PROPERTIES FIXTURES_REQUIRED tilt_pbc)
add_test(NAME cli.bench COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_bench_work -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_bench.cmake)
add_test(NAME cli.meso_worker COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_meso_worker -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_meso_worker.cmake)
add_test(NAME cli.ensemble COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_ensemble -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_ensemble.cmake)

# The multiscale REV: preparation, tangent against finite differences, REV law in the solver.
add_executable(coupling_tests test_rev.cpp)
target_link_libraries(coupling_tests mesogran_coupling GTest::gtest)
deal_ii_setup_target(coupling_tests)
target_compile_options(coupling_tests PRIVATE ${MESOGRAN_WARNINGS} -Wno-shadow)
gtest_discover_tests(coupling_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "coupling.")
add_executable(csv_compare csv_compare.cpp)
add_test(NAME scene.multiscale COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DCSV_COMPARE=$<TARGET_FILE:csv_compare>
         -DMPIEXEC=${MPIEXEC_EXECUTABLE} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/scene_multiscale
         -DLIBRARY=${CMAKE_CURRENT_BINARY_DIR}/rev_library -DSCENES=${PROJECT_SOURCE_DIR}/scenes
         -P ${CMAKE_CURRENT_SOURCE_DIR}/scene_multiscale.cmake)
set_tests_properties(scene.multiscale PROPERTIES FIXTURES_SETUP multiscale_run
  ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
