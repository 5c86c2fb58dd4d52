#!/bin/bash
# pipeline/slurm/task.sh MANIFEST [INDEX] -- one task of a sweep: the run in row INDEX of MANIFEST
# (default: $SLURM_ARRAY_TASK_ID), made by pipeline/slurm/sweep.sh. Used by both schedulers:
#   SCHEDULER=slurm   sbatch --array=... pipeline/slurm/task.sh MANIFEST   (pipeline/slurm/sweep.sh submit)
#   SCHEDULER=local   make -j N runs `task.sh MANIFEST INDEX` for every row (pipeline/sweep.mk)
# The run itself is pipeline/run_one.sh with CHECKPOINT_EVERY set, i.e. settle --checkpoint
# <run>/checkpoint.h5 --resume: a finished run is a no-op, an interrupted one resumes from its checkpoint.
#
# Preemption / time limit: sbatch --signal=B:TERM@120 (below) sends SIGTERM to this shell 120 s before the
# time limit; a preempting scheduler sends SIGTERM to every process of the job. Either way this script
# passes SIGTERM on to settle, which writes its checkpoint and exits 5; the task then requeues itself
# (scontrol requeue), and the requeued task resumes from the checkpoint. Outputs are byte-identical to an
# uninterrupted run (settle's guarantee; tests/cluster/slurm_test.sh checks it under a real Slurm).
#
# Exit status: 0 done (or already done, or another task holds the run's lock), 5 interrupted with a
# checkpoint (requeued under Slurm), anything else: the run failed (runs/<sha>/log.failed).
#SBATCH --job-name=silbert-sweep
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --requeue
#SBATCH --signal=B:TERM@120
#SBATCH --open-mode=append
set -uo pipefail
manifest=${1:?usage: task.sh MANIFEST [INDEX]}
idx=${2:-${SLURM_ARRAY_TASK_ID:-}}
[ -n "$idx" ] || { echo "task: no INDEX and no SLURM_ARRAY_TASK_ID" >&2; exit 2; }
# An array task of Slurm's gets no INDEX; the local scheduler always passes one. So a local sweep run inside a
# Slurm allocation (SLURM_JOB_ID inherited) is still local: not tagged as a Slurm task, and never requeueing the
# allocation it runs in.
if [ $# -ge 2 ]; then in_slurm=no; elif [ -n "${SLURM_JOB_ID:-}" ]; then in_slurm=yes; else in_slurm=no; fi
# sbatch runs a copy of this script from its spool directory: start in the submit directory (sbatch --chdir)
[ $in_slurm = yes ] || cd "$(dirname "$0")/../.." || exit 2
row=$(awk -F'\t' -v i="$idx" '!/^#/ && $1 == i { print; exit }' "$manifest")
[ -n "$row" ] || { echo "task: no row $idx in $manifest" >&2; exit 2; }
IFS=$'\t' read -r _ sha scene seed out series _ <<<"$row"
dir=$(dirname "$out")
[ "$scene" = "$dir/scene.toml" ] || { echo "task: row $idx: scene $scene is not $dir/scene.toml" >&2; exit 2; }
[ -f "$scene" ] || { echo "task: row $idx: $scene missing (is the file system shared with the submit host?)" >&2; exit 2; }

# LOCAL_RUNS=no (make's "a Slurm sweep owns this profile", exported into sbatch's environment) is not for us:
# the task is what runs the run.
export BIN=${BIN:-build/bin} CHECKPOINT_EVERY=${CHECKPOINT_EVERY:-600} LOCAL_RUNS=yes
if [ $in_slurm = yes ]; then
  export THREADS=${THREADS:-${SLURM_CPUS_PER_TASK:-1}} NICE=${NICE:-0}
  tag="slurm:${SLURM_ARRAY_JOB_ID:-$SLURM_JOB_ID}_${SLURM_ARRAY_TASK_ID:-} job:$SLURM_JOB_ID restart:${SLURM_RESTART_COUNT:-0}"
else
  tag="local"
fi
# a bad THREADS, NICE or CHECKPOINT_EVERY: one message, exit 2, before the run directory is touched
sh pipeline/run_one.sh --check-env || exit 2
ts() { date '+%F %T'; }
echo "[task $(ts)] index $idx ${sha:0:12} $series seed $seed on $(hostname) ($tag, threads ${THREADS:-auto})"
[ -f "$out" ] && { echo "[task $(ts)] index $idx: $out exists; nothing to do"; exit 0; }

# One task per run at a time (a resubmission racing a straggler, make figures running it locally, ...).
if [ "${SWEEP_LOCK:-yes}" != no ] && command -v flock >/dev/null 2>&1; then
  exec 9>>"$dir/.sweep.lock"
  # flock -n exits 1 when the lock is held; any other failure (a file system without locks: ENOSYS, ENOLCK) is
  # not "someone else has it" and must not make every task a silent no-op.
  rc=0
  flock -n 9 || rc=$?
  if [ $rc -eq 1 ]; then
    echo "[task $(ts)] index $idx: another task holds $dir/.sweep.lock; leaving the run to it"; exit 0
  elif [ $rc -ne 0 ]; then
    echo "[task $(ts)] index $idx: flock on $dir/.sweep.lock failed (exit $rc: no locking on this file system?);" \
      "set SWEEP_LOCK=no to run without it" >&2
    exit 1
  fi
  export SWEEP_LOCK_HELD=$dir  # run_one.sh takes the same lock unless its caller holds it
fi
printf '%s\t%s\t%s\t%s\n' "${tag%% *}" "$(hostname)" "$$" "$(date +%s)" >"$dir/sweep.running"
cleanup() { rm -f "$dir/sweep.running"; }
trap cleanup EXIT

pid=
forward() { echo "[task $(ts)] index $idx: got $1, passing SIGTERM to the run (checkpoint, exit 5)"; [ -n "$pid" ] && kill -TERM "$pid" 2>/dev/null; }
trap 'forward SIGTERM' TERM
trap 'forward SIGINT' INT
pipeline/run_one.sh "$dir" &
pid=$!
rc=0
wait "$pid" || rc=$?
while kill -0 "$pid" 2>/dev/null; do rc=0; wait "$pid" || rc=$?; done   # wait again after a trapped signal

[ $rc -eq 0 ] && [ ! -f "$out" ] && { echo "[task $(ts)] index $idx: run_one.sh left no $out"; rc=1; }
case $rc in
  0) echo "[task $(ts)] index $idx: done: $out" ;;
  5) echo "[task $(ts)] index $idx: interrupted; checkpoint $dir/checkpoint.h5"
     cleanup
     if [ $in_slurm = yes ] && [ "${SWEEP_NO_REQUEUE:-0}" != 1 ]; then
       echo "[task $(ts)] index $idx: requeueing job $SLURM_JOB_ID (it resumes from the checkpoint)"
       scontrol requeue "$SLURM_JOB_ID" || echo "[task $(ts)] index $idx: scontrol requeue failed (make sweep-resubmit resumes it)"
     fi ;;
  *) echo "[task $(ts)] index $idx: FAILED (exit $rc): $dir/log.failed" ;;
esac
exit "$rc"
