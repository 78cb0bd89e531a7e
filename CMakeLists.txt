cmake_minimum_required(VERSION 3.20)
project(mesogran LANGUAGES C CXX VERSION 0.1.0)

# Release by default: the DEM inner loop is what users wait for.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MESOGRAN_NATIVE "Tune for the build machine (-march=native)" ON)
option(MESOGRAN_SANITIZE "Build only the pure-C++ parts (dem, analysis) with ASan+UBSan" OFF)
option(MESOGRAN_WITH_DEALII "Build the deal.II parts (fem, coupling, apps)" ON)
set(MESOGRAN_SANITIZED_TESTS_DIR "" CACHE PATH "Build tree made with MESOGRAN_SANITIZE=ON whose tests join this ctest run")

set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(MESOGRAN_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

# __FILE__ relative to the source tree: MESOGRAN_REQUIRE names 'dem/simulation.cpp:24'.
add_compile_options(-fmacro-prefix-map=${PROJECT_SOURCE_DIR}/=)

if(MESOGRAN_NATIVE AND NOT MESOGRAN_SANITIZE)
  add_compile_options(-march=native)
endif()
if(MESOGRAN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
  set(MESOGRAN_WITH_DEALII OFF)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

enable_testing()

# Dependency rule, enforced by target links (see docs/architecture.md):
#   base <- dem <- analysis <- coupling -> fem -> base ;  apps on top.  dem/fem never see each other.
add_subdirectory(base)
add_subdirectory(dem)
add_subdirectory(analysis)
if(MESOGRAN_WITH_DEALII)
  find_package(deal.II 9.4 REQUIRED HINTS ${DEAL_II_DIR} /usr/share/cmake/deal.II)
  add_subdirectory(fem)
  add_subdirectory(coupling)
  add_subdirectory(apps)
endif()
add_subdirectory(tests)
