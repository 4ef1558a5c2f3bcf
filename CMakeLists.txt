cmake_minimum_required(VERSION 3.20)
project(reyes VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the renderer is useless at -O0 and the tests render real images.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(REYES_FUZZ "Build libFuzzer targets (needs clang; enables ASan+UBSan)" OFF)
option(REYES_TESTS "Build the test suite" ON)
option(REYES_BENCH "Build the benchmarks" ON)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(REYES_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
        message(FATAL_ERROR "REYES_FUZZ=ON needs clang: configure with -DCMAKE_CXX_COMPILER=clang++ "
                            "-DCMAKE_C_COMPILER=clang (apt package: clang, libclang-rt-14-dev)")
    endif()
    # Coverage for libFuzzer in every library, not just the fuzz targets.
    add_compile_options(-fsanitize=address,undefined,fuzzer-no-link
                        -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
    add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/ReyesDependencies.cmake)
include(cmake/ReyesTesting.cmake)

add_subdirectory(util)
add_subdirectory(ribparse)
add_subdirectory(shading)
add_subdirectory(raytrace)
add_subdirectory(icache)
add_subdirectory(preview)
add_subdirectory(reyes)
add_subdirectory(apps)
if(REYES_TESTS)
    add_subdirectory(tests)
endif()
if(REYES_BENCH)
    add_subdirectory(bench)
endif()
