find_package(GTest REQUIRED)
include(GoogleTest)

# Pure-C++ engine tests: these also run under ASan+UBSan (MESOGRAN_SANITIZE).
add_executable(dem_tests test_contact_law.cpp test_neighbors.cpp test_timestep.cpp test_energy.cpp
  test_periodic_gravity.cpp)
target_link_libraries(dem_tests PRIVATE mesogran_dem GTest::gtest_main)
target_compile_options(dem_tests PRIVATE ${MESOGRAN_WARNINGS})
gtest_discover_tests(dem_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "dem.")

add_executable(analysis_tests test_analysis.cpp)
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

add_executable(io_tests test_restart.cpp)
target_link_libraries(io_tests PRIVATE mesogran_dem_io GTest::gtest_main)
gtest_discover_tests(io_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "io.")

if(NOT MESOGRAN_WITH_DEALII)
  return()
endif()

# Verification cases of `mesogran verify`, one test each: the program exits non-zero when a
# case misses its tolerance.
foreach(c a b c d e f g h)
  add_test(NAME verify.${c} COMMAND mesogran verify --case ${c})
  set_tests_properties(verify.${c} PROPERTIES PASS_REGULAR_EXPRESSION "1 passed, 0 failed")
endforeach()

# Command-line behaviour: end-to-end runs, bad input, blow-up, interruption and resume.
add_test(NAME cli.bad_input COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_bad_input -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_bad_input.cmake)
add_test(NAME cli.default_scene COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_default -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_default_scene.cmake)
add_test(NAME cli.resume COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_resume -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_resume.cmake)
add_test(NAME cli.blow_up COMMAND mesogran run --quiet --out ${CMAKE_CURRENT_BINARY_DIR}/cli_blowup
         --set "Time/Timestep fraction=10" --set "Time/Allow unstable=true")
set_tests_properties(cli.blow_up PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.blow_up_message COMMAND mesogran run --quiet --out ${CMAKE_CURRENT_BINARY_DIR}/cli_blowup2
         --set "Time/Timestep fraction=10" --set "Time/Allow unstable=true")
set_tests_properties(cli.blow_up_message PROPERTIES PASS_REGULAR_EXPRESSION "numerical blow-up at step")

# The shipped scene file parses and matches the built-in defaults.
add_test(NAME cli.scene_file COMMAND mesogran run ${PROJECT_SOURCE_DIR}/scenes/compression.prm --quiet
         --out ${CMAKE_CURRENT_BINARY_DIR}/cli_scene_file --set "Loading/Final axial strain=0.01" --set "Output/Plots=false")
add_test(NAME cli.bench COMMAND ${CMAKE_COMMAND} -DMESOGRAN=$<TARGET_FILE:mesogran>
         -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_bench.cmake)
