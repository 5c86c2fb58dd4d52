# The pipeline's run wrapper (pipeline/run_one.sh) with a stand-in settle: no build products needed.
find_program(SILBERT_BASH_PIPELINE NAMES bash REQUIRED)
add_test(NAME pipeline.run_one_env COMMAND ${SILBERT_BASH_PIPELINE} ${CMAKE_CURRENT_SOURCE_DIR}/run_one_env_test.sh
                                           ${PROJECT_SOURCE_DIR})
set_tests_properties(pipeline.run_one_env PROPERTIES LABELS unit TIMEOUT 30)

# The pipeline scripts (plan.sh, run_one.sh, fit_one.sh, stage2.mk, slurm/sweep.sh, bootstrap.sh) against bad
# input and failures, with stand-in settle, h5tool, measure, fit and sbatch: no build products, ~8 s (jq, make).
add_test(NAME pipeline.robustness COMMAND ${SILBERT_BASH_PIPELINE} ${CMAKE_CURRENT_SOURCE_DIR}/pipeline_robustness_test.sh
                                          ${PROJECT_SOURCE_DIR})
set_tests_properties(pipeline.robustness PROPERTIES LABELS integration TIMEOUT 60)

# h5tool (pipeline/src/h5tool.cpp): exit codes, messages and atomic outputs, on synthetic packings written in the
# simulator's layout by tests/analysis/synthetic.cpp.
if(TARGET h5tool AND TARGET silbert_analysis_testutil)
  add_executable(h5tool_cli_tests test_h5tool_cli.cpp)
  target_link_libraries(h5tool_cli_tests PRIVATE silbert_analysis_testutil GTest::gtest_main)
  target_compile_definitions(h5tool_cli_tests PRIVATE SILBERT_H5TOOL_EXE="$<TARGET_FILE:h5tool>")
  add_dependencies(h5tool_cli_tests h5tool)
  gtest_discover_tests(h5tool_cli_tests TEST_PREFIX "pipeline." PROPERTIES LABELS integration)
endif()

# pipeline/tables.sh and pipeline/check.sh on a plan whose runs are not made yet: tables still written, unknown
# profiles and tolerance-less grading refused, --only ids taken as data. No build products, ~1 s (jq).
add_test(NAME pipeline.tables_check COMMAND ${SILBERT_BASH_PIPELINE} ${CMAKE_CURRENT_SOURCE_DIR}/tables_check_test.sh
                                            ${PROJECT_SOURCE_DIR})
set_tests_properties(pipeline.tables_check PROPERTIES LABELS integration TIMEOUT 60)
