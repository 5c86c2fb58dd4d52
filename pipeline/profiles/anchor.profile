# anchor profile: the fast replication subset of `make test` (ctest label `anchor`): the mu = 0 and mu = 0.5
# points (eps = 0.88, k_n = 2e5, phi_i = 0.13) of the reduced profile, with the same size and seeds, so these
# four runs are the reduced profile's own (shared cache) and are graded with the reduced tolerances.
# Cost on this machine: ~65 s + ~60 s per seed on one core (measured), ~2.5 min with make -j2.
# run.energy_audit=false: no figure reads the energy audit (same trajectories bit for bit, ~1.25x faster).
set packing.n=2000 packing.cell=[10,10] run.frame_every=25000 run.max_steps=2000000 run.energy_audit=false
seeds 1 2
sweep mu_e0.88  anchor  contact.mu  0 0.5  ; contact.restitution=0.88
