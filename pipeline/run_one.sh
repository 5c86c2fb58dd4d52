#!/bin/sh
# run_one.sh runs/<sha> -- one settle run of the cache. settle writes OUT.h5.tmp.<pid> and renames it on
# success, so an interrupted run leaves no out.h5 and the next `make` starts it again.
# THREADS: OpenMP threads (default: 1 under `make -j`, else all cores). NICE: nice level (default 10).
# CHECKPOINT_EVERY=S (set by the sweeps, pipeline/slurm/task.sh): settle --checkpoint <dir>/checkpoint.h5
#   --checkpoint-every S --resume, run in the background so that a SIGTERM/SIGINT sent to this script reaches
#   it; settle then writes the checkpoint and exits 5, and so does this script (the log stays in log.tmp and
#   the next attempt appends to it and resumes from the checkpoint).
# LOCAL_RUNS=no (pipeline/sweep.mk sets it once a Slurm sweep of the profile was submitted): do not run a
#   missing out.h5, report it and exit 0, so that `make figures` uses the completed runs only.
set -eu
dir=$1
BIN=${BIN:-build/bin}
[ -f "$dir/out.h5" ] && exit 0
if [ "${LOCAL_RUNS:-yes}" = no ]; then
  sha=$(basename "$dir")
  echo "[run] ${sha%"${sha#????????????}"} missing: not run here (LOCAL_RUNS=no: a sweep runs it; make sweep-status)" >&2
  exit 0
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
sha=$(basename "$dir")
what=$(sed -n 's/^\(n\|cell\|seed\|phi_initial\|kn\|mu\|restitution\|ke_stop\) *= *\([^#]*\).*/\1=\2/p' "$dir/scene.toml" | tr -d ' ' | tr '\n' ' ')
echo "[run] ${sha%"${sha#????????????}"} $what(threads $THREADS)"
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
    echo "[run] ${sha%"${sha#????????????}"} interrupted: checkpoint $dir/checkpoint.h5 (resumes on the next call)" >&2
    exit 5
  fi
else
  nice -n "${NICE:-10}" "$BIN/settle" "$dir/scene.toml" -o "$dir/out.h5" --threads "$THREADS" >"$dir/log.tmp" 2>&1 || rc=$?
fi
if [ $rc -ne 0 ] || [ ! -f "$dir/out.h5" ]; then
  mv -f "$dir/log.tmp" "$dir/log.failed"
  echo "[run] ${sha%"${sha#????????????}"} FAILED (exit $rc); last lines of $dir/log.failed:" >&2
  tail -n 5 "$dir/log.failed" >&2
  exit 1
fi
mv -f "$dir/log.tmp" "$dir/log"; rm -f "$dir/log.failed"
"$BIN/h5tool" info "$dir/out.h5" >"$dir/run.json.tmp" && mv -f "$dir/run.json.tmp" "$dir/run.json"
"$BIN/h5tool" observables "$dir/out.h5" >"$dir/observables.dat.tmp" && mv -f "$dir/observables.dat.tmp" "$dir/observables.dat"
got=$(jq -r '.scene_sha256 // empty' "$dir/run.json")
if [ "$got" != "$sha" ]; then
  echo "[run] WARNING: $dir/out.h5 records scene_sha256 '$got', not the directory's identity $sha" >&2
fi
echo "[run] ${sha%"${sha#????????????}"} done in $(( $(date +%s) - start )) s: $(jq -r '"\(.stop_reason), \(.steps) steps"' "$dir/run.json")"
