# Replication checks against paper_targets/targets.json (issue 5).
#   label `anchor`      (in `make test`): the mu = 0 and mu = 0.5 anchor points (pipeline/profiles/anchor.profile,
#                       the reduced profile's own runs of those two points, so they share its cache), ~4 runs.
#   label `replication` (`ctest -L replication`, `make test-all`): the whole reduced profile and every target.
# A fixture test runs the pipeline (`make pipeline-results`, no rebuild) into the shared run cache runs/ of the
# source tree; then one test per target prints "verdict  id  measured ± err  published  tolerance  detail"
# and fails on FAIL or MISSING. Tolerances are never relaxed here: the checks report what the physics gives.
find_program(SILBERT_MAKE NAMES make gmake REQUIRED)
find_program(SILBERT_BASH NAMES bash REQUIRED)
find_program(SILBERT_JQ NAMES jq)
if(NOT SILBERT_JQ)
  message(WARNING "jq not found: replication checks not registered (pipeline/bootstrap.sh installs it)")
  return()
endif()

set(_src ${PROJECT_SOURCE_DIR})
set(_env BIN=${PROJECT_BINARY_DIR}/bin RUNS=runs)
file(READ ${_src}/paper_targets/targets.json _targets)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_src}/paper_targets/targets.json)
string(JSON _n LENGTH "${_targets}" targets)
math(EXPR _last "${_n} - 1")

function(silbert_pipeline_fixture name profile label timeout)
  add_test(NAME ${name}.runs
    COMMAND ${CMAKE_COMMAND} -E env --unset=MAKEFLAGS --unset=MFLAGS --unset=MAKELEVEL THREADS=1
            ${SILBERT_MAKE} --no-print-directory -C ${_src} -j2 BUILD=${PROJECT_BINARY_DIR} PROFILE=${profile}
            pipeline-results)
  # RESOURCE_LOCK: the fixtures share the run cache (the anchor points are the reduced profile's own), and two
  # makes in one run directory would race on its temporary files (ctest -j4 would start both at once).
  set_tests_properties(${name}.runs PROPERTIES FIXTURES_SETUP ${name}_runs LABELS ${label}
    TIMEOUT ${timeout} PROCESSORS 2 RESOURCE_LOCK silbert_run_cache)
endfunction()

# The grading logic itself on hand-made bundles (no runs; ~2 s of jq: label integration).
add_test(NAME pipeline.check_jq COMMAND ${SILBERT_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/check_jq_test.sh ${_src})
set_tests_properties(pipeline.check_jq PROPERTIES LABELS integration TIMEOUT 60)

# One source for the paper's numbers (targets.json's Eq. 9 curve, overlay points, the figures' paper_* variables).
add_test(NAME pipeline.paper_targets COMMAND ${SILBERT_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/paper_targets_test.sh ${_src})
set_tests_properties(pipeline.paper_targets PROPERTIES LABELS unit TIMEOUT 60)

silbert_pipeline_fixture(anchor anchor anchor 900)
silbert_pipeline_fixture(replication reduced replication 7200)

foreach(_i RANGE 0 ${_last})
  string(JSON _id GET "${_targets}" targets ${_i} id)
  string(JSON _type GET "${_targets}" targets ${_i} test type)
  if(_type STREQUAL "info")
    continue()
  endif()
  string(JSON _anchor ERROR_VARIABLE _noanchor GET "${_targets}" targets ${_i} anchor)
  add_test(NAME replication.${_id}
    COMMAND ${CMAKE_COMMAND} -E env ${_env} ${SILBERT_BASH} ${_src}/pipeline/check.sh reduced --only ${_id})
  set_tests_properties(replication.${_id} PROPERTIES FIXTURES_REQUIRED replication_runs LABELS replication
    TIMEOUT 300)
  if(_anchor STREQUAL "ON" OR _anchor STREQUAL "true")
    add_test(NAME anchor.${_id}
      COMMAND ${CMAKE_COMMAND} -E env ${_env} ${SILBERT_BASH} ${_src}/pipeline/check.sh anchor --only ${_id})
    set_tests_properties(anchor.${_id} PROPERTIES FIXTURES_REQUIRED anchor_runs LABELS anchor TIMEOUT 120)
  endif()
endforeach()

# The report of the reduced profile (paper_targets/REPORT.md), after the runs.
add_test(NAME replication.report
  COMMAND ${CMAKE_COMMAND} -E env ${_env} ${SILBERT_BASH} ${_src}/pipeline/check.sh reduced --report)
set_tests_properties(replication.report PROPERTIES FIXTURES_REQUIRED replication_runs LABELS replication TIMEOUT 300)
