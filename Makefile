# Thin porcelain over cmake, ctest, the pipeline programs and gnuplot.
# `make figures` and `make test` do all set-up on a fresh Debian 12 machine.
BUILD ?= build
JOBS ?= $(shell nproc)
PRESET ?= release
export BUILD

.PHONY: all setup build test test-all test-unit figures clean format format-check
all: build

# BOOTSTRAP=no skips the Debian bootstrap (a cluster's login node with its own compilers and libraries, e.g. from
# modules: cmake then finds them or says which is missing).
BOOTSTRAP ?= yes
setup:
	@if [ "$(BOOTSTRAP)" = no ]; then echo "setup: BOOTSTRAP=no: no Debian packages checked"; \
	else sh pipeline/bootstrap.sh; fi

build: setup
	@# configure unless a configure finished here (a failed one leaves CMakeCache.txt but no build files)
	@{ test -f $(BUILD)/CMakeCache.txt && { test -f $(BUILD)/Makefile || test -f $(BUILD)/build.ninja; }; } || \
	  cmake --preset $(PRESET) -B $(BUILD)
	cmake --build $(BUILD) -j $(JOBS)

# Unit + integration tiers and the fast replication anchors (label `anchor`).
test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -L 'unit|integration|anchor' --timeout 1800

test-unit: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -L unit

# Every tier but the Slurm test (label `cluster`: it installs and starts Slurm daemons; `ctest -L cluster`).
test-all: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -LE cluster --timeout 7200

# C++ sources in the style of .clang-format (clang-format 14, Debian's clang-format package).
CXX_SOURCES = $$(git ls-files '*.cpp' '*.hpp' '*.inc')
format:
	clang-format -i $(CXX_SOURCES)

format-check:
	clang-format --dry-run -Werror $(CXX_SOURCES)

clean:
	rm -rf $(BUILD)

# Figures, profiles, sweeps and reports live in pipeline/pipeline.mk.
-include pipeline/pipeline.mk
-include bench/bench.mk
