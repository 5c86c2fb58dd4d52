# Sweeps against a real Slurm on localhost (issue 8): ctest -L cluster.
# tests/cluster/slurm_test.sh installs slurm-wlm + munge when missing (root + apt-get), starts munged,
# slurmctld and slurmd without systemd under a temp dir, runs the clustertest profile through
# `make pipeline-sweep SCHEDULER=slurm`, interrupts and requeues one task, compares every output with a local
# run of the same scene, exercises sweep-status / sweep-resubmit and stops its daemons. It exits 77 (SKIP)
# when Slurm cannot run here (no root, no apt, daemons that do not come up). ~45 s once the packages are
# installed; the timeout leaves room for the apt-get install on a fresh machine.
find_program(SILBERT_BASH NAMES bash REQUIRED)
add_test(NAME cluster.slurm_sweep
  COMMAND ${SILBERT_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(cluster.slurm_sweep PROPERTIES
  LABELS cluster
  SKIP_RETURN_CODE 77
  TIMEOUT 600
  PROCESSORS 2
  RUN_SERIAL TRUE)
