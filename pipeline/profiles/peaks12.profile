# peaks12 profile: evidence, not a replication profile; the follow-up of `peaks` (seeds 1-4) for gr_peaks_weaken
# ("the secondary peaks of g(r) weaken as mu grows", Sec. III B). `peaks` found one rise of 2.39 sigma, g at the
# sqrt(3) d peak 1.27 -> 1.33 from mu = 1 to 10 (inside the mu >= 1 plateau of z and phi_f). Sample size fixed before
# these runs: three times the seeds (1-12) shrinks the error bars by sqrt(3), so a real rise of 0.06 would show at
# about 4 sigma and no rise at all would give less than 2 sigma 95% of the time. Seeds 1-4 are `peaks`'s runs.
# Graded against the reduced tolerances:
#   make pipeline-results PROFILE=peaks12 && TOLERANCES=reduced pipeline/check.sh peaks12 --only gr_peaks_weaken
set packing.n=2000 packing.cell=[10,10] run.frame_every=25000 run.max_steps=2000000 run.energy_audit=false
sweep mu_e0.88        2,3,4,5,6,8  contact.mu  0 0.05 0.1 0.2 0.3 0.5 1 10  ; contact.restitution=0.88 seeds=1,2,3,4,5,6,7,8,9,10,11,12
