# peaks profile: evidence, not a replication profile. The reduced profile's mu_e0.88 sweep (mu = 0 ... 10,
# eps = 0.88, k_n = 2e5, phi_i = 0.13) with seeds 1-4 instead of 1-2 (seeds 1 and 2 are its cached runs), for the
# claims of that series that fail at the reduced size: gr_peaks_weaken (one 2.2-sigma rise of a g(r) peak
# between neighbouring mu), ftfn_collapse and alpha_mu0. Twice the grains per point halves the variance; the
# number of seeds was fixed before these runs. Graded against the reduced tolerances:
#   make pipeline-results PROFILE=peaks && TOLERANCES=reduced pipeline/check.sh peaks --only gr_peaks_weaken
# run.energy_audit=false: no figure reads the energy audit (same trajectories bit for bit).
set packing.n=2000 packing.cell=[10,10] run.frame_every=25000 run.max_steps=2000000 run.energy_audit=false
sweep mu_e0.88        2,3,4,5,6,8  contact.mu  0 0.05 0.1 0.2 0.3 0.5 1 10  ; contact.restitution=0.88 seeds=1,2,3,4
