# bench/: the benchmark against LAMMPS pair gran/hooke/history (issue 6). Not a test: `make bench` runs it.
# Included from the top-level CMakeLists.txt with add_subdirectory(bench); uses the HDF5 found there.
add_executable(bench_settle bench_settle.cpp)
target_include_directories(bench_settle SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(bench_settle PRIVATE Silbert::sim ${HDF5_C_LIBRARIES})
target_compile_features(bench_settle PRIVATE cxx_std_20)
