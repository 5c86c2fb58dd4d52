# The pipeline's run wrapper (pipeline/run_one.sh) with a stand-in settle: no build products needed.
find_program(SILBERT_BASH_PIPELINE NAMES bash REQUIRED)
add_test(NAME pipeline.run_one_env COMMAND ${SILBERT_BASH_PIPELINE} ${CMAKE_CURRENT_SOURCE_DIR}/run_one_env_test.sh
                                           ${PROJECT_SOURCE_DIR})
set_tests_properties(pipeline.run_one_env PROPERTIES LABELS unit TIMEOUT 30)
