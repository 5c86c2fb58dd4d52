# arching9_20 profile: evidence; the seeds 9-20 of `arching20` alone (runs shared with it), so that the
# pz_two_contacts_appear test is also made on grains no earlier look has seen (see arching20.profile).
#   make pipeline-results PROFILE=arching9_20 && TOLERANCES=reduced pipeline/check.sh arching9_20 --only pz_two_contacts_appear
set packing.n=2000 packing.cell=[10,10] run.frame_every=25000 run.max_steps=2000000 run.energy_audit=false
sweep mu_e0.88        4  contact.mu  0 0.5  ; contact.restitution=0.88 seeds=9,10,11,12,13,14,15,16,17,18,19,20
