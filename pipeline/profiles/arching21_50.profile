# arching21_50 profile: evidence; the seeds 21-50 of `arching50` alone (runs shared with it), so that the
# pz_two_contacts_appear test is also made on grains no earlier look has seen (see arching50.profile).
#   make pipeline-results PROFILE=arching21_50 && TOLERANCES=reduced pipeline/check.sh arching21_50 --only pz_two_contacts_appear
set packing.n=2000 packing.cell=[10,10] run.frame_every=25000 run.max_steps=2000000 run.energy_audit=false
sweep mu_e0.88        4  contact.mu  0 0.5  ; contact.restitution=0.88 seeds=21,22,23,24,25,26,27,28,29,30,31,32,33,34,35,36,37,38,39,40,41,42,43,44,45,46,47,48,49,50
