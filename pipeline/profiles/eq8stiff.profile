# eq8stiff profile: evidence, not a replication profile. For eq8_fails_mu0.5 (Sec. III C: "the exponent identity
# Eq. (8) does not hold for frictional spheres") and eq7_frictional_exponent_mu0.5_e0.88, which the eq8 profile (30
# seeds at k_n = 2e4 ... 2e6) leaves undecided: its 2-sigma chi^2-profile interval of the Eq. 7 exponent, [0.16,
# 0.61], holds both the paper's 1/4 and 1 - alpha = 0.405 +- 0.006. This profile is the eq8 profile with the stiff
# profile's two stiffer points added to the [0.5, 0.88] k_n sweep (k_n = 6e6 and 2e7, the same scenes: ke_stop
# 1e-8 (2e5/k_n)^(3/4), step cap 2e6 sqrt(k_n/2e5)), at the same 30 seeds. The points and seeds were fixed before
# these runs (2026-12-14), from the README's estimate after the stiff profile (errors of ~0.005 on z at k_n >= 2e6);
# every other run is a cached run of the eq8 profile.
#   make -j2 pipeline-results PROFILE=eq8stiff && TOLERANCES=reduced pipeline/check.sh eq8stiff --only eq8_fails_mu0.5
# run.energy_audit=false: no figure reads the energy audit (same trajectories bit for bit).
set packing.n=2000 packing.cell=[10,10] run.frame_every=25000 run.max_steps=2000000 run.energy_audit=false
seeds 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30
sweep mu_e0.88        6   contact.mu  0.5  ; contact.restitution=0.88
sweep kn_mu0.5_e0.88  7b  contact.kn+run.ke_stop+run.max_overlap+run.max_steps  2e4+1e-8+0.15+632456 6e4+1e-8+0.1+1095445 2e5+1e-8+0.05+2000000 6e5+4.4e-9+0.05+3464102 2e6+1.8e-9+0.05+6324555 6e6+7.8e-10+0.05+10954451 2e7+3.2e-10+0.05+20000000  ; contact.mu=0.5 contact.restitution=0.88
