# evr profile: error against run time (`make error-vs-runtime`, issue 5). Not drawn as a paper figure; it
# measures |measured - published| of z and phi_f at mu = 0 and mu = 0.5 (eps = 0.88, k_n = 2e5, phi_i = 0.13)
#   evr_n_*   N from 500 to 8000 at a constant pile height (~17 d; cell grows as sqrt(N), 20 grains per d^2):
#             statistics and finite size at the reduced profile's height;
#   evr_h_*   N = 2000 and 5000 in the reduced profile's 10 d x 10 d cell: pile height 17 and 42 d, the latter
#             the bulk pressure of the paper (N = 20000 in 20 x 20 is 50 grains per d^2, as N = 5000 here);
#             (N = 8000, 66 d, was dropped: ~900 CPU s per run for a point beyond the paper's pressure);
#   evr_ke_*  the stop threshold run.ke_stop from 1e-5 to 1e-8 mgd at N = 2000 in 10 x 10.
# The N = 2000, 10 x 10, ke_stop = 1e-8, seed 1 runs are the reduced profile's own (shared cache).
# Frames and the step cap as in the reduced profile (so that its runs are shared); the 42 d pile gets 3x the cap.
# run.energy_audit=false: no figure reads the energy audit (same trajectories bit for bit, ~1.25x faster).
set run.frame_every=25000 run.max_steps=2000000 run.energy_audit=false
seeds 1
sweep evr_n_mu0     evr  packing.n+packing.cell  500+[5,5] 1000+[7,7] 2000+[10,10] 4000+[14,14] 8000+[20,20]  ; contact.mu=0 contact.restitution=0.88
sweep evr_n_mu0.5   evr  packing.n+packing.cell  500+[5,5] 1000+[7,7] 2000+[10,10] 4000+[14,14] 8000+[20,20]  ; contact.mu=0.5 contact.restitution=0.88
sweep evr_h_mu0     evr  packing.n+run.max_steps  2000+2000000 5000+6000000  ; packing.cell=[10,10] contact.mu=0 contact.restitution=0.88
sweep evr_h_mu0.5   evr  packing.n+run.max_steps  2000+2000000 5000+6000000  ; packing.cell=[10,10] contact.mu=0.5 contact.restitution=0.88
sweep evr_ke_mu0    evr  run.ke_stop  1e-5 1e-6 1e-7 1e-8  ; packing.n=2000 packing.cell=[10,10] contact.mu=0 contact.restitution=0.88
sweep evr_ke_mu0.5  evr  run.ke_stop  1e-5 1e-6 1e-7 1e-8  ; packing.n=2000 packing.cell=[10,10] contact.mu=0.5 contact.restitution=0.88
