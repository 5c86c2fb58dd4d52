# Tests of analysis/ (issue 3). Synthetic packings are written in the simulator's H5MD layout by synthetic.cpp.
# Labels: `unit` (each test < 1 s, library only) and `integration` (whole files through measure_files and the
# `measure` / `fit` executables).
add_library(silbert_analysis_testutil STATIC synthetic.cpp)
target_link_libraries(silbert_analysis_testutil PUBLIC Silbert::analysis)
target_include_directories(silbert_analysis_testutil PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(analysis_unit_tests test_geometry.cpp test_fit.cpp test_options.cpp)
target_link_libraries(analysis_unit_tests PRIVATE silbert_analysis_testutil GTest::gtest_main)
gtest_discover_tests(analysis_unit_tests TEST_PREFIX "analysis." PROPERTIES LABELS unit)

add_executable(analysis_integration_tests test_measure.cpp test_cli.cpp test_series.cpp)
target_link_libraries(analysis_integration_tests PRIVATE silbert_analysis_testutil GTest::gtest_main)
# The CLI tests run the real programs; their paths are compiled in so the tests work from any directory.
target_compile_definitions(analysis_integration_tests PRIVATE
  SILBERT_MEASURE_EXE="$<TARGET_FILE:measure>" SILBERT_FIT_EXE="$<TARGET_FILE:fit>")
add_dependencies(analysis_integration_tests measure fit)
gtest_discover_tests(analysis_integration_tests TEST_PREFIX "analysis." PROPERTIES LABELS integration)
