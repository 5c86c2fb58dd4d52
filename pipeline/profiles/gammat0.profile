# gammat0 profile: evidence, not a replication profile. The mu >= 1 claims that fail at the reduced size and at the
# paper's pile height (ftfn_collapse: P(F_t/F_n) the same for every mu >= 1; z_plateau_mu_e0.26) re-measured with
# no tangential dashpot, gamma_t = 0: the paper's Eq. 3 has a gamma_t it does not give a value for, and
# ../shared/notes/protocol.md says the same group's chute-flow inputs use gamma_t = 0 (this project's default is
# gamma_t = gamma_n/2, the reference implementation's). Otherwise the reduced profile's points (mu = 1 and 10 at
# eps = 0.88 and 0.26, seeds 1 and 2), widened after those four points to the reduced profile's whole mu sweeps
# (the mu = 0 runs are the frictionless variant: no tangential force, so the same packings as the reduced runs'
# under another scene identity). Graded against the reduced tolerances:
#   make pipeline-results PROFILE=gammat0 && TOLERANCES=reduced pipeline/check.sh gammat0 --only ftfn_collapse
# run.energy_audit=false: no figure reads the energy audit (same trajectories bit for bit).
set packing.n=2000 packing.cell=[10,10] run.frame_every=25000 run.max_steps=2000000 run.energy_audit=false
set contact.gamma_t_over_gamma_n=0
seeds 1 2
sweep mu_e0.88        2,3,4,5,6,8  contact.mu  0 0.05 0.1 0.2 0.3 0.5 1 10  ; contact.restitution=0.88
sweep mu_e0.26        2,3          contact.mu  0 0.1 0.3 0.5 1 10  ; contact.restitution=0.26
