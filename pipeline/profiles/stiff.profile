# stiff profile: evidence, not a replication profile. The reduced profile's two eps = 0.88 k_n sweeps (mu = 0 and
# 0.5, N = 2000, 2 seeds) extended by a decade, k_n = 6e6 and 2e7, for three claims the reduced sweeps (2e4 ... 2e6)
# leave undecided or fail: alpha_all_kn_mu0 (the mu = 0 Eq. 6 exponent still rising with k_n at 2e6: 0.22 -> 0.39),
# alpha_all_kn_mu0.5 and eq8_fails_mu0.5 (five k_n points over two decades do not pin the frictional Eq. 7 exponent;
# its 2-sigma interval is open below). The paper's sweep reaches 2e9; 2e7 is what a 2-core machine affords in
# ~30 min (steps grow ~ sqrt(k_n): ~7e6 steps at mu = 0, ~3e6 at mu = 0.5). The points and seeds were fixed
# before these runs; the 2e4 ... 2e6 points and the mu sweep's mu = 0 and 0.5 points are the reduced profile's
# cached runs. Same rules as the reduced sweeps above 2e5: ke_stop = 1e-8 (2e5/k_n)^(3/4), step cap
# 2e6 sqrt(k_n/2e5). Graded against the reduced tolerances:
#   make -j2 pipeline-results PROFILE=stiff && TOLERANCES=reduced pipeline/check.sh stiff --only eq8_fails_mu0.5
# run.energy_audit=false: no figure reads the energy audit (same trajectories bit for bit).
set packing.n=2000 packing.cell=[10,10] run.frame_every=25000 run.max_steps=2000000 run.energy_audit=false
seeds 1 2
sweep mu_e0.88        6  contact.mu  0 0.5  ; contact.restitution=0.88
sweep kn_mu0_e0.88    7a  contact.kn+run.ke_stop+run.max_overlap+run.max_steps  2e4+1e-8+0.15+632456 6e4+1e-8+0.1+1095445 2e5+1e-8+0.05+2000000 6e5+4.4e-9+0.05+3464102 2e6+1.8e-9+0.05+6324555 6e6+7.8e-10+0.05+10954451 2e7+3.2e-10+0.05+20000000  ; contact.mu=0 contact.restitution=0.88
sweep kn_mu0.5_e0.88  7b  contact.kn+run.ke_stop+run.max_overlap+run.max_steps  2e4+1e-8+0.15+632456 6e4+1e-8+0.1+1095445 2e5+1e-8+0.05+2000000 6e5+4.4e-9+0.05+3464102 2e6+1.8e-9+0.05+6324555 6e6+7.8e-10+0.05+10954451 2e7+3.2e-10+0.05+20000000  ; contact.mu=0.5 contact.restitution=0.88
