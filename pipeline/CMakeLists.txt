# Pipeline helpers (added by the top-level CMakeLists.txt when this file exists).
# h5tool: run info / observables for the pipeline, and the LAMMPS-dump and XDMF exporters (`make export`).
add_executable(h5tool src/h5tool.cpp)
target_include_directories(h5tool PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(h5tool PRIVATE ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json)
target_compile_definitions(h5tool PRIVATE ${HDF5_DEFINITIONS})
