#!/usr/bin/env bash
# tests/cluster/slurm_test.sh [SRC [BUILD]] -- the sweep machinery against a real Slurm on localhost
# (ctest -L cluster; issue 8). Exit 0 pass, 1 fail, 77 skip (Slurm cannot run here).
#
#  1. installs slurm-wlm, munge (and hdf5-tools for h5diff) from Debian when missing (needs root + apt);
#  2. starts munged, slurmctld and slurmd in the foreground-mode under a private temp dir, without systemd:
#     proctrack/linuxproc, task/none, no accounting, select/cons_tres (select/linear as a fallback), the node
#     line from `slurmd -C`, SlurmUser=root, free ports, its own munge socket and key;
#  3. `make pipeline-sweep PROFILE=clustertest SCHEDULER=slurm` (the real sweep path: plan.sh, the manifest,
#     ONE sbatch --array of pipeline/slurm/task.sh) on 5 tiny runs (N = 150 in 5 x 5 d);
#  4. interrupts manifest row 0 (the longer run) mid-run with `scancel --signal=TERM --batch`: the task must
#     pass SIGTERM on, settle must checkpoint and exit 5, the task must requeue itself and the requeued task
#     must resume from the checkpoint (Slurm delays a requeued job by ~2 min; the test lifts that delay with
#     `scontrol update StartTime=now`);
#  5. compares every output with the same scene run locally by plain settle (no checkpoint): all datasets
#     and attributes with h5diff (no tolerance) except /parameters, and the /parameters attributes (h5tool
#     info) except threads, command_line, wall_seconds, resumed, checkpoint_build (only a resumed run has it)
#     (and h5tool's own "file");
#  6. make sweep-status must say 5 done; a run marked failed must be resubmitted alone by make sweep-resubmit
#     (an array of exactly that index) and come back identical;
#  7. stops every daemon it started (trap EXIT), by pid.
# Environment: KEEP=1 keeps the temp dir; SLURM_TEST_BUDGET seconds for the test once its packages are installed
# (default 280).
set -uo pipefail
SRC=$(cd "${1:-$(dirname "$0")/../..}" && pwd)
BUILD=$(cd "${2:-$SRC/build}" && pwd)
BUDGET=${SLURM_TEST_BUDGET:-280}
T0=$(date +%s)
PROFILE=clustertest
unset MAKEFLAGS MFLAGS MAKELEVEL

say() { echo "[slurm_test $(( $(date +%s) - T0 ))s] $*"; }
skip() { say "SKIP: $*"; exit 77; }
FAILED=0
fail() { say "FAIL: $*"; FAILED=1; }
left() { echo $(( BUDGET - ($(date +%s) - T0) )); }

# ---------------------------------------------------------------------------------------------- 1. packages
need_pkgs=()
for p in slurmctld:slurm-wlm slurmd:slurm-wlm sbatch:slurm-client munged:munge h5diff:hdf5-tools pgrep:procps; do
  command -v "${p%%:*}" >/dev/null 2>&1 || need_pkgs+=("${p#*:}")
done
if [ ${#need_pkgs[@]} -gt 0 ]; then
  mapfile -t need_pkgs < <(printf '%s\n' "${need_pkgs[@]}" slurm-wlm | sort -u)
  [ "$(id -u)" = 0 ] || skip "not root and ${need_pkgs[*]} not installed"
  command -v apt-get >/dev/null 2>&1 || skip "no apt-get to install ${need_pkgs[*]}"
  say "installing ${need_pkgs[*]} (apt-get)"
  # keep the packages' own service units from starting with Debian's default config during the install
  made_policy=0
  if [ ! -e /usr/sbin/policy-rc.d ]; then printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d; chmod +x /usr/sbin/policy-rc.d; made_policy=1; fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get -y -q install --no-install-recommends "${need_pkgs[@]}" >/tmp/slurm_test_apt.log 2>&1 ||
    { apt-get -q update >>/tmp/slurm_test_apt.log 2>&1 &&
      apt-get -y -q install --no-install-recommends "${need_pkgs[@]}" >>/tmp/slurm_test_apt.log 2>&1; } ||
    { [ $made_policy = 1 ] && rm -f /usr/sbin/policy-rc.d; tail -n 5 /tmp/slurm_test_apt.log; skip "apt-get install ${need_pkgs[*]} failed (offline?)"; }
  [ $made_policy = 1 ] && rm -f /usr/sbin/policy-rc.d
fi
for p in slurmctld slurmd sbatch squeue scontrol scancel munged munge unmunge h5diff jq pgrep; do
  command -v "$p" >/dev/null 2>&1 || skip "$p not available"
done
# The budget is the test's own work: it starts once the packages are there (a slow mirror is not a failure).
T0=$(date +%s)
[ "$(id -u)" = 0 ] || skip "slurmd must run as root (SlurmUser=root) and this is uid $(id -u)"

# ---------------------------------------------------------------------------------------------- temp dir, cleanup
T=$(mktemp -d /tmp/silbert-slurm.XXXXXX) || skip "no temp dir"
chmod 711 "$T"
PIDS=()
cleanup() {
  local p i
  for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do
    p=${PIDS[$i]}
    kill -TERM "$p" 2>/dev/null && say "stopping pid $p ($(cat "$T/pid.$p.name" 2>/dev/null))"
  done
  for p in "${PIDS[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$p" 2>/dev/null || true
    wait "$p" 2>/dev/null || true
  done
  # job processes (slurmstepd, task.sh, settle) left by a killed slurmd: only those under our spool/runs
  for p in $(pgrep -f "$T/" 2>/dev/null); do [ "$p" != $$ ] && kill -KILL "$p" 2>/dev/null; done
  if [ "${KEEP:-0}" = 1 ] || [ "$FAILED" = 1 ]; then say "kept $T"; else rm -rf "$T"; fi
}
trap cleanup EXIT
trap 'exit 1' INT TERM
start() {  # start NAME CMD... : a daemon in the foreground mode, in the background; records its pid
  local name=$1; shift
  "$@" >"$T/log/$name.out" 2>&1 &
  PIDS+=($!); echo "$name" >"$T/pid.$!.name"
}
dump() { local f; for f in "$T"/log/*; do [ -s "$f" ] && { echo "--- $f (tail)"; tail -n 15 "$f"; }; done; }

# stable copies of the programs (others may rebuild the tree while the test runs)
mkdir -p "$T/bin" "$T/log" "$T/munge" "$T/ref"
for _ in $(seq 60); do [ -x "$BUILD/bin/settle" ] && [ -x "$BUILD/bin/h5tool" ] && break; sleep 2; done
cp "$BUILD/bin/settle" "$BUILD/bin/h5tool" "$T/bin/" || { fail "no settle/h5tool in $BUILD/bin"; exit 1; }

# ---------------------------------------------------------------------------------------------- 2. munge
chmod 711 "$T/munge"
if command -v mungekey >/dev/null 2>&1; then mungekey --create --keyfile="$T/munge/munge.key" >/dev/null 2>&1; fi
[ -s "$T/munge/munge.key" ] || dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge/munge.key"
SOCK=$T/munge/munge.socket
start munged munged -F --force --key-file="$T/munge/munge.key" --socket="$SOCK" --pid-file="$T/munge/munged.pid" \
  --log-file="$T/log/munged.log" --seed-file="$T/munge/munged.seed"
ok=0
for _ in $(seq 50); do munge -n --socket="$SOCK" 2>/dev/null | unmunge --socket="$SOCK" >/dev/null 2>&1 && { ok=1; break; }; sleep 0.1; done
[ $ok = 1 ] || { dump; skip "munged does not start"; }
say "munged up ($SOCK)"

# ---------------------------------------------------------------------------------------------- 2. slurm
free_port() {
  local p
  for p in $(shuf -i 20000-45000 -n 200); do
    (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null && continue
    grep -qx "$p" "$T/ports" 2>/dev/null && continue
    echo "$p" >>"$T/ports"; echo "$p"; return 0
  done
  return 1
}
NODELINE=$(slurmd -C 2>/dev/null | grep '^NodeName=' | sed 's/ UpTime=.*//')
[ -n "$NODELINE" ] || skip "slurmd -C gives no node line"
NODE=$(sed 's/^NodeName=\([^ ]*\).*/\1/' <<<"$NODELINE")
NCPU=$(sed -n 's/.* CPUs=\([0-9]*\).*/\1/p' <<<"$NODELINE")
export SLURM_CONF=$T/slurm.conf
write_conf() {  # write_conf SELECT
  cat >"$SLURM_CONF" <<EOF
# generated by tests/cluster/slurm_test.sh
ClusterName=silberttest
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCK
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
SelectType=$1
$( [ "$1" = select/cons_tres ] && echo "SelectTypeParameters=CR_Core" )
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=2,bf_interval=2
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=60
KillWait=10
MaxArraySize=1001
SlurmctldDebug=info
SlurmdDebug=info
$NODELINE NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=test Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
}
stop_slurm() {  # stop the slurm daemons of a failed attempt (munged stays)
  local keep=() p
  for p in "${PIDS[@]}"; do
    case $(cat "$T/pid.$p.name") in slurm*) kill -TERM "$p" 2>/dev/null; wait "$p" 2>/dev/null ;; *) keep+=("$p") ;; esac
  done
  PIDS=("${keep[@]}")
}
up=0
for select in select/cons_tres select/linear; do
  CTLD_PORT=$(free_port) && SLURMD_PORT=$(free_port) || skip "no free ports"
  rm -rf "$T/state" "$T/spool"; mkdir -p "$T/state" "$T/spool"
  write_conf "$select"
  start slurmctld slurmctld -D -i -f "$SLURM_CONF"
  for _ in $(seq 50); do scontrol ping 2>/dev/null | grep -q 'is UP' && break; sleep 0.2; done
  if ! scontrol ping 2>/dev/null | grep -q 'is UP'; then say "slurmctld ($select) did not come up"; dump; stop_slurm; continue; fi
  start slurmd slurmd -D -N "$NODE" -f "$SLURM_CONF"
  for _ in $(seq 60); do
    st=$(sinfo -h -n "$NODE" -o %t 2>/dev/null | head -n1)
    case $st in idle|mix|alloc) break ;; down*|drain*) scontrol update nodename="$NODE" state=resume 2>/dev/null ;; esac
    sleep 0.5
  done
  if [[ $st == idle || $st == mix || $st == alloc ]]; then up=1; break; fi
  say "node $NODE not idle with $select (state '$st')"; dump; stop_slurm
done
[ $up = 1 ] || skip "slurmctld/slurmd do not come up here (logs above)"
say "slurm up: $select, node $NODE ($NCPU CPUs), ports $CTLD_PORT/$SLURMD_PORT, $(sinfo --version)"

# ---------------------------------------------------------------------------------------------- 3. submit the sweep
RUNS=$T/runs
PLAN=$RUNS/plan/$PROFILE
sweep_make() { make --no-print-directory -C "$SRC" BUILD="$T" RUNS="$RUNS" PROFILE=$PROFILE THREADS=1 THROTTLE=4 \
  SLURM_TIME=00:10:00 SLURM_PARTITION=test "$@"; }
if ! sweep_make pipeline-sweep SCHEDULER=slurm >"$T/log/make-sweep.out" 2>&1; then
  cat "$T/log/make-sweep.out"; fail "make pipeline-sweep SCHEDULER=slurm failed"; exit 1
fi
cat "$T/log/make-sweep.out"
JID=$(tail -n1 "$PLAN/sweep.jobs" | cut -f1)
MAN=$(tail -n1 "$PLAN/sweep.jobs" | cut -f2)
K=$(grep -vc '^#' "$MAN")
[ "$K" -ge 4 ] || fail "manifest $MAN has $K rows (want >= 4)"
[ "$(tail -n1 "$PLAN/sweep.jobs" | cut -f3)" = "0-$((K - 1))" ] || fail "array spec is not 0-$((K - 1))"
say "array job $JID: $K tasks of $MAN"
sha_of() { awk -F'\t' -v i="$1" '!/^#/ && $1 == i { print $2 }' "$MAN"; }

# ---------------------------------------------------------------------------------------------- 4. interrupt row 0
LONG=$(sha_of 0)
# Signal once settle itself runs (its command line names the run's scene: task.sh and run_one.sh have set their
# traps by then), plus 0.5 s for its own handler: row 0 has ~4 s of work here, so the margin does not rest on a
# slow machine (the earlier fixed 2 s after sweep.running could be outrun by a machine twice as fast).
for _ in $(seq 400); do
  [ "$(squeue -h -j "${JID}_0" -o %t 2>/dev/null)" = R ] && [ -f "$RUNS/$LONG/sweep.running" ] &&
    pgrep -f -- "settle .*$LONG/scene\.toml -o" >/dev/null && break
  sleep 0.1
done
sleep 0.5
if [ -f "$RUNS/$LONG/out.h5" ]; then fail "row 0 finished before it could be interrupted"; fi
say "signalling ${JID}_0 (scancel --signal=TERM --batch)"
# (scancel retries for minutes with "Job can not be altered now" once the task has requeued itself: bound it)
timeout 5 scancel --signal=TERM --batch "${JID}_0"; rc=$?
[ $rc = 0 ] || [ $rc = 124 ] || fail "scancel --signal=TERM --batch ${JID}_0 (exit $rc)"
requeued=0
for _ in $(seq 150); do
  st=$(squeue -h -j "${JID}_0" -o '%t %r' 2>/dev/null)
  if [[ $st == PD* ]] && [ -f "$RUNS/$LONG/checkpoint.h5" ]; then requeued=1; break; fi
  sleep 0.2
done
if [ $requeued = 1 ]; then
  say "${JID}_0 requeued ($st), checkpoint $(stat -c %s "$RUNS/$LONG/checkpoint.h5") bytes; lifting the requeue delay"
  scontrol update JobId="${JID}_0" StartTime=now || fail "scontrol update StartTime=now"
else
  fail "${JID}_0 was not requeued with a checkpoint (squeue: '$st')"
fi

# ---------------------------------------------------------------------------------------------- local references
# the same scenes, plain settle, one at a time, while Slurm works
for ((i = 0; i < K; i++)); do
  s=$(sha_of "$i")
  nice -n 5 "$T/bin/settle" "$RUNS/$s/scene.toml" -o "$T/ref/$s.h5" --threads 1 >"$T/log/ref.$i.out" 2>&1 ||
    fail "local reference run of row $i failed"
done
say "local references done"

wait_queue() {  # wait_queue JOBID: until no task of it is queued or running
  while [ -n "$(squeue -h -r -j "$1" -o %i 2>/dev/null)" ]; do
    [ "$(left)" -gt 20 ] || { fail "job $1 still in the queue at the end of the budget"; squeue; return 1; }
    sleep 1
  done
}
wait_queue "$JID"
say "array job $JID left the queue"

# ---------------------------------------------------------------------------------------------- 5. compare
VOLATILE='del(.threads, .command_line, .wall_seconds, .resumed, .checkpoint_build, .file)'
compare_row() {  # compare_row INDEX
  local s; s=$(sha_of "$1")
  local out=$RUNS/$s/out.h5 ref=$T/ref/$s.h5
  [ -f "$out" ] || { fail "row $1: no $out"; return; }
  if ! h5diff --exclude-path /parameters "$ref" "$out" >"$T/log/h5diff.$1" 2>&1; then
    fail "row $1: datasets differ from the local run"; head -n 20 "$T/log/h5diff.$1"; return
  fi
  if ! diff <("$T/bin/h5tool" info "$ref" | jq -S "$VOLATILE") <("$T/bin/h5tool" info "$out" | jq -S "$VOLATILE") >"$T/log/attrdiff.$1"; then
    fail "row $1: /parameters attributes differ"; cat "$T/log/attrdiff.$1"; return
  fi
  say "row $1 ${s:0:12}: identical to the local run (h5diff datasets + /parameters attributes)"
}
for ((i = 0; i < K; i++)); do compare_row "$i"; done
TASKLOG=$PLAN/slurm/${JID}_0.out
grep -q 'interrupted at step' "$RUNS/$LONG/log" || fail "row 0: settle log shows no interruption"
grep -q 'resuming from' "$RUNS/$LONG/log" || fail "row 0: settle log shows no resume"
grep -q 'requeueing job' "$TASKLOG" || fail "row 0: task log shows no requeue"
grep -q 'restart:1' "$TASKLOG" || fail "row 0: no second attempt (restart:1) in $TASKLOG"
[ "$("$T/bin/h5tool" info "$RUNS/$LONG/out.h5" | jq -r .resumed)" = 1 ] || fail "row 0: /parameters resumed != 1"
[ -f "$RUNS/$LONG/checkpoint.h5" ] && fail "row 0: checkpoint.h5 left after the run finished"
say "row 0: $(grep -h 'interrupted at step\|resuming from' "$RUNS/$LONG/log" | sed 's|/tmp/[^ ]*|CK|' | tr '\n' ' ')"

# ---------------------------------------------------------------------------------------------- 6. status, resubmit
sweep_make sweep-status >"$T/log/status.1" 2>&1
cat "$T/log/status.1"
grep -Eq "^all +$K +$K +0 +0 +0" "$T/log/status.1" || fail "sweep-status does not say $K done"
R1=$(sha_of 1)
mv "$RUNS/$R1/out.h5" "$T/ref/row1.first.h5"
echo "settle: simulated failure (tests/cluster/slurm_test.sh)" >"$RUNS/$R1/log.failed"
sweep_make sweep-status >"$T/log/status.2" 2>&1
grep -Eq "^all +$K +$((K - 1)) +0 +1 +0" "$T/log/status.2" || { cat "$T/log/status.2"; fail "sweep-status does not show the failed row"; }
sweep_make sweep-resubmit SCHEDULER=slurm >"$T/log/resubmit.out" 2>&1 || { cat "$T/log/resubmit.out"; fail "make sweep-resubmit failed"; }
JID2=$(tail -n1 "$PLAN/sweep.jobs" | cut -f1)
SPEC2=$(tail -n1 "$PLAN/sweep.jobs" | cut -f3)
if [ "$JID2" = "$JID" ] || [ "$SPEC2" != 1 ]; then fail "sweep-resubmit submitted '$SPEC2' (job $JID2), not row 1 alone"
else
  say "resubmitted row 1 alone: job $JID2 --array=$SPEC2"
  wait_queue "$JID2"
  compare_row 1
  sweep_make sweep-status >"$T/log/status.3" 2>&1
  grep -Eq "^all +$K +$K +0 +0 +0" "$T/log/status.3" || { cat "$T/log/status.3"; fail "sweep-status after the resubmit"; }
  sweep_make sweep-resubmit SCHEDULER=slurm 2>&1 | grep -q 'nothing to resubmit' || fail "a second sweep-resubmit submitted something"
fi

if [ $FAILED = 1 ]; then dump; echo "--- $TASKLOG"; cat "$TASKLOG" 2>/dev/null; say "FAILED"; exit 1; fi
say "PASS ($(( $(date +%s) - T0 )) s)"
exit 0
