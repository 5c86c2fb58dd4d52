# clustertest profile: the tiny sweep of tests/cluster/slurm_test.sh (ctest -L cluster), not a replication.
# N = 150 grains in a 5 d x 5 d cell, stopped after a fixed number of steps (ke_stop is out of reach): one
# longer run first (manifest index 0, the one the test interrupts mid-run: SIGTERM -> checkpoint -> requeue ->
# resume) and four short runs (two mu, two seeds). The "figure" is a pseudo-figure named cluster, so that
# `make sweep-status` has something to group by; there is nothing to draw.
set packing.n=150 packing.cell=[5,5] run.observe_every=500 run.ke_stop=1e-20
seeds 1 2
sweep cluster_long   cluster  contact.mu  0.5    ; run.max_steps=400000 seeds=3
sweep cluster_short  cluster  contact.mu  0 0.5  ; run.max_steps=20000
