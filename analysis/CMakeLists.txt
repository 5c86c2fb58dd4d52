# analysis/: `measure` (packing geometry from the simulator's H5MD output) and `fit` (Eqs. 6, 7, 9 with GSL).
# The logic lives in a library so that tests call it directly; the two mains only parse options.
find_package(OpenSSL REQUIRED)

add_library(silbert_analysis STATIC
  src/util.cpp
  src/packing.cpp
  src/geometry.cpp
  src/measure.cpp
  src/fit.cpp)
add_library(Silbert::analysis ALIAS silbert_analysis)
target_include_directories(silbert_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(silbert_analysis PUBLIC cxx_std_20)

# FindHDF5 gives an imported target from CMake 3.19 on; fall back to the variables otherwise.
if(TARGET HDF5::HDF5)
  target_link_libraries(silbert_analysis PUBLIC HDF5::HDF5)
else()
  target_include_directories(silbert_analysis SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
  target_link_libraries(silbert_analysis PUBLIC ${HDF5_C_LIBRARIES})
  target_compile_definitions(silbert_analysis PUBLIC ${HDF5_DEFINITIONS})
endif()
target_link_libraries(silbert_analysis
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE GSL::gsl toml11::toml11 OpenSSL::Crypto Silbert::buildinfo)

add_executable(measure src/measure_main.cpp)
target_link_libraries(measure PRIVATE Silbert::analysis CLI11::CLI11)

add_executable(fit src/fit_main.cpp)
target_link_libraries(fit PRIVATE Silbert::analysis CLI11::CLI11)
