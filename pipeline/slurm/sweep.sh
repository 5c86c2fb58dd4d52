#!/usr/bin/env bash
# sweep.sh COMMAND PROFILE -- sweep manifests, Slurm submission and status (called by pipeline/sweep.mk).
#
#   manifest PROFILE   write $RUNS/plan/PROFILE/sweep.tsv from the plan that pipeline/plan.sh made
#                      (runs/plan/PROFILE/points.tsv) and an immutable copy sweep/<hash>.tsv; print the copy's path
#   submit PROFILE     sbatch the whole manifest as ONE array job (indices 0..K-1, throttled with %THROTTLE)
#   resubmit PROFILE   sbatch only the rows that are failed, lost or pending and not in the queue
#   status PROFILE     done / running / failed / pending runs per figure (and the failed ones with their reason)
#   todo PROFILE       print the indices `resubmit` would submit (Slurm array syntax), nothing if none
#   estimate PROFILE   core-hours of the manifest from a steps model and a speed (see RATE, STEPS0 below)
#
# Manifest columns (tab-separated, one row per distinct run, `#` lines are comments):
#   index  id (scene sha256)  scene (resolved scene.toml)  seed  output (out.h5)  series (name:x,...)  figs
# The row order is the order in which plan.sh first meets each run, so the same plan gives the same manifest;
# a submission always names its immutable copy sweep/<hash>.tsv, so the indices of a queued array keep their
# meaning when the plan changes later. Paths are as RUNS gives them (relative to the repository root, where
# every task starts: sbatch --chdir).
#
# State of a run (status): done = out.h5 exists; running = <run>/sweep.running names a live task (a Slurm task
# in squeue state R, or a local pid that is alive); failed = <run>/log.failed (settle failed) or a stale
# sweep.running (the task vanished: node failure, SIGKILL) = "lost"; pending = everything else (queued, never
# started, or interrupted with a checkpoint.h5 that the next attempt resumes).
#
# Environment: RUNS (default runs), BIN (settle etc.), and for submit/resubmit the SLURM_* variables of
# pipeline/sweep.mk: SLURM_PARTITION SLURM_ACCOUNT SLURM_TIME SLURM_MEM SLURM_QOS SLURM_EXTRA THREADS THROTTLE
# SIGNAL_LEAD CHECKPOINT_EVERY NICE; SBATCH (the sbatch program, default sbatch).
set -euo pipefail
set -f
cmd=${1:?usage: sweep.sh manifest|submit|resubmit|status|todo|estimate PROFILE}
PROFILE=${2:?usage: sweep.sh $cmd PROFILE}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
cd "$ROOT"
RUNS=${RUNS:-runs}
PLAN=$RUNS/plan/$PROFILE
MAN=$PLAN/sweep.tsv
JOBS=$PLAN/sweep.jobs          # one line per submission: job id, manifest copy, indices, date
SBATCH=${SBATCH:-sbatch}

die() { echo "sweep: $*" >&2; exit 2; }

# ---------------------------------------------------------------------------------------------- manifest
make_manifest() {
  [ -f "$PLAN/points.tsv" ] || die "no plan $PLAN/points.tsv (run pipeline/plan.sh $PROFILE first)"
  local tmp hash
  tmp=$(mktemp "$MAN.XXXXXX")
  # points.tsv: series x pointkey figs sha,sha,... overrides
  awk -F'\t' -v runs="$RUNS" '
    { n = split($5, s, ",")
      for (i = 1; i <= n; i++) {
        id = s[i]
        if (!(id in row)) { row[id] = K++; order[row[id]] = id }
        ser[id] = ser[id] (ser[id] == "" ? "" : ",") $1 ":" $2
        m = split($4, f, ",")
        for (j = 1; j <= m; j++) if (!((id, f[j]) in hasfig)) {
          hasfig[id, f[j]] = 1; figs[id] = figs[id] (figs[id] == "" ? "" : ",") f[j] }
      } }
    END {
      for (k = 0; k < K; k++) {
        id = order[k]; scene = runs "/" id "/scene.toml"; seed = "?"
        while ((getline line < scene) > 0)
          if (line ~ /^seed *= */) { sub(/^seed *= */, "", line); sub(/[ \t#].*$/, "", line); seed = line }
        close(scene)
        printf "%d\t%s\t%s\t%s\t%s\t%s\t%s\n", k, id, scene, seed, runs "/" id "/out.h5", ser[id], figs[id]
      } }' "$PLAN/points.tsv" >"$tmp.rows"
  { echo "# sweep manifest of profile $PROFILE (pipeline/slurm/sweep.sh; $(wc -l <"$tmp.rows") runs)"
    printf '#index\tid\tscene\tseed\toutput\tseries\tfigs\n'
    cat "$tmp.rows"; } >"$tmp"
  rm -f "$tmp.rows"
  hash=$(sha256sum "$tmp" | cut -c1-12)
  mkdir -p "$PLAN/sweep" "$PLAN/slurm"
  [ -f "$PLAN/sweep/$hash.tsv" ] || cp "$tmp" "$PLAN/sweep/$hash.tsv"
  if [ -f "$MAN" ] && cmp -s "$tmp" "$MAN"; then rm -f "$tmp"; else mv -f "$tmp" "$MAN"; fi
  echo "$PLAN/sweep/$hash.tsv"
}

rows() { grep -v '^#' "$1"; }   # manifest rows without comments

# ---------------------------------------------------------------------------------------------- queue
# queue_states: "sha state jobid_index reason" for every task of this profile's sweeps that Slurm still knows
queue_states() {
  command -v squeue >/dev/null 2>&1 || return 0
  local out
  # only this user's jobs: another user's sweep of the same profile and commit has the same job names
  out=$(squeue -h -r -u "$(id -un)" -o '%j|%K|%t|%i|%r' 2>/dev/null) || { echo "! squeue-failed"; return 0; }
  printf '%s\n' "$out" | awk -F'|' -v p="silbert-$PROFILE-" -v plan="$PLAN" '
    index($1, p) == 1 && $2 ~ /^[0-9]+$/ {
      h = substr($1, length(p) + 1); f = plan "/sweep/" h ".tsv"
      if (!(h in loaded)) { loaded[h] = 1
        while ((getline line < f) > 0) if (line !~ /^#/) { split(line, c, "\t"); sha[h, c[1]] = c[2] } close(f) }
      if ((h, $2) in sha) print sha[h, $2], $3, $4, ($5 == "" ? "-" : $5) }'
}

# run_state SHA -> done | running | failed | lost | pending   (QSTATE[sha] from queue_states)
declare -A QSTATE=()
# QHELD[sha]: the task is pending on a hold (reason JobHeldUser or JobHeldAdmin): queued, so never resubmitted, but
# it runs only after `scontrol release`; status counts these separately
declare -A QHELD=()
QUEUE_FAILED=0
load_queue() {
  local s st reason
  while read -r s st _ reason; do
    [ -n "$s" ] || continue
    if [ "$s" = "!" ]; then QUEUE_FAILED=1; continue; fi
    # a requeued task may be listed once; R wins over PD
    if [ "${QSTATE[$s]:-}" != R ]; then QSTATE[$s]=$st; fi
    case ${QSTATE[$s]}:$reason in PD:JobHeld*) QHELD[$s]=1 ;; R:*) unset "QHELD[$s]" ;; esac
  done < <(queue_states)
}
run_state() {
  local d=$RUNS/$1 host pid tag
  [ -f "$d/out.h5" ] && { echo "done"; return; }
  if [ -f "$d/sweep.running" ]; then
    read -r tag host pid _ <"$d/sweep.running" || true
    case $tag in
      local*) if [ "$host" = "$(hostname)" ] && kill -0 "$pid" 2>/dev/null; then echo running; return; fi
              [ "$host" != "$(hostname)" ] && { echo running; return; } ;;   # cannot check another host
      *) case ${QSTATE[$1]:-} in R|CG|S|ST) echo running; return ;; PD|CF|RQ|RS|RH|RD) echo pending; return ;; esac
         if ! command -v squeue >/dev/null 2>&1; then echo running; return; fi ;;
    esac
    echo lost; return
  fi
  case ${QSTATE[$1]:-} in R|CG|CF) echo running; return ;; esac
  [ -f "$d/log.failed" ] && { echo failed; return; }
  echo pending
}

# ---------------------------------------------------------------------------------------------- sbatch
# check_submit_env: the variables of a submission, before anything is written (one message, exit 2)
check_submit_env() {
  local t=${SLURM_TIME:-12:00:00} msg
  # THREADS, NICE, CHECKPOINT_EVERY: the checks of run_one.sh (the tasks' own), with the sweep's defaults
  if ! msg=$(THREADS=${THREADS:-1} NICE=${NICE:-0} CHECKPOINT_EVERY=${CHECKPOINT_EVERY:-600} \
             sh "$ROOT/pipeline/run_one.sh" --check-env 2>&1); then
    msg=${msg#run_one: }; die "${msg/ (unset: 1 under make -j, else all cores)/}"
  fi
  if ! [[ ${SIGNAL_LEAD:-120} =~ ^[0-9]{1,5}$ ]] || [ "${SIGNAL_LEAD:-120}" -gt 65535 ]; then
    die "SIGNAL_LEAD=${SIGNAL_LEAD:-}: accepted: an integer 0..65535 (seconds before the time limit; sbatch --signal=B:TERM@S)"
  fi
  if ! [[ ${THROTTLE:-64} =~ ^[0-9]{1,7}$ ]] || [ "${THROTTLE:-64}" -lt 1 ]; then
    die "THROTTLE=${THROTTLE:-}: accepted: an integer >= 1 (tasks running at once; sbatch --array=...%N)"
  fi
  [[ $t =~ ^([0-9]+|[0-9]+:[0-9]+|[0-9]+:[0-9]+:[0-9]+|[0-9]+-[0-9]+|[0-9]+-[0-9]+:[0-9]+|[0-9]+-[0-9]+:[0-9]+:[0-9]+|UNLIMITED|INFINITE|unlimited|infinite)$ ]] ||
    die "SLURM_TIME=$t: accepted: sbatch --time formats M, M:S, H:M:S, D-H, D-H:M, D-H:M:S (e.g. 12:00:00, 1-00:00:00)"
}

submit() {  # submit MANIFEST_COPY ARRAYSPEC
  local man=$1 spec=$2 hash jid out opts=()
  command -v "$SBATCH" >/dev/null 2>&1 || die "$SBATCH not found (SCHEDULER=slurm needs a Slurm client)"
  hash=$(basename "$man" .tsv)
  opts=(--parsable --job-name="silbert-$PROFILE-$hash" --array="$spec%${THROTTLE:-64}"
        --chdir="$ROOT" --output="$PLAN/slurm/%A_%a.out" --open-mode=append
        --requeue --signal="B:TERM@${SIGNAL_LEAD:-120}"
        --nodes=1 --ntasks=1 --cpus-per-task="${THREADS:-1}" --time="${SLURM_TIME:-12:00:00}")
  [ -n "${SLURM_PARTITION:-}" ] && opts+=(--partition="$SLURM_PARTITION")
  [ -n "${SLURM_ACCOUNT:-}" ] && opts+=(--account="$SLURM_ACCOUNT")
  [ -n "${SLURM_QOS:-}" ] && opts+=(--qos="$SLURM_QOS")
  [ -n "${SLURM_MEM:-}" ] && opts+=(--mem="$SLURM_MEM")
  # shellcheck disable=SC2206
  [ -n "${SLURM_EXTRA:-}" ] && opts+=(${SLURM_EXTRA})
  opts+=(--export="ALL,BIN=${BIN:-$ROOT/build/bin},RUNS=$RUNS,THREADS=${THREADS:-1},NICE=${NICE:-0},CHECKPOINT_EVERY=${CHECKPOINT_EVERY:-600}")
  echo "sweep: $SBATCH ${opts[*]} pipeline/slurm/task.sh $man" >&2
  out=$("$SBATCH" "${opts[@]}" pipeline/slurm/task.sh "$man") || die "sbatch failed"
  # sbatch --parsable prints "ID" or "ID;CLUSTER"; anything else is not recorded (sweep.jobs switches make figures
  # to LOCAL_RUNS=no, so only a real job id may go there)
  out=${out%"${out##*[![:space:]]}"}   # trailing blanks, a CR
  jid=${out%%;*}
  if ! [[ $jid =~ ^[0-9]+$ ]]; then
    echo "sweep: $SBATCH printed '$(printf '%s' "$out" | tr '\n' ' ' | cut -c1-200)', not a job id (ID or ID;CLUSTER);" \
         "nothing recorded in $JOBS (check squeue for a job named silbert-$PROFILE-$hash)" >&2
    exit 1
  fi
  printf '%s\t%s\t%s\t%s\n' "$jid" "$man" "$spec" "$(date -Is)" >>"$JOBS"
  echo "sweep: $PROFILE: submitted array job $jid ($(count_spec "$spec") tasks, at most ${THROTTLE:-64} at once);" \
       "logs $PLAN/slurm/${jid}_<index>.out; make sweep-status PROFILE=$PROFILE" >&2
  echo "$jid"
}

compress() {  # 0 1 2 5 7 8 -> 0-2,5,7-8
  awk 'NF { if (s == "") { s = e = $1 } else if ($1 == e + 1) { e = $1 }
            else { o = o (o == "" ? "" : ",") (s == e ? s : s "-" e); s = e = $1 } }
       END { if (s != "") o = o (o == "" ? "" : ",") (s == e ? s : s "-" e); print o }'
}
count_spec() { awk -v s="$1" 'BEGIN { n = split(s, p, ","); t = 0
  for (i = 1; i <= n; i++) { if (split(p[i], r, "-") == 2) t += r[2] - r[1] + 1; else t++ } print t }'; }

todo_indices() {  # rows of MANIFEST that are failed, lost or pending and not queued
  local man=$1 idx id st
  load_queue
  # without squeue's answer a live task would look lost and be submitted a second time
  if [ $QUEUE_FAILED = 1 ]; then
    echo "sweep: squeue failed, so queued and lost tasks cannot be told apart; nothing submitted (try again later)" >&2
    return 2
  fi
  while IFS=$'\t' read -r idx id _; do
    [ -n "${QSTATE[$id]:-}" ] && continue
    st=$(run_state "$id")
    case $st in failed|lost|pending) echo "$idx" ;; esac
  done < <(rows "$man") | compress
}

# ---------------------------------------------------------------------------------------------- estimate
# Steps to rest of one run: STEPS_LO..STEPS_HI (default 3e6..8e6, N = 20000 at k_n = 2e5) times
# (k_n/2e5)^(1/4) (which gives the paper's (4-8)e7 at 2e9), capped at run.max_steps; scaled by (N/20000)^(1/3)
# for smaller piles (crude: the fall and settling time grow with the pile height). Speed RATE particle-steps
# per core-second (default 1.0e7: whole N = 2000 runs of the reduced profile averaged 1.44e7 on one core of the
# development machine, falling stage included; the dense N = 20000 stage runs at 8e6 (make bench)), THREADS
# cores per run at an assumed parallel efficiency EFF (0.8). A model, not a measurement.
estimate() {
  local man=$1
  rows "$man" | while IFS=$'\t' read -r idx id scene _; do
    awk -v id="$id" '
      /^\[/ { sec = $0 } /=/ { k = $1; v = $3
        if (sec == "[packing]" && k == "n") n = v; if (sec == "[contact]" && k == "kn") kn = v
        if (sec == "[run]" && k == "max_steps") ms = v }
      END { print id, n, kn, ms }' "$scene"
  done | awk -v lo="${STEPS_LO:-3e6}" -v hi="${STEPS_HI:-8e6}" -v rate="${RATE:-1.0e7}" -v th="${THREADS:-1}" -v eff="${EFF:-0.8}" '
    function steps(s0, n, kn, ms,   s) { s = s0 * (kn / 2e5) ^ 0.25 * (n < 20000 ? (n / 20000) ^ (1/3) : 1)
                                         return s > ms ? ms : s }
    { n = $2; kn = $3; ms = $4; a = steps(lo, n, kn, ms); b = steps(hi, n, kn, ms)
      cls = sprintf("N=%d kn=%g", n, kn); cnt[cls]++; sa[cls] = a; sb[cls] = b
      ca = n * a / rate; cb = n * b / rate; ta += ca; tb += cb; if (cb > mx) { mx = cb; mxa = ca }; K++ }
    END {
      f = (th == 1 ? 1 : th * eff)
      printf "%-22s %5s %18s %16s %16s\n", "class", "runs", "steps", "h/run (1 core)", "core-h (class)"
      srt = "sort -t= -k3 -g"
      for (c in cnt) printf "%-22s %5d %8.2g..%-8.2g %7.1f..%-7.1f %7.0f..%-7.0f\n", c, cnt[c], sa[c], sb[c],
        n_of(c) * sa[c] / rate / 3600, n_of(c) * sb[c] / rate / 3600, cnt[c] * n_of(c) * sa[c] / rate / 3600,
        cnt[c] * n_of(c) * sb[c] / rate / 3600 | srt
      close(srt)
      printf "total: %d runs, %.0f..%.0f core-hours (estimate: %s..%s steps at N = 20000, k_n = 2e5; %s particle-steps/s per core)\n", K, ta / 3600, tb / 3600, lo, hi, rate
      printf "longest run: %.1f..%.1f h with THREADS=%d per run (parallel efficiency %.1f assumed above 1 thread)\n", mxa / 3600 / f, mx / 3600 / f, th, eff
      for (i = 1; i <= 6; i++) { P = (i == 1 ? 16 : i == 2 ? 64 : i == 3 ? 128 : i == 4 ? 256 : i == 5 ? 512 : 1024)
        wa = ta / 3600 / (P * (th == 1 ? 1 : eff)); wb = tb / 3600 / (P * (th == 1 ? 1 : eff))
        if (wa < mxa / 3600 / f) wa = mxa / 3600 / f; if (wb < mx / 3600 / f) wb = mx / 3600 / f
        printf "on %4d cores: %.1f..%.1f h wall (core-hours / cores, at least the longest run)\n", P, wa, wb }
    }
    function n_of(c,   t) { t = c; sub(/^N=/, "", t); sub(/ .*/, "", t); return t + 0 }'
}

# ---------------------------------------------------------------------------------------------- status
status() {
  local man=$MAN idx id series figs st f
  [ -f "$man" ] || die "no manifest $man (make sweep PROFILE=$PROFILE first)"
  load_queue
  declare -A T=() D=() R=() F=() P=()
  local failed_lines="" nq=0 nh=0 ckpt=0
  while IFS=$'\t' read -r idx id _ seed _ series figs; do
    st=$(run_state "$id")
    [ -n "${QSTATE[$id]:-}" ] && nq=$((nq + 1))
    [ -n "${QHELD[$id]:-}" ] && nh=$((nh + 1))
    [ "$st" = pending ] && [ -f "$RUNS/$id/checkpoint.h5" ] && ckpt=$((ckpt + 1))
    for f in ${figs//,/ } ALL; do
      T[$f]=$(( ${T[$f]:-0} + 1 ))
      case $st in done) D[$f]=$(( ${D[$f]:-0} + 1 )) ;; running) R[$f]=$(( ${R[$f]:-0} + 1 )) ;;
                  failed|lost) F[$f]=$(( ${F[$f]:-0} + 1 )) ;; *) P[$f]=$(( ${P[$f]:-0} + 1 )) ;; esac
    done
    case $st in
      failed) failed_lines+="  $idx ${id:0:12} $series seed $seed: $(tail -n 1 "$RUNS/$id/log.failed" 2>/dev/null | cut -c1-100)"$'\n' ;;
      lost) failed_lines+="  $idx ${id:0:12} $series seed $seed: lost (task $(cut -f1 "$RUNS/$id/sweep.running") gone without a word)"$'\n' ;;
    esac
  done < <(rows "$man")
  printf '%-8s %6s %6s %8s %7s %8s\n' figure runs "done" running failed pending
  for f in $(printf '%s\n' "${!T[@]}" | grep -vx ALL | sort -V) ALL; do
    printf '%-8s %6d %6d %8d %7d %8d\n' "$([ "$f" = ALL ] && echo all || echo "$f")" "${T[$f]}" "${D[$f]:-0}" "${R[$f]:-0}" "${F[$f]:-0}" "${P[$f]:-0}"
  done
  echo "(a run shared by several figures counts in each; 'all' counts it once; $nq in the Slurm queue," \
       "$ckpt pending with a checkpoint to resume)"
  if [ $nh -gt 0 ]; then
    echo "$nh of the queued tasks are held (JobHeldUser/JobHeldAdmin): they run only after scontrol release, and" \
         "sweep-resubmit leaves them alone"
  fi
  if [ -n "$failed_lines" ]; then
    echo "failed runs (index sha series seed: last log line; make sweep-resubmit PROFILE=$PROFILE reruns them):"
    printf '%s' "$failed_lines"
  fi
}

case $cmd in
  manifest) make_manifest ;;
  submit) check_submit_env; man=$(make_manifest); k=$(rows "$man" | wc -l)
          [ "$k" -gt 0 ] || die "the plan of $PROFILE has no runs"
          submit "$man" "0-$((k - 1))" >/dev/null ;;
  resubmit) check_submit_env; man=$(make_manifest); spec=$(todo_indices "$man") || exit 2
            if [ -z "$spec" ]; then echo "sweep: $PROFILE: nothing to resubmit (all done, running or queued)" >&2
            else submit "$man" "$spec" >/dev/null; fi ;;
  todo) man=$(make_manifest); todo_indices "$man" || exit 2 ;;
  status) status ;;
  estimate) man=$(make_manifest); estimate "$man" ;;
  *) die "unknown command $cmd" ;;
esac
