# sim/: the DEM library (knows nothing of analysis/) and the `settle` program.
add_library(silbert_sim
  src/scene.cpp src/neighbor.cpp src/setup.cpp src/integrator.cpp src/pair_kernels_simd.cpp src/h5io.cpp)
add_library(Silbert::sim ALIAS silbert_sim)
target_include_directories(silbert_sim PUBLIC include)
target_include_directories(silbert_sim SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(silbert_sim PUBLIC OpenMP::OpenMP_CXX PRIVATE toml11::toml11 ${HDF5_C_LIBRARIES} OpenSSL::Crypto)
target_compile_features(silbert_sim PUBLIC cxx_std_20)
# SILBERT_SIM_OPTIONS (top-level CMakeLists.txt): no FMA contraction, so the SIMD kernels round as the scalar one.
target_compile_options(silbert_sim PRIVATE ${SILBERT_SIM_OPTIONS})

add_executable(settle src/settle_main.cpp)
target_link_libraries(settle PRIVATE Silbert::sim Silbert::buildinfo CLI11::CLI11)
