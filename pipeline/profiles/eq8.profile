# eq8 profile: evidence, not a replication profile. For eq8_fails_mu0.5 (Sec. III C: "the exponent identity Eq. (8)
# does not hold for frictional spheres") and the Eq. 7 exponent of the [mu, eps] = [0.5, 0.88] k_n sweep
# (eq7_frictional_exponent_mu0.5_e0.88), which the reduced profile's 2 seeds per k_n point leave undecided: the 2-sigma
# chi^2-profile interval of the Eq. 7 exponent is open below and ends at 0.79, and 1 - alpha = 0.403 +- 0.024 lies
# inside it. The sample size was fixed before these runs, from the README's estimate after the `stiff` profile (errors
# of ~0.005 on z need some 30 seeds of N = 2000 per point; a seed's z scatters by ~0.03): seeds 1-30 at each of the
# reduced sweep's five k_n points, and at the mu = 0.5 point of the mu sweep (the Eq. 6 alpha of 1 - alpha). The
# scenes are the reduced profile's, so its seeds 1-2 and `arching20`'s seeds 1-20 at k_n = 2e5 are cached runs.
#   make -j2 pipeline-results PROFILE=eq8 && TOLERANCES=reduced pipeline/check.sh eq8 --only eq8_fails_mu0.5
# run.energy_audit=false: no figure reads the energy audit (same trajectories bit for bit).
set packing.n=2000 packing.cell=[10,10] run.frame_every=25000 run.max_steps=2000000 run.energy_audit=false
seeds 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30
sweep mu_e0.88        6   contact.mu  0.5  ; contact.restitution=0.88
sweep kn_mu0.5_e0.88  7b  contact.kn+run.ke_stop+run.max_overlap+run.max_steps  2e4+1e-8+0.15+632456 6e4+1e-8+0.1+1095445 2e5+1e-8+0.05+2000000 6e5+4.4e-9+0.05+3464102 2e6+1.8e-9+0.05+6324555  ; contact.mu=0.5 contact.restitution=0.88
