# Sweeps: every run of a profile as one batch of independent tasks (included by pipeline/pipeline.mk;
# see pipeline/SLURM.md).
#
#   make sweep PROFILE=full SCHEDULER=slurm [SLURM_PARTITION=p SLURM_ACCOUNT=a SLURM_TIME=12:00:00 THREADS=1
#              THROTTLE=64 ...]    manifest + ONE `sbatch --array=0-(K-1)%THROTTLE pipeline/slurm/task.sh`
#   make -j N sweep PROFILE=... SCHEDULER=local    the same manifest on this machine, N tasks at a time
#   make sweep-status PROFILE=...      done / running / failed / pending runs per figure
#   make sweep-resubmit PROFILE=...    sbatch only the failed, lost and pending-but-not-queued rows
#   make sweep-manifest PROFILE=...    only write the manifest ($(RUNS)/plan/PROFILE/sweep.tsv)
#   make sweep-estimate PROFILE=...    core-hours and wall time on some core counts (a model, not a measurement)
#   make figures PROFILE=...           after a Slurm sweep was submitted (runs/plan/PROFILE/sweep.jobs exists):
#                                      uses the completed runs only and lists the missing ones (LOCAL_RUNS=no;
#                                      LOCAL_RUNS=yes runs the missing ones here as before)
# FIGS="..." restricts the sweep to the series those figures need, as for `make figures`.
# Each task runs pipeline/run_one.sh with settle --checkpoint runs/<sha>/checkpoint.h5 --resume, so a
# requeued, resubmitted or re-run task continues where the last one stopped and a finished one is a no-op.
SCHEDULER ?= slurm
SLURM_PARTITION ?=
SLURM_ACCOUNT ?=
SLURM_QOS ?=
SLURM_TIME ?= 12:00:00
SLURM_MEM ?=
SLURM_EXTRA ?=
THROTTLE ?= 64
SIGNAL_LEAD ?= 120
CHECKPOINT_EVERY ?= 600
SWEEP_SH = pipeline/slurm/sweep.sh
SWEEP_ENV = BIN=$(PIPE_BIN) RUNS=$(RUNS) SLURM_PARTITION='$(SLURM_PARTITION)' SLURM_ACCOUNT='$(SLURM_ACCOUNT)' \
  SLURM_QOS='$(SLURM_QOS)' SLURM_TIME='$(SLURM_TIME)' SLURM_MEM='$(SLURM_MEM)' SLURM_EXTRA='$(SLURM_EXTRA)' \
  THROTTLE='$(THROTTLE)' SIGNAL_LEAD='$(SIGNAL_LEAD)' CHECKPOINT_EVERY='$(CHECKPOINT_EVERY)' \
  THREADS='$(if $(THREADS),$(THREADS),1)' NICE='$(NICE)'

# Once a Slurm sweep of the profile was submitted, `make figures` must not start the same runs here (they
# may be queued or running on the cluster): run_one.sh then reports a missing run instead of running it.
LOCAL_RUNS ?= $(if $(wildcard $(RUNS)/plan/$(PROFILE)/sweep.jobs),no,yes)
export LOCAL_RUNS

.PHONY: sweep pipeline-sweep sweep-manifest sweep-status sweep-resubmit sweep-estimate sweep-local-tasks \
  pipeline-env-check

# THREADS, NICE and CHECKPOINT_EVERY are checked once, before the plan (and so before any run directory is
# touched): one message naming the variable, its value and the accepted range, exit 2 (run_one.sh --check-env).
# This holds for every target that plans (figures, results, sweep, ...), not only the sweeps.
pipeline-plan: pipeline-env-check
pipeline-env-check:
	@THREADS='$(THREADS)' NICE='$(NICE)' CHECKPOINT_EVERY='$(CHECKPOINT_EVERY)' sh pipeline/run_one.sh --check-env

sweep: build
	+@$(MAKE) --no-print-directory pipeline-sweep

# (without the build step, like the other pipeline-* targets; tests/cluster uses it)
pipeline-sweep: pipeline-plan
ifeq ($(SCHEDULER),slurm)
	@$(SWEEP_ENV) bash $(SWEEP_SH) submit $(PROFILE)
else ifeq ($(SCHEDULER),local)
	+@man=$$($(SWEEP_ENV) bash $(SWEEP_SH) manifest $(PROFILE)) && \
	  echo "sweep: $(PROFILE): $$(grep -vc '^#' $$man) runs of $$man on this machine (make -j N: N at a time)" && \
	  $(MAKE) --no-print-directory -k -f pipeline/sweep.mk sweep-local-tasks SWEEP_MANIFEST=$$man \
	    BIN=$(PIPE_BIN) RUNS=$(RUNS) CHECKPOINT_EVERY=$(CHECKPOINT_EVERY) LOCAL_RUNS=yes; \
	  rc=$$?; $(SWEEP_ENV) bash $(SWEEP_SH) status $(PROFILE); exit $$rc
else
	@echo "sweep: SCHEDULER=$(SCHEDULER): accepted slurm, local" >&2; exit 2
endif

sweep-manifest: pipeline-plan
	@$(SWEEP_ENV) bash $(SWEEP_SH) manifest $(PROFILE)

sweep-status:
	@$(SWEEP_ENV) bash $(SWEEP_SH) status $(PROFILE)

sweep-resubmit: pipeline-plan
	@$(SWEEP_ENV) bash $(SWEEP_SH) resubmit $(PROFILE)

sweep-estimate: pipeline-plan
	@$(SWEEP_ENV) bash $(SWEEP_SH) estimate $(PROFILE)

# SCHEDULER=local: one phony target per manifest row (this file run on its own by the recipe above).
ifdef SWEEP_MANIFEST
SWEEP_IDX := $(shell awk -F'\t' '!/^\#/ { print $$1 }' $(SWEEP_MANIFEST))
export BIN RUNS CHECKPOINT_EVERY THREADS NICE
sweep-local-tasks: $(addprefix sweep-task-,$(SWEEP_IDX))
SWEEP_LOGS := $(patsubst %/sweep/,%/local,$(dir $(SWEEP_MANIFEST)))
$(addprefix sweep-task-,$(SWEEP_IDX)): sweep-task-%:
	@mkdir -p $(SWEEP_LOGS); bash pipeline/slurm/task.sh $(SWEEP_MANIFEST) $* >>$(SWEEP_LOGS)/$*.out 2>&1 || \
	  { rc=$$?; if [ $$rc -eq 5 ]; then echo "[sweep] task $* interrupted (checkpoint kept; make sweep resumes it)" >&2; \
	    else echo "[sweep] task $* FAILED (exit $$rc; $(SWEEP_LOGS)/$*.out)" >&2; fi; exit $$rc; }
	@echo "[sweep] task $* finished: $$(awk -F'\t' '!/^#/ && $$1 == $* { print substr($$2, 1, 12) " " $$6 " seed " $$4 }' $(SWEEP_MANIFEST))"
.PHONY: $(addprefix sweep-task-,$(SWEEP_IDX))
endif
