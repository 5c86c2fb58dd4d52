#!/bin/sh
# run_one.sh runs/<sha> -- one settle run of the cache. settle writes OUT.h5.tmp.<pid> and renames it on
# success, so an interrupted run leaves no out.h5 and the next `make` starts it again. Then the post-files
# run.json (h5tool info) and observables.dat (h5tool observables), each written to NAME.tmp.<pid> and renamed.
# When out.h5 already exists only the post-files that are missing or older than out.h5 are made (a crash
# between settle's rename and the post-steps loses nothing). A post-step failure never costs the run: out.h5
# is kept, no partial post-file is left, one line says what failed and the exit status is still 0 (a non-zero
# exit would make `.DELETE_ON_ERROR` delete the new out.h5); pipeline/stage2.mk's own rule for the post-files
# (run_one.sh --post) then retries them and fails the make, and the next make retries them again.
# run_one.sh --post runs/<sha> -- only the post-files (missing or older than out.h5 or h5tool); exit 1 if one fails,
#   0 without out.h5 (LOCAL_RUNS=no: not run here; the out.h5 rule reported it).
# run_one.sh --check-env -- only the checks of THREADS, NICE and CHECKPOINT_EVERY below (pipeline/stage2.mk,
#   pipeline/sweep.mk and pipeline/slurm/sweep.sh call it before any run).
# THREADS: OpenMP threads, an integer 1..1024 (default: 1 under `make -j`, else all cores). NICE: nice level,
#   an integer -20..19 (default 10).
# CHECKPOINT_EVERY=S (set by the sweeps, pipeline/slurm/task.sh; seconds, 0.01..1e7): settle --checkpoint
#   <dir>/checkpoint.h5 --checkpoint-every S --resume, run in the background so that a SIGTERM/SIGINT sent to
#   this script reaches it; settle then writes the checkpoint and exits 5, and so does this script (the log
#   stays in log.tmp and the next attempt appends to it and resumes from the checkpoint).
# A bad THREADS, NICE or CHECKPOINT_EVERY is refused before anything is done (exit 2, one line; no run
# directory is touched).
# LOCAL_RUNS=no (pipeline/sweep.mk sets it once a Slurm sweep of the profile was submitted): do not run a
#   missing out.h5, report it and exit 0, so that `make figures` uses the completed runs only.
set -eu
BIN=${BIN:-build/bin}

# --- environment checks (before any run directory is touched)
bad_env() { echo "run_one: $1=$2: accepted: $3" >&2; exit 2; }
is_int() {  # digits with an optional leading minus, at most 7 characters
  case $1 in '' | - | *[!0-9-]* | ?*-*) return 1 ;; esac
  [ ${#1} -le 7 ]
}
check_env() {
  if [ -n "${THREADS:-}" ]; then
    { is_int "$THREADS" && [ "$THREADS" -ge 1 ] && [ "$THREADS" -le 1024 ]; } ||
      bad_env THREADS "$THREADS" "an integer 1..1024 (unset: 1 under make -j, else all cores)"
  fi
  if [ -n "${NICE:-}" ]; then
    { is_int "$NICE" && [ "$NICE" -ge -20 ] && [ "$NICE" -le 19 ]; } ||
      bad_env NICE "$NICE" "an integer -20..19 (unset: 10)"
  fi
  if [ -n "${CHECKPOINT_EVERY:-}" ]; then
    if ! printf '%s\n' "$CHECKPOINT_EVERY" | grep -Eqx '[+]?([0-9]+[.]?[0-9]*|[.][0-9]+)([eE][-+]?[0-9]+)?' ||
       ! awk -v s="$CHECKPOINT_EVERY" 'BEGIN { exit !(s + 0 >= 0.01 && s + 0 <= 1e7) }'; then
      bad_env CHECKPOINT_EVERY "$CHECKPOINT_EVERY" "a number of seconds 0.01..1e7 (settle --checkpoint-every)"
    fi
  fi
}
check_env

mode=run
case ${1:-} in
  --check-env) exit 0 ;;
  --post) mode=post; shift ;;
esac
dir=${1:?usage: run_one.sh [--post] runs/<sha> | run_one.sh --check-env}
sha=$(basename "$dir")
short=${sha%"${sha#????????????}"}

# --- post-files: run.json and observables.dat from out.h5 (each missing, or older than out.h5 or h5tool)
post_failed="" post_made="" made_json=0
post_one() {  # post_one NAME H5TOOL-COMMAND
  f=$dir/$1 tmp=$dir/$1.tmp.$$
  # shellcheck disable=SC3013 # (-nt: dash and bash have it)
  if [ -s "$f" ] && [ ! "$dir/out.h5" -nt "$f" ] && [ ! "$BIN/h5tool" -nt "$f" ]; then return 0; fi
  if "$BIN/h5tool" "$2" "$dir/out.h5" >"$tmp" 2>"$tmp.err" && mv -f "$tmp" "$f"; then
    rm -f "$tmp.err"; post_made="$post_made $1"; [ "$1" = run.json ] && made_json=1; return 0
  fi
  post_failed="$post_failed $1 ($BIN/h5tool $2: $(tail -n 1 "$tmp.err" 2>/dev/null | cut -c1-120))"
  rm -f "$tmp" "$tmp.err"
}
post() {
  # leftovers of an earlier attempt that was killed (the old fixed .tmp names, and ours of dead processes)
  for t in "$dir"/run.json.tmp* "$dir"/observables.dat.tmp*; do
    [ -e "$t" ] || continue
    p=${t##*.tmp.}; p=${p%.err}
    case $p in '' | *[!0-9]*) rm -f "$t" ;; *) kill -0 "$p" 2>/dev/null || rm -f "$t" ;; esac
  done
  trap 'rm -f "$dir/run.json.tmp.$$" "$dir/run.json.tmp.$$.err" "$dir/observables.dat.tmp.$$" "$dir/observables.dat.tmp.$$.err"' EXIT
  trap 'exit 130' INT
  trap 'exit 143' TERM
  post_one run.json info
  post_one observables.dat observables
  trap - EXIT INT TERM
  if [ -z "$post_failed" ] && [ $made_json = 1 ]; then
    if got=$(jq -r '.scene_sha256 // empty' "$dir/run.json" 2>/dev/null); then
      [ "$got" = "$sha" ] ||
        echo "[run] WARNING: $dir/out.h5 records scene_sha256 '$got', not the directory's identity $sha" >&2
    else
      echo "[run] $short WARNING: cannot check the scene_sha256 of $dir/run.json (jq failed or missing)" >&2
    fi
  fi
  [ -z "$post_failed" ]
}

post_existing() {  # out.h5 is there: remake what of its post-files is missing or stale, then exit
  if post; then
    [ -z "$post_made" ] || echo "[run] $short:$post_made remade from out.h5"
    exit 0
  fi
  if [ "$mode" = post ]; then
    echo "[run] $short: out.h5 kept, post-step FAILED:$post_failed" >&2; exit 1
  fi
  echo "[run] $short WARNING: out.h5 kept, post-step failed:$post_failed (remade by the next make)" >&2
  exit 0
}
if [ -f "$dir/out.h5" ] || [ "$mode" = post ]; then
  [ -f "$dir/out.h5" ] || exit 0
  post_existing
fi
if [ "${LOCAL_RUNS:-yes}" = no ]; then
  echo "[run] $short missing: not run here (LOCAL_RUNS=no: a sweep runs it; make sweep-status)" >&2
  exit 0
fi
# One settle per run directory at a time: two makes over one cache (`make figures` beside a local sweep, two ctest
# fixtures) wait for each other here, and the second finds the run done. A sweep task holds this lock already
# (pipeline/slurm/task.sh exports SWEEP_LOCK_HELD=<its run directory>); SWEEP_LOCK=no runs without it.
if [ "${SWEEP_LOCK:-yes}" != no ] && [ "${SWEEP_LOCK_HELD:-}" != "$dir" ] && command -v flock >/dev/null 2>&1; then
  exec 8>>"$dir/.sweep.lock"
  if ! flock 8; then
    echo "[run] $short: flock on $dir/.sweep.lock failed (no locking on this file system?); SWEEP_LOCK=no runs" \
      "without it" >&2
    exit 1
  fi
  if [ -f "$dir/out.h5" ]; then
    echo "[run] $short: made meanwhile by another job"
    post_existing
  fi
fi
if [ -z "${THREADS:-}" ]; then
  case " ${MAKEFLAGS:-} " in
    *" -j1 "*|*" -j 1 "*) THREADS=$(nproc) ;;
    *" -j"*|*jobserver*) THREADS=1 ;;
    *) THREADS=$(nproc) ;;
  esac
fi
# A multi-threaded settle waits for its threads several times a step. libgomp's default wait spins 3e5 times
# first: a nice'd 2-thread run whose other core is busy took 25x as long as with OMP_WAIT_POLICY=passive, which
# sleeps at once and costs 1.4-3x on a free machine. A short spin is close to the better of the two either way
# (README, Speed). The user's own GOMP_SPINCOUNT or OMP_WAIT_POLICY wins; results do not depend on it.
if [ "$THREADS" -gt 1 ] && [ -z "${GOMP_SPINCOUNT:-}" ] && [ -z "${OMP_WAIT_POLICY:-}" ]; then
  export GOMP_SPINCOUNT=1000
fi
what=$(sed -n 's/^\(n\|cell\|seed\|phi_initial\|kn\|mu\|restitution\|ke_stop\) *= *\([^#]*\).*/\1=\2/p' "$dir/scene.toml" | tr -d ' ' | tr '\n' ' ')
echo "[run] $short $what(threads $THREADS)"
start=$(date +%s)
rc=0
if [ -n "${CHECKPOINT_EVERY:-}" ]; then
  nice -n "${NICE:-10}" "$BIN/settle" "$dir/scene.toml" -o "$dir/out.h5" --threads "$THREADS" \
    --checkpoint "$dir/checkpoint.h5" --checkpoint-every "$CHECKPOINT_EVERY" --resume >>"$dir/log.tmp" 2>&1 &
  pid=$!
  trap 'kill -TERM $pid 2>/dev/null || :' TERM INT
  wait $pid || rc=$?
  while kill -0 $pid 2>/dev/null; do rc=0; wait $pid || rc=$?; done  # a trapped signal interrupts wait
  trap - TERM INT
  if [ $rc -eq 5 ]; then
    echo "[run] $short interrupted: checkpoint $dir/checkpoint.h5 (resumes on the next call)" >&2
    exit 5
  fi
else
  nice -n "${NICE:-10}" "$BIN/settle" "$dir/scene.toml" -o "$dir/out.h5" --threads "$THREADS" >"$dir/log.tmp" 2>&1 || rc=$?
fi
if [ $rc -ne 0 ] || [ ! -f "$dir/out.h5" ]; then
  mv -f "$dir/log.tmp" "$dir/log.failed"
  echo "[run] $short FAILED (exit $rc); last lines of $dir/log.failed:" >&2
  tail -n 5 "$dir/log.failed" >&2
  exit 1
fi
mv -f "$dir/log.tmp" "$dir/log"; rm -f "$dir/log.failed"
# From here on the run is done: nothing may fail the script (make would delete the new out.h5).
rm -f "$dir/run.json" "$dir/observables.dat"   # they belong to an earlier out.h5, if any
if ! post; then
  echo "[run] $short WARNING: out.h5 kept, post-step failed:$post_failed (remade by the next make)" >&2
  exit 0
fi
summary=$(jq -r '"\(.stop_reason), \(.steps) steps"' "$dir/run.json" 2>/dev/null) || summary="(run.json not read: jq failed)"
echo "[run] $short done in $(( $(date +%s) - start )) s: $summary"
