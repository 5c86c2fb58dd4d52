# arching50 profile: evidence, not a replication profile; the third look at pz_two_contacts_appear ("particles with
# as few as two contacts start to appear at mu = 0.5", Sec. III A), after `arching` (seeds 1-8) and `arching20`.
# `arching20` found P(z_i = 2) = 0.000342 at mu = 0.5 (8 of 23392 bulk grains) against 0.0000885 at mu = 0 (2 of
# 22595): 1.8 sigma. Sample size fixed from those pooled rates before these runs were made: for a difference of
# 0.000253 with variance (0.000342 + 0.0000885)/n per grain, a 2-sigma test with 80% power needs
# n = (2 + 0.84)^2 x 0.000431 / 0.000253^2 ~ 54000 bulk grains per point, i.e. 46 seeds at ~1170 per run: 50 seeds.
# This is a third look at a growing sample, so its 2-sigma verdict is weaker than a single test's; `arching21_50`
# grades the 30 new seeds alone as well (a fresh sample, about 65% power).
# Same scenes as the reduced profile's mu_e0.88 points at mu = 0 and 0.5 (seeds 1-20 are cached runs of arching20,
# seeds 21-30 at mu = 0.5 of eq8):
#   make pipeline-results PROFILE=arching50 && TOLERANCES=reduced pipeline/check.sh arching50 --only pz_two_contacts_appear
set packing.n=2000 packing.cell=[10,10] run.frame_every=25000 run.max_steps=2000000 run.energy_audit=false
sweep mu_e0.88        4  contact.mu  0 0.5  ; contact.restitution=0.88 seeds=1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20,21,22,23,24,25,26,27,28,29,30,31,32,33,34,35,36,37,38,39,40,41,42,43,44,45,46,47,48,49,50
