cmake_minimum_required(VERSION 3.25)
project(silbert_packings VERSION 0.1.0 LANGUAGES C CXX)

# Reference replication of Silbert et al., PRE 65, 031304 (2002).
# All dependencies come from Debian packages; nothing is downloaded at build time.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(toml11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(GSL REQUIRED)
find_package(GTest REQUIRED)
find_package(OpenSSL REQUIRED)

# Compile options of the simulator that its results depend on: no FMA contraction, so that the SIMD pair kernels
# (AVX-512/AVX2 target regions) round exactly as the scalar one. Used by sim/ and recorded by BuildInfo.cmake.
set(SILBERT_SIM_OPTIONS "")
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(SILBERT_SIM_OPTIONS -ffp-contract=off)
endif()

include(cmake/BuildInfo.cmake)

add_subdirectory(sim)
if(EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
option(SILBERT_BUILD_ANALYSIS "Build analysis/ (measure, fit)" ON)
option(SILBERT_BUILD_PIPELINE "Build pipeline/ tools" ON)
if(SILBERT_BUILD_ANALYSIS AND EXISTS ${PROJECT_SOURCE_DIR}/analysis/CMakeLists.txt)
  add_subdirectory(analysis)
endif()
if(SILBERT_BUILD_PIPELINE AND EXISTS ${PROJECT_SOURCE_DIR}/pipeline/CMakeLists.txt)
  add_subdirectory(pipeline)
endif()

enable_testing()
add_subdirectory(tests)
