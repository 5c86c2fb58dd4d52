# Pipeline targets, included at the end of the top-level Makefile (which defines BUILD, setup, build, test).
#
#   make figures [PROFILE=quick|reduced|full] [FIGS="2 7"]   runs what is missing, measures, fits, draws
#   make results / tables / report   PROFILE=...           stop after the fits / the tables / write the report
#   make error-vs-runtime                                   z, phi error against CPU time (pipeline/profiles/evr)
#   make export RUN=runs/<sha>[/out.h5]                     LAMMPS dump + XDMF beside the run's HDF5
#   make plan PROFILE=...                                   list the runs a profile needs and which exist
#   make clean-figures                                      remove figures/out (the run cache stays)
# Runs go to the cache runs/<sha>/ (sha = SHA-256 of the resolved scene) and are shared by every figure and
# profile that needs the same scene. `make -j N figures` runs N settle runs at once, each with --threads 1.
PROFILE ?= reduced
FIGS ?=
RUNS ?= runs
PIPE_BIN = $(abspath $(BUILD))/bin
PIPE_STAGE2 = $(MAKE) --no-print-directory -f pipeline/stage2.mk PROFILE=$(PROFILE) BIN=$(PIPE_BIN) RUNS=$(RUNS)

.PHONY: figures results tables report plan pipeline-plan pipeline-results pipeline-figures pipeline-report \
  error-vs-runtime pipeline-evr export clean-figures

# --- user targets: set up and build first ---
figures: build
	+@$(MAKE) --no-print-directory pipeline-figures
results: build
	+@$(MAKE) --no-print-directory pipeline-results
tables: build
	+@$(MAKE) --no-print-directory pipeline-plan
	+@$(PIPE_STAGE2) tables
report: build
	+@$(MAKE) --no-print-directory pipeline-report
error-vs-runtime: build
	+@$(MAKE) --no-print-directory pipeline-evr
plan: build
	+@$(MAKE) --no-print-directory pipeline-plan
	@pipeline/status.sh $(PROFILE)

# --- the same without the build step (used by ctest, which runs inside a finished build) ---
pipeline-plan:
	@BIN=$(PIPE_BIN) RUNS=$(RUNS) bash pipeline/plan.sh $(PROFILE) $(FIGS)
pipeline-results: pipeline-plan
	+@$(PIPE_STAGE2) results
# With FIGS the plan holds only those figures' series, so a report would grade the rest MISSING and replace the
# whole profile's REPORT: a subset draws its figures and leaves the report alone.
pipeline-figures: pipeline-plan
	+@$(PIPE_STAGE2) figures
	+@$(if $(strip $(FIGS)),echo "figures: FIGS=$(FIGS) is a subset of the profile: paper_targets/ REPORT left as it was",$(PIPE_STAGE2) report)
pipeline-report: pipeline-plan
	+@$(if $(strip $(FIGS)),echo "report: FIGS=$(FIGS) is a subset of the profile: no report (run it without FIGS)" >&2; exit 2,$(PIPE_STAGE2) report)

# Error against run time: the evr profile (N from 500 to 8000, stop threshold 1e-5 .. 1e-8 mgd, mu = 0 and
# 0.5) plus figures/out/error_vs_runtime.{png,pdf,dat,md}; the next reduced report (check.sh --report) adds the .md
# table to paper_targets/REPORT.md.
pipeline-evr:
	+@$(MAKE) --no-print-directory pipeline-plan PROFILE=evr FIGS=
	+@$(MAKE) --no-print-directory -f pipeline/stage2.mk PROFILE=evr BIN=$(PIPE_BIN) RUNS=$(RUNS) results tables convergence
	@BIN=$(PIPE_BIN) RUNS=$(RUNS) pipeline/evr.sh

# Exporters: make export RUN=runs/<sha> (or a path to any settle .h5) [FRAMES=last|all]
FRAMES ?= last
export: build
	@test -n "$(RUN)" || { echo "usage: make export RUN=runs/<sha>[/out.h5] [FRAMES=last|all]"; exit 2; }
	@h5="$(RUN)"; [ -d "$$h5" ] && h5="$$h5/out.h5"; \
	  $(PIPE_BIN)/h5tool lammps "$$h5" -o "$${h5%.h5}.lammpstrj" --frames $(FRAMES) && \
	  $(PIPE_BIN)/h5tool xdmf "$$h5" -o "$${h5%.h5}.xdmf" && \
	  echo "export: $${h5%.h5}.lammpstrj (OVITO), $${h5%.h5}.xdmf (ParaView; reads $$h5)"

clean-figures:
	rm -rf figures/out
-include pipeline/sweep.mk
