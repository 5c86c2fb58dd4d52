# height profile: evidence, not a replication profile. The mu >= 1 claims that fail at the reduced size
# (z_plateau_mu_e0.26, ftfn_collapse) re-measured at the paper's areal density: N = 5000 in 10 d x 10 d is 50
# grains per d^2 like the paper's 20000 in 20 x 20, so the pile is as high (~40 d) and the bulk as compressed,
# in a cell 2x narrower. Only mu = 1 and 10, 2 seeds, k_n = 2e5, phi_i = 0.13 (the reduced profile's points
# otherwise). Graded against the reduced tolerances:
#   make pipeline-results PROFILE=height && TOLERANCES=reduced pipeline/check.sh height --only z_plateau_mu_e0.26
# Step cap 3e6 (the reduced runs at mu >= 1 settle in 0.26-0.41e6 steps; one, mu = 10 eps = 0.88 seed 2, never
# reaches ke_stop and stops at its cap with the packing unchanged).
# run.energy_audit=false: no figure reads the energy audit (same trajectories bit for bit, ~1.25x faster).
set packing.n=5000 packing.cell=[10,10] run.frame_every=25000 run.max_steps=3000000 run.energy_audit=false
seeds 1 2
sweep mu_e0.88   8    contact.mu  1 10  ; contact.restitution=0.88
sweep mu_e0.26   2,3  contact.mu  1 10  ; contact.restitution=0.26
