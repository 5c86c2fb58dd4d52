# reduced profile (the default of `make figures`): every figure's physics at the smallest size that can meet
# the replication tolerances of issue 5, in at most ~60 minutes on a 2-core machine with `make -j2 figures`.
#
# Size: N = 2000 in a 10 d x 10 d cell keeps the areal density low (20 grains per d^2, the paper has 50):
# the pile is ~17 d high and the bulk region (4 d above the bed, 3 d below the surface) holds ~1150 grains.
# Measured on this machine (1 thread, shared with other jobs): mu = 0 at k_n = 2e5 settles in 755k steps,
# 65 s, z = 6.103 ± 0.031, phi = 0.638 ± 0.001; mu = 0.5 in 329k steps, 60 s, z = 4.965 ± 0.040,
# phi = 0.612 ± 0.002 (seed 1). Costs relative to that point, from the N = 500 quick runs: k_n = 2e6 x4.4
# (mu = 0) and x2.5-3 (mu > 0); k_n = 2e4 x0.3-0.5; phi_i = 0.05 x2.2, 0.02 ~x4.
# Expected total ~4700 CPU s (~40 min on 2 cores). Caveat: the pile is 3x lower than the paper's, so the bulk
# is less compressed and z at mu = 0 sits ~0.04 below 6.144 (see `make error-vs-runtime`, series evr_h).
#
# k_n range: the paper's 2e5..2e9 costs ~sqrt(k_n) in steps; the reduced sweeps use 2e4..2e6 (still
# k_n d/mg >> 1, where Eq. 7 applies) with ke_stop = 1e-8 (2e5/k_n)^(3/4) above 2e5 (the paper lowers the
# threshold for stiff grains). run.max_overlap is only the numerical guard: raised for soft grains and dilute
# starts, whose impacts are hard; it does not change a run that does not trip it.
# Seeds: 2 per point for the mu sweeps and all five k_n sweeps (their k_n = 2e5 points reuse the runs of the mu
# sweeps where those exist); the four frictional k_n sweeps had 1 seed until 2026-12-12, when the Eq. 7 exponent
# at mu = 10, eps = 0.26 failed on one seed per k_n: seed 2 was added to all four alike. 1 seed for the phi_i
# sweep (its phi_i = 0.13 point reuses seed 1 of the mu sweep): the Eq. 9 targets pass by 10x their tolerance
# with one seed (block error bars within a run).
# Step cap: run.max_steps = 2e6 sqrt(k_n/2e5) (the collision time scales as 1/sqrt(k_n)), 1.5x the longest run
# that reached ke_stop (1.32e6 scaled steps, k_n = 2e4, mu = 0). Some frictional piles never reach ke_stop:
# with no rolling resistance a few grains keep rolling/spinning at KE ~ 1e-7..1e-6 mgd per grain while the
# packing no longer changes (seen: mu = 10, eps = 0.88, seed 2 still at 2.6e-7 after 1.2e7 steps; phi_i = 0.2,
# seed 2 flat at 3e-6 from 1.6e6 steps). Such a run stops at the cap with stop_reason = "max_steps" (kept in
# run.json, runs.dat and the report). Frames every 25000 steps feed the z(t), phi(t) convergence figure.
# run.energy_audit=false: no figure reads the energy audit (same trajectories bit for bit, ~1.25x faster).
set packing.n=2000 packing.cell=[10,10] run.frame_every=25000 run.max_steps=2000000 run.energy_audit=false
seeds 1 2
sweep mu_e0.88        2,3,4,5,6,8  contact.mu  0 0.05 0.1 0.2 0.3 0.5 1 10  ; contact.restitution=0.88
sweep mu_e0.26        2,3          contact.mu  0 0.1 0.3 0.5 1 10  ; contact.restitution=0.26
sweep kn_mu0_e0.88    7a  contact.kn+run.ke_stop+run.max_overlap+run.max_steps  2e4+1e-8+0.15+632456 6e4+1e-8+0.1+1095445 2e5+1e-8+0.05+2000000 6e5+4.4e-9+0.05+3464102 2e6+1.8e-9+0.05+6324555  ; contact.mu=0 contact.restitution=0.88
sweep kn_mu0.5_e0.88  7b  contact.kn+run.ke_stop+run.max_overlap+run.max_steps  2e4+1e-8+0.15+632456 6e4+1e-8+0.1+1095445 2e5+1e-8+0.05+2000000 6e5+4.4e-9+0.05+3464102 2e6+1.8e-9+0.05+6324555  ; contact.mu=0.5 contact.restitution=0.88
sweep kn_mu0.5_e0.50  7b  contact.kn+run.ke_stop+run.max_overlap+run.max_steps  2e4+1e-8+0.15+632456 6e4+1e-8+0.1+1095445 2e5+1e-8+0.05+2000000 6e5+4.4e-9+0.05+3464102 2e6+1.8e-9+0.05+6324555  ; contact.mu=0.5 contact.restitution=0.50
sweep kn_mu0.5_e0.26  7b  contact.kn+run.ke_stop+run.max_overlap+run.max_steps  2e4+1e-8+0.15+632456 6e4+1e-8+0.1+1095445 2e5+1e-8+0.05+2000000 6e5+4.4e-9+0.05+3464102 2e6+1.8e-9+0.05+6324555  ; contact.mu=0.5 contact.restitution=0.26
sweep kn_mu10_e0.26   7b  contact.kn+run.ke_stop+run.max_overlap+run.max_steps  2e4+1e-8+0.15+632456 6e4+1e-8+0.1+1095445 2e5+1e-8+0.05+2000000 6e5+4.4e-9+0.05+3464102 2e6+1.8e-9+0.05+6324555  ; contact.mu=10 contact.restitution=0.26
sweep phii_mu0.5_e0.88 9  packing.phi_initial+run.max_overlap  0.02+0.2 0.05+0.15 0.13+0.05 0.2+0.05 0.3+0.05  ; contact.mu=0.5 contact.restitution=0.88 seeds=1
