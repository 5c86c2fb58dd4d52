# Simulator tests. Labels: unit (< 1 s each), integration (seconds).
add_executable(sim_unit_tests test_collision.cpp test_neighbor.cpp test_simd.cpp test_scene.cpp test_setup.cpp)
target_link_libraries(sim_unit_tests PRIVATE Silbert::sim GTest::gtest_main)
target_compile_definitions(sim_unit_tests PRIVATE SILBERT_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
gtest_discover_tests(sim_unit_tests TEST_FILTER "-*2Threads" PROPERTIES LABELS unit ENVIRONMENT OMP_NUM_THREADS=1
                     DISCOVERY_TIMEOUT 60)
# The 2-thread cases of AuditOff (test_simd.cpp) time-share both cores, where oversubscribed OpenMP barriers crawl
# (seconds instead of tens of ms): integration tier, run serially.
gtest_discover_tests(sim_unit_tests TEST_FILTER "*2Threads" PROPERTIES LABELS integration RUN_SERIAL TRUE
                     DISCOVERY_TIMEOUT 60)

add_executable(sim_integration_tests test_pile.cpp test_settle_cli.cpp test_checkpoint.cpp test_energy.cpp)
target_link_libraries(sim_integration_tests PRIVATE Silbert::sim GTest::gtest_main ${HDF5_C_LIBRARIES})
target_include_directories(sim_integration_tests SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(sim_integration_tests PRIVATE SILBERT_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
add_dependencies(sim_integration_tests settle)
# RUN_SERIAL: these tests time-share both cores (2-thread runs); oversubscribed OpenMP barriers crawl.
gtest_discover_tests(sim_integration_tests PROPERTIES LABELS integration RUN_SERIAL TRUE DISCOVERY_TIMEOUT 60)

# Stiff and extreme cases (issue 7): minutes in all; labels integration + stiff.
add_executable(sim_extreme_tests test_extreme.cpp)
target_link_libraries(sim_extreme_tests PRIVATE Silbert::sim GTest::gtest_main)
target_compile_definitions(sim_extreme_tests PRIVATE SILBERT_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
gtest_discover_tests(sim_extreme_tests PROPERTIES LABELS "integration;stiff" ENVIRONMENT OMP_NUM_THREADS=1
                     TIMEOUT 900 DISCOVERY_TIMEOUT 60)
