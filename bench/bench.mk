# Benchmark against LAMMPS pair gran/hooke/history (issue 6). Included from the Makefile with
#   -include bench/bench.mk
# and built by CMake through add_subdirectory(bench) in the top-level CMakeLists.txt.
#   make bench         installs Debian's lammps if missing, builds, runs all workloads, prints the table and
#                      writes bench/RESULTS.md (workload files are cached in $(BENCH_WORK))
#   make bench-check   10^4-step trajectory of the fixed dense pile against bench/ref/ (1 and 2 threads, and
#                      1 thread without the energy audit)
#   make bench-ref     rewrite that reference with the current code (only before an optimisation!)
BENCH_WORK ?= build-bench
BENCH_REPS ?= 3
BENCH_ARGS ?=
BENCH_REF ?= bench/ref/pile_N2000_1e4.h5
BENCH_BIN = $(BUILD)/bin/bench_settle
SUDO_IF_NEEDED = $$( [ "$$(id -u)" = 0 ] || echo sudo )

.PHONY: bench bench-lammps bench-bin bench-check bench-ref

bench-lammps:
	@if ! command -v lmp >/dev/null 2>&1 || ! command -v mpirun >/dev/null 2>&1; then \
	  echo "bench: installing Debian package lammps"; \
	  $(SUDO_IF_NEEDED) sh -c 'apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq lammps'; \
	fi
	@lmp -h | grep -q 'gran/hooke/history' || \
	  { echo "bench: this lmp has no pair_style gran/hooke/history (GRANULAR package)"; exit 1; }

bench-bin: build
	@test -x $(BENCH_BIN) || { echo "bench: $(BENCH_BIN) missing: add add_subdirectory(bench) to CMakeLists.txt"; exit 1; }

bench: bench-bin bench-lammps
	@mkdir -p $(BENCH_WORK)
	@echo "bench: load before: $$(uptime)"
	nice -n 10 $(BENCH_BIN) --work $(BENCH_WORK) --reps $(BENCH_REPS) --results bench/RESULTS.md \
	  --source "$$(git rev-parse --short HEAD)$$(git diff --quiet -- sim || echo " + uncommitted sim/ changes")" $(BENCH_ARGS)

bench-check: bench-bin
	$(BENCH_BIN) --trajectory-check $(BENCH_REF) --threads 1
	OMP_WAIT_POLICY=passive $(BENCH_BIN) --trajectory-check $(BENCH_REF) --threads 2
	$(BENCH_BIN) --trajectory-check $(BENCH_REF) --threads 1 --no-audit

bench-ref: bench-bin
	$(BENCH_BIN) --trajectory-write $(BENCH_REF) --work $(BENCH_WORK) --threads 1 \
	  --source "$$(git rev-parse HEAD)$$(git diff --quiet -- sim || echo ' + uncommitted sim/ changes')"
