# arching20 profile: evidence, not a replication profile; the follow-up of `arching` (seeds 1-8) for the claim
# pz_two_contacts_appear ("particles with as few as two contacts start to appear at mu = 0.5", Sec. III A).
# `arching` found P(z_i = 2) = 0.00064 at mu = 0.5 (6 of 9372 bulk grains) against 0.00011 at mu = 0 (1 of 9047):
# 1.7 sigma, short of the 2-sigma bar. Sample size fixed from those rates before these runs were made: for a
# difference of 0.00053 with variance (0.00064 + 0.00011)/n per grain, a 2-sigma test with 80% power needs
# n = (2 + 0.84)^2 x 0.00075 / 0.00053^2 ~ 21600 bulk grains per point, i.e. 20 seeds (~23400 at ~1170 per run).
# Because seeds 1-8 were already looked at, `arching9_20` grades the 12 new seeds alone as well.
# Same scenes as the reduced profile's mu_e0.88 points at mu = 0 and 0.5 (seeds 1-8 are cached runs of `arching`):
#   make pipeline-results PROFILE=arching20 && TOLERANCES=reduced pipeline/check.sh arching20 --only pz_two_contacts_appear
set packing.n=2000 packing.cell=[10,10] run.frame_every=25000 run.max_steps=2000000 run.energy_audit=false
sweep mu_e0.88        4  contact.mu  0 0.5  ; contact.restitution=0.88 seeds=1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20
