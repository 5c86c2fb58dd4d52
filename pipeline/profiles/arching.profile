# arching profile: evidence, not a replication profile. The claim pz_two_contacts_appear ("particles with as few
# as two contacts start to appear at mu = 0.5", Sec. III A) is about rare grains: in the reduced profile's two
# runs at mu = 0.5, eps = 0.88, 2 of 2348 bulk grains have z_i = 2 (0.00085 +- 0.00083), too few for a 2-sigma
# test. Pooled over mu = 0.2, 0.3, 0.5 the reduced runs have 8 such grains in 7000 (about 1 in 900), so a
# 2-sigma test at mu = 0.5 needs some 4 to 9 of them, i.e. 4000 to 8000 bulk grains: 8 seeds (about 9400).
# Same scenes as the reduced profile's mu_e0.88 points at mu = 0 and 0.5 (seeds 1 and 2 are its cached runs).
# Decided from that count before these runs were made; graded against the reduced tolerances:
#   make pipeline-results PROFILE=arching && TOLERANCES=reduced pipeline/check.sh arching --only pz_two_contacts_appear
# run.energy_audit=false: no figure reads the energy audit (same trajectories bit for bit).
set packing.n=2000 packing.cell=[10,10] run.frame_every=25000 run.max_steps=2000000 run.energy_audit=false
sweep mu_e0.88        4  contact.mu  0 0.5  ; contact.restitution=0.88 seeds=1,2,3,4,5,6,7,8
