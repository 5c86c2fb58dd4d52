# Second stage of the pipeline: runs, measurements, fits, tables, figures and the report of one profile.
# Called by pipeline/pipeline.mk after pipeline/plan.sh has written $(RUNS)/plan/$(PROFILE)/plan.mk:
#   make -f pipeline/stage2.mk PROFILE=reduced BIN=build/bin results|tables|figures|report
# Every rule's target is a file under runs/ or figures/out/, so an interrupted make resumes where it stopped
# and `make -j` runs independent settle runs in parallel (each with --threads 1, see run_one.sh).
PROFILE ?= reduced
BIN ?= build/bin
RUNS ?= runs
PIPE := pipeline
OUT := figures/out/$(PROFILE)
DATA := $(OUT)/data
RDF_WINDOW ?=
# the second Eq. 6 window of the Fig. 6 points (target alpha_window), reported next to the default one
RDF_WIDE_WINDOW ?= 1e-3 1e-1
export BIN RUNS RDF_WINDOW RDF_WIDE_WINDOW THREADS NICE

# A bad THREADS, NICE or CHECKPOINT_EVERY is refused here, once, before any run starts (run_one.sh --check-env
# names the variable, its value and the accepted range).
ENV_CHECK := $(shell THREADS='$(THREADS)' NICE='$(NICE)' CHECKPOINT_EVERY='$(CHECKPOINT_EVERY)' \
  sh $(PIPE)/run_one.sh --check-env 2>&1)
ifneq ($(ENV_CHECK),)
$(error $(ENV_CHECK))
endif

# Options that change a cached measurement or fit without changing its inputs (RDF_WINDOW, RDF_WIDE_WINDOW,
# MEASURE_OPTS, SERIES_OPTS) each have a stamp file, runs/.options/NAME, holding the value. It is rewritten only
# when the value differs from the one in it, and so becomes newer than every result made before: the results that
# depend on it (plan.sh's rules) are redone, and not reused under another value. The cache holds one value's results
# at a time, so a make is refused while another make that uses other values runs over the same cache
# (pipeline/options_guard.sh, which also writes the stamps; its refusal comes on stdout, its warnings on stderr).
# Done before the plan is read, whose prerequisites name the stamps. MAKE_PID: this make's process (the parent of the
# shell that $(shell) starts).
MAKE_PID := $(shell echo $$PPID)
OPTIONS_GUARD := $(shell $(foreach o,RDF_WINDOW RDF_WIDE_WINDOW MEASURE_OPTS SERIES_OPTS,$(o)='$(subst ','\'',$($(o)))') \
  sh $(PIPE)/options_guard.sh '$(RUNS)' '$(MAKE_PID)')
ifneq ($(OPTIONS_GUARD),)
$(error $(OPTIONS_GUARD))
endif
RDF_WINDOW_STAMP := $(RUNS)/.options/rdf_window
RDF_WIDE_WINDOW_STAMP := $(RUNS)/.options/rdf_wide_window
MEASURE_OPTS_STAMP := $(RUNS)/.options/measure_opts
SERIES_OPTS_STAMP := $(RUNS)/.options/series_opts
export SERIES_OPTS_STAMP MEASURE_OPTS SERIES_OPTS

PLAN_DIR := $(RUNS)/plan/$(PROFILE)
include $(PLAN_DIR)/plan.mk

.DELETE_ON_ERROR:
# A run's out.h5 is whole or absent (settle writes it under a temporary name and renames it into place), so make
# must never delete it: not when a post-step fails, not when make is killed in the instant between settle's rename
# and the end of the rule (it would delete a finished run, hours of work on a cluster).
.PRECIOUS: $(PLAN_RUNS)
.SUFFIXES:
.PHONY: results tables figures report convergence

# A run's post-files (run.json, observables.dat: h5tool info / observables of its out.h5) are targets of their
# own: run_one.sh makes them after settle, and this rule remakes them when they are missing or older than out.h5
# (a crash after settle, a failed post-step) or than the h5tool that wrote them (a rebuilt h5tool: cheap, ~0.1 s a
# run). A post-step failure fails this rule, never out.h5's, so .DELETE_ON_ERROR cannot delete the run.
%/run.json %/observables.dat: %/out.h5 $(BIN)/h5tool
	@$(PIPE)/run_one.sh --post $*

results: $(PLAN_MEASURES) $(PLAN_FITS) $(PLAN_POSTS)

# The tables are cheap: one stamp rebuilds all of them when any measurement, fit or the target file changes.
TABLE_DEPS := $(PLAN_MEASURES) $(PLAN_FITS) $(PLAN_POSTS) $(PLAN_DIR)/points.tsv $(PLAN_DIR)/fits.tsv \
  paper_targets/targets.json $(PIPE)/tables.sh $(PIPE)/paper_gp.jq
$(DATA)/.stamp: $(TABLE_DEPS)
	@$(PIPE)/tables.sh $(PROFILE)
	@touch $@
tables: $(DATA)/.stamp

# Figures whose series the plan contains (fig7 needs 7a or 7b series).
has_fig = $(shell cut -f4 $(PLAN_DIR)/points.tsv 2>/dev/null | tr ',' '\n' | grep -qx '$(1)' && echo yes)
FIG_LIST := $(foreach f,2 3 4 5 6 8 9,$(if $(call has_fig,$(f)),fig$(f))) \
  $(if $(call has_fig,7a)$(call has_fig,7b),fig7)
FIG_FILES := $(foreach f,$(FIG_LIST),$(OUT)/$(f).png $(OUT)/$(f).pdf)

$(OUT)/%.png $(OUT)/%.pdf: figures/%.gp figures/style.gp $(DATA)/.stamp
	@$(PIPE)/draw.sh $* $(OUT)

# Convergence of every run of the profile during settling (from /observables): figures/out/<profile>/convergence.png
$(OUT)/convergence.png $(OUT)/convergence.pdf: figures/convergence.gp figures/style.gp $(DATA)/.stamp
	@$(PIPE)/draw.sh convergence $(OUT)
convergence: $(OUT)/convergence.png

figures: $(FIG_FILES) $(OUT)/convergence.png
	@echo "figures: $(PROFILE): $(FIG_LIST) convergence -> $(OUT)/"

report: results
	@$(PIPE)/check.sh $(PROFILE) --report
