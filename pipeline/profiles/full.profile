# full profile: the paper itself (Sec. II): N = 20000 in a 20 d x 20 d cell (pile ~50 d high), k_n from 2e5 to
# 2e9 mg/d, mu from 0 to 10, eps in {0.26, 0.50, 0.88}, phi_i from 0.02 to 0.3, three seeds per point.
# Meant for an overnight sweep on many cores: `make -j 64 figures PROFILE=full` (each run one thread).
# Stop threshold: 1e-8 mgd at k_n = 2e5 and "up to three orders of magnitude less for large k_n" (Sec. II):
# ke_stop = 1e-8 (2e5/k_n)^(3/4), i.e. 1e-11 at 2e9; max_steps raised to 2e8 for k_n >= 2e8 (the paper needed
# (4-8)e7 steps at 2e9). run.max_overlap is only the numerical guard; it is raised for the dilute starts,
# whose grains land at up to ~50 sqrt(gd).
# run.energy_audit=false: no figure reads the energy audit (same trajectories bit for bit, ~1.25x faster).
set packing.n=20000 packing.cell=[20,20] run.frame_every=250000 run.energy_audit=false
seeds 1 2 3
sweep mu_e0.88        2,3,4,5,6,8  contact.mu  0 0.01 0.05 0.1 0.2 0.3 0.5 0.7 1 2 5 10  ; contact.restitution=0.88
sweep mu_e0.26        2,3          contact.mu  0 0.01 0.05 0.1 0.2 0.3 0.5 0.7 1 2 5 10  ; contact.restitution=0.26
sweep kn_mu0_e0.88    7a  contact.kn+run.ke_stop+run.max_steps  2e5+1e-8+50000000 6e5+4.4e-9+50000000 2e6+1.8e-9+50000000 6e6+7.8e-10+50000000 2e7+3.2e-10+100000000 6e7+1.4e-10+100000000 2e8+5.6e-11+200000000 6e8+2.5e-11+200000000 2e9+1e-11+200000000  ; contact.mu=0 contact.restitution=0.88
sweep kn_mu0.5_e0.88  7b  contact.kn+run.ke_stop+run.max_steps  2e5+1e-8+50000000 2e6+1.8e-9+50000000 2e7+3.2e-10+100000000 2e8+5.6e-11+200000000 2e9+1e-11+200000000  ; contact.mu=0.5 contact.restitution=0.88
sweep kn_mu0.5_e0.50  7b  contact.kn+run.ke_stop+run.max_steps  2e5+1e-8+50000000 2e6+1.8e-9+50000000 2e7+3.2e-10+100000000 2e8+5.6e-11+200000000 2e9+1e-11+200000000  ; contact.mu=0.5 contact.restitution=0.50
sweep kn_mu0.5_e0.26  7b  contact.kn+run.ke_stop+run.max_steps  2e5+1e-8+50000000 2e6+1.8e-9+50000000 2e7+3.2e-10+100000000 2e8+5.6e-11+200000000 2e9+1e-11+200000000  ; contact.mu=0.5 contact.restitution=0.26
sweep kn_mu10_e0.26   7b  contact.kn+run.ke_stop+run.max_steps  2e5+1e-8+50000000 2e6+1.8e-9+50000000 2e7+3.2e-10+100000000 2e8+5.6e-11+200000000 2e9+1e-11+200000000  ; contact.mu=10 contact.restitution=0.26
sweep phii_mu0.5_e0.88 9  packing.phi_initial+run.max_overlap  0.02+0.2 0.05+0.15 0.08+0.1 0.13+0.05 0.2+0.05 0.25+0.05 0.3+0.05  ; contact.mu=0.5 contact.restitution=0.88
