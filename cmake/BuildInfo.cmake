# Generates build_info.hpp at every build (not only at configure time) so that the
# git commit and dirty flag recorded in every output file are those of the binary.
# cxx_flags: CMAKE_CXX_FLAGS and those of the build type (what every target gets); sim_flags: what sim/ adds.
set(SILBERT_BUILDINFO_DIR ${PROJECT_BINARY_DIR}/generated)
string(TOUPPER "${CMAKE_BUILD_TYPE}" SILBERT_BUILD_TYPE_UC)
string(REPLACE ";" " " SILBERT_SIM_OPTIONS_TEXT "${SILBERT_SIM_OPTIONS}")
add_custom_target(silbert_buildinfo_gen
  COMMAND ${CMAKE_COMMAND}
          -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${SILBERT_BUILDINFO_DIR}/build_info.hpp
          -DCXX_ID=${CMAKE_CXX_COMPILER_ID} -DCXX_VER=${CMAKE_CXX_COMPILER_VERSION}
          "-DCXX_FLAGS=${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${SILBERT_BUILD_TYPE_UC}}"
          "-DSIM_FLAGS=${SILBERT_SIM_OPTIONS_TEXT} ${OpenMP_CXX_FLAGS}" -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
          -DHDF5_VER=${HDF5_VERSION} -DGSL_VER=${GSL_VERSION}
          -P ${PROJECT_SOURCE_DIR}/cmake/WriteBuildInfo.cmake
  BYPRODUCTS ${SILBERT_BUILDINFO_DIR}/build_info.hpp
  COMMENT "Recording git commit and build flags")
add_library(silbert_buildinfo INTERFACE)
add_dependencies(silbert_buildinfo silbert_buildinfo_gen)
target_include_directories(silbert_buildinfo INTERFACE ${SILBERT_BUILDINFO_DIR})
add_library(Silbert::buildinfo ALIAS silbert_buildinfo)
