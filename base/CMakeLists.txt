# mesogran_base: the project's error types and checks (base/error.hpp) and durable file
# replacement (base/durable.hpp), used by every library. Standard C++ and POSIX only, so that
# dem and fem can both link it without seeing each other.
add_library(mesogran_base error.cpp durable.cpp)
target_include_directories(mesogran_base PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_features(mesogran_base PUBLIC cxx_std_17)
target_compile_options(mesogran_base PRIVATE ${MESOGRAN_WARNINGS})
