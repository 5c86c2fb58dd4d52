# quick profile: a smoke run of every figure at tiny size; under 10 minutes on a 2-core machine
# (`make figures PROFILE=quick`, CI may run it). NOT a replication: N = 500 in a 5 d x 5 d cell makes a
# pile about 17 d high with a bulk region of about 10 d (~250 grains), one seed per point, and k_n only up
# to 2e6. Its tolerances in paper_targets/targets.json are smoke-level, looser than the reduced bar.
# run.max_overlap is only the numerical guard (it does not change a trajectory that does not trip it); it is
# raised where impacts are hard: soft spheres (k_n < 2e5) and dilute starts (phi_i < 0.1, long falls).
# run.energy_audit=false: no figure reads the energy audit (same trajectories bit for bit, ~1.25x faster).
set packing.n=500 packing.cell=[5,5] run.frame_every=25000 run.energy_audit=false
seeds 1
sweep mu_e0.88        2,3,4,5,6,8  contact.mu  0 0.2 0.5 1 10  ; contact.restitution=0.88
sweep mu_e0.26        2,3          contact.mu  0 0.5 10        ; contact.restitution=0.26
sweep kn_mu0_e0.88    7a  contact.kn+run.max_overlap  2e4+0.15 6e4+0.1 2e5+0.05 2e6+0.05  ; contact.mu=0 contact.restitution=0.88
sweep kn_mu0.5_e0.88  7b  contact.kn+run.max_overlap  2e4+0.15 6e4+0.1 2e5+0.05 2e6+0.05  ; contact.mu=0.5 contact.restitution=0.88
sweep kn_mu0.5_e0.50  7b  contact.kn+run.max_overlap  2e4+0.15 6e4+0.1 2e5+0.05 2e6+0.05  ; contact.mu=0.5 contact.restitution=0.50
sweep kn_mu0.5_e0.26  7b  contact.kn+run.max_overlap  2e4+0.15 6e4+0.1 2e5+0.05 2e6+0.05  ; contact.mu=0.5 contact.restitution=0.26
sweep kn_mu10_e0.26   7b  contact.kn+run.max_overlap  2e4+0.15 6e4+0.1 2e5+0.05 2e6+0.05  ; contact.mu=10 contact.restitution=0.26
sweep phii_mu0.5_e0.88 9  packing.phi_initial+run.max_overlap  0.05+0.15 0.13+0.05 0.2+0.05 0.3+0.05  ; contact.mu=0.5 contact.restitution=0.88
