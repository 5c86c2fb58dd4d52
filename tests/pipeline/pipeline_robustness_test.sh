#!/bin/bash
# pipeline_robustness_test.sh SOURCE_DIR -- the pipeline scripts against bad input and failures, with stand-in
# settle, h5tool, measure, fit and sbatch (no build products, no network, a few seconds). A copy of SOURCE_DIR's
# pipeline/ runs in a temp dir (plan.sh and sweep.sh read profiles and scenes relative to themselves).
#   D2  fit_one.sh: a fit killed by a signal or failing with exit 4 leaves no fit.json and fails; exit 2 or 3
#       (deterministic) leaves an {"error": ...} record and exit 0
#   D3  run_one.sh with out.h5 but no run.json / observables.dat remakes them (and removes stale *.tmp);
#       `make results` remakes a deleted run.json, and every post-file after h5tool is rebuilt
#   D4  a failing post-step (h5tool) keeps out.h5 under make's .DELETE_ON_ERROR, leaves no partial post-file
#   D14 THREADS=abc, NICE=99, CHECKPOINT_EVERY=abc are refused (exit 2, naming the variable) before a run dir
#       is touched, by run_one.sh and by stage2.mk
#   D10-D12 plan.sh: a bad value in a series no requested figure needs, an empty profile, FIGS=99, `seeds` with
#       no values, `; seeds=`, a sweep with no values, a duplicate series: exit 2 with file:line (or the accepted
#       figure ids); a refused profile writes no scene.toml
#   D13 sweep.sh submit: THREADS=abc refused before sbatch, a non-numeric job id is not appended to sweep.jobs
#   D17 bootstrap.sh without dpkg-query, or not root without sudo: one message naming the tool, apt-get not run
#   D18 make killed right after settle renamed its finished out.h5 into place keeps it (.PRECIOUS)
#   D19 sweep.sh status/todo with a held task (stand-in squeue): counted as queued and held, not resubmitted
#   D20 the option stamps: a new MEASURE_OPTS redoes the measurements, the same one does not; a make is refused
#       (exit 2, naming the option and both values as they are) while another make with other values runs over the
#       same cache, not with the same values, nor past ended makes' records and stray files; flock failing warns
set -uo pipefail
src=$(cd "${1:?usage: pipeline_robustness_test.sh SOURCE_DIR}" && pwd)
unset MAKEFLAGS MFLAGS MAKELEVEL THREADS NICE CHECKPOINT_EVERY LOCAL_RUNS SIGNAL_LEAD THROTTLE SLURM_TIME
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
root=$tmp/root
mkdir -p "$root" "$tmp/bin"
cp -r "$src/pipeline" "$root/"
rm -rf "$root/pipeline/profiles"/*.profile
B=$tmp/bin
export BIN=$B

# ---------------------------------------------------------------------------------------------- stand-ins
cat >"$B/settle" <<'SH'
#!/bin/bash
# stand-in settle: BASE --set K=V ... --print-scene | SCENE -o OUT --threads T [--checkpoint ...]
if [[ " $* " == *" --print-scene "* ]]; then
  shift; sets=()
  while [ $# -gt 0 ]; do [ "$1" = --set ] && { sets+=("$2"); shift; }; shift; done
  printf '%s\n' "${sets[@]}"
  echo "# sha256 $(printf '%s\n' "${sets[@]}" | sha256sum | cut -c1-64)"
  exit 0
fi
out= threads=
while [ $# -gt 0 ]; do case $1 in -o) out=$2; shift ;; --threads) threads=$2; shift ;; esac; shift; done
[[ $threads =~ ^[0-9]+$ ]] && [ "$threads" -ge 1 ] || { echo "settle: --threads: $threads not in [1, 1024]" >&2; exit 2; }
echo "settle: done" >&2
echo run >"$out.tmp.$$" && mv "$out.tmp.$$" "$out"
[ -n "${SETTLE_SLOW:-}" ] && sleep "$SETTLE_SLOW"   # D18: the instant between the rename and the exit
exit 0
SH
cat >"$B/h5tool" <<SH
#!/bin/sh
# stand-in h5tool: info | observables RUN.h5 (fails when $tmp/h5fail exists)
[ -e "$tmp/h5fail" ] && { echo "h5tool: stand-in failure" >&2; exit 4; }
case \$1 in
  info) echo "{\"scene_sha256\": \"\$(basename "\$(dirname "\$2")")\", \"stop_reason\": \"ke_stop\", \"steps\": 1, \"frames\": 1}" ;;
  observables) echo "# step time kinetic_energy contacts max_overlap"; echo "0 0 0 0 0" ;;
esac
SH
cat >"$B/measure" <<'SH'
#!/bin/sh
while [ $# -gt 0 ]; do [ "$1" = -o ] && out=$2; shift; done
echo '{"z": 6, "z_err": 0.1, "phi": 0.6, "phi_err": 0.01, "n_bulk": 10}' >"$out"
SH
cat >"$B/fit" <<'SH'
#!/bin/sh
# stand-in fit: FIT_MODE = ok | exit2 | exit3 | exit4 | kill9 | term
while [ $# -gt 0 ]; do [ "$1" = -o ] && out=$2; shift; done
case ${FIT_MODE:-ok} in
  ok) echo '{"parameters": {"alpha": 0.5}}' >"$out" ;;
  exit2) echo "fit: too few points: 1" >&2; exit 2 ;;
  exit3) echo "fit: no convergence" >&2; exit 3 ;;
  exit4) echo "fit: cannot write" >&2; exit 4 ;;
  kill9) echo '{"partial' >"$out"; kill -9 $$ ;;
  term) kill -TERM $$ ;;
esac
SH
cat >"$B/sbatch" <<SH
#!/bin/sh
# stand-in sbatch --parsable: prints \$SBATCH_SAYS (default 4242), records that it was called
echo called >>"$tmp/sbatch.calls"
echo "\${SBATCH_SAYS:-4242}"
SH
chmod +x "$B"/*

fail=0
ok() { echo "ok   $1"; }
bad() { echo "FAIL $1"; fail=1; }
check() {  # check NAME CONDITION...
  local name=$1; shift
  if "$@"; then ok "$name"; else bad "$name"; fi
}
has() { grep -q -- "$2" "$1"; }
hasnt() { ! grep -q -- "$2" "$1"; }

# ---------------------------------------------------------------------------------------------- D2 fit_one.sh
mkdir -p "$tmp/fit"
echo "$tmp/fit/m.json" >"$tmp/fit/inputs"; echo '{}' >"$tmp/fit/m.json"
fitcase() {  # fitcase MODE -> rc; output in $tmp/fit/fit.json, stderr in $tmp/fit/err
  rm -f "$tmp/fit/fit.json"
  FIT_MODE=$1 sh "$root/pipeline/fit_one.sh" stiffness "$tmp/fit/fit.json" '' "$tmp/fit/inputs" >/dev/null 2>"$tmp/fit/err"
}
for m in kill9 term exit4; do
  fitcase $m; rc=$?
  check "D2 fit $m: exit non-zero ($rc)" [ $rc -ne 0 ]
  check "D2 fit $m: no fit.json" [ ! -e "$tmp/fit/fit.json" ]
  check "D2 fit $m: no fit.json.tmp" [ ! -e "$tmp/fit/fit.json.tmp" ]
  check "D2 fit $m: one line naming the fit" has "$tmp/fit/err" "fit.json"
done
for m in exit2 exit3; do
  fitcase $m; rc=$?
  check "D2 fit $m: exit 0 ($rc)" [ $rc -eq 0 ]
  check "D2 fit $m: error record in fit.json" test "$(jq -r '.error | length > 0' "$tmp/fit/fit.json" 2>/dev/null)" = true
done
fitcase ok
check "D2 fit ok: fit.json with parameters" test "$(jq -r '.parameters.alpha' "$tmp/fit/fit.json" 2>/dev/null)" = 0.5

# ---------------------------------------------------------------------------------------------- D3 / D4 / D14 run_one.sh
R=$tmp/runs
run=$R/0123456789abcdef
mkdir -p "$run"; : >"$run/scene.toml"
one() { THREADS=1 NICE=0 sh "$root/pipeline/run_one.sh" "$@" >"$tmp/one.out" 2>&1; }
one "$run"
check "run_one: a run makes out.h5, run.json, observables.dat" test -f "$run/out.h5" -a -s "$run/run.json" -a -s "$run/observables.dat"
rm -f "$run/run.json" "$run/observables.dat"; : >"$run/run.json.tmp"
one "$run"; rc=$?
check "D3 out.h5 without run.json: exit 0 ($rc)" [ $rc -eq 0 ]
check "D3 run.json remade" test -s "$run/run.json"
check "D3 observables.dat remade" test -s "$run/observables.dat"
check "D3 stale run.json.tmp removed" test -z "$(find "$run" -name '*.tmp*')"
touch "$tmp/h5fail"; rm -f "$run/out.h5" "$run/run.json" "$run/observables.dat"
one "$run"; rc=$?
check "D4 post-step fails after settle: out.h5 kept" test -f "$run/out.h5"
check "D4 post-step fails after settle: exit 0 (make keeps out.h5) ($rc)" [ $rc -eq 0 ]
check "D4 no partial post-file" test ! -e "$run/run.json" -a ! -e "$run/observables.dat" -a -z "$(find "$run" -name '*.tmp*')"
check "D4 one line says so" has "$tmp/one.out" "post-step failed"
one --post "$run"; rc=$?
check "D4 run_one.sh --post fails while h5tool does ($rc)" [ $rc -ne 0 ]
rm -f "$tmp/h5fail"

run2=$R/fedcba9876543210
mkdir -p "$run2"; : >"$run2/scene.toml"
for e in THREADS=abc THREADS=0 THREADS=-3 NICE=abc NICE=99 CHECKPOINT_EVERY=abc; do
  env THREADS=1 NICE=0 "$e" sh "$root/pipeline/run_one.sh" "$run2" >"$tmp/one.out" 2>&1; rc=$?
  check "D14 $e: exit 2 ($rc)" [ $rc -eq 2 ]
  check "D14 $e: message names ${e%%=*} and the accepted range" has "$tmp/one.out" "${e%%=*}=${e#*=}: accepted"
  check "D14 $e: run dir untouched" test "$(ls "$run2")" = scene.toml
done

# ---------------------------------------------------------------------------------------------- D10-D12 plan.sh
P=$root/pipeline/profiles
prof() { printf '%s\n' "$@" >"$P/t.profile"; }
plan() { (cd "$root" && RUNS=$tmp/prun bash pipeline/plan.sh t "$@") >"$tmp/plan.out" 2>&1; }
scenes() { find "$tmp/prun" -name scene.toml 2>/dev/null | wc -l; }
plancase() {  # plancase NAME WANT-IN-MESSAGE [FIGS...] (profile already written): exit 2, message, no scene.toml
  local name=$1 want=$2; shift 2
  rm -rf "$tmp/prun"
  plan "$@"; local rc=$?
  check "$name: exit 2 ($rc)" [ $rc -eq 2 ]
  check "$name: message has '$want'" has "$tmp/plan.out" "$want"
  check "$name: no scene.toml written" [ "$(scenes)" -eq 0 ]
}
prof "set packing.n=50" "sweep a 2 contact.mu 0 0.5" "sweep b 7a contact.kn+run.max_overlap 2e4+0.1 6e4"
plancase "D10 bad value in a series FIGS=2 does not need" "t.profile:3:" 2
prof "# nothing"
plancase "D11 profile with no sweep" "plans no run"
prof "set packing.n=50" "sweep a 2 contact.mu 0 0.5"
plancase "D11 FIGS=99" "unknown figure id(s): 99; accepted: 2, 3, 4, 5, 6, 7a, 7b, 8, 9, anchor, evr" 99
plancase "D11 FIGS naming no series of the profile" "no run" 7a
prof "set packing.n=50" "seeds" "sweep a 2 contact.mu 0 0.5"
plancase "D12 seeds with no values" "t.profile:2:"
prof "set packing.n=50" "sweep a 2 contact.mu 0 0.5" "sweep b 2 contact.mu 0 0.5 ; seeds="
plancase "D12 '; seeds=' empty" "t.profile:3:"
prof "set packing.n=50" "sweep a 2 contact.mu 0 0.5" "sweep b 2 contact.mu ; contact.restitution=0.5"
plancase "D12 sweep with no values" "t.profile:3:"
prof "set packing.n=50" "sweep a 2 contact.mu 0 0.5" "sweep a 3 contact.mu 1"
plancase "D12 duplicate series name" "t.profile:3:"
prof "set packing.n=50" "sweep a 2 contact.mu 0 0.5 ; contact.restitution"
plancase "D12 KEY without =VALUE after ;" "t.profile:2:"
prof "set packing.n=50" "seeds 1 2" "sweep a 2 contact.mu 0 0.5" "sweep b 7a contact.kn 2e4 2e5 ; seeds=3"
rm -rf "$tmp/prun"; plan; rc=$?
check "plan: a good profile plans (exit $rc)" [ $rc -eq 0 ]
check "plan: 6 scenes" [ "$(scenes)" -eq 6 ]
rm -rf "$tmp/prun"; plan fig2; rc=$?
check "plan: FIGS=fig2 plans the series of figure 2 (exit $rc, $(scenes) scenes)" test $rc -eq 0 -a "$(scenes)" -eq 4

# ---------------------------------------------------------------------------------------------- D3/D4/D14 through make
prof "set packing.n=50" "sweep a 2 contact.mu 0 0.5"
R=$tmp/mruns
mk() { (cd "$root" && make --no-print-directory -f pipeline/stage2.mk PROFILE=t BIN="$B" RUNS="$R" "$@") >"$tmp/make.out" 2>&1; }
(cd "$root" && RUNS=$R bash pipeline/plan.sh t) >/dev/null 2>&1
mk NICE=99 results; rc=$?
check "D14 make NICE=99: refused ($rc)" [ $rc -ne 0 ]
check "D14 make NICE=99: names NICE" has "$tmp/make.out" "NICE=99: accepted"
check "D14 make NICE=99: no run started (no log, log.failed)" test -z "$(find "$R" -name 'log*')"
find "$R" \( -name out.h5 -o -name run.json -o -name observables.dat -o -name 'log*' -o -name measure.json \) -delete
touch "$tmp/h5fail"
mk results; rc=$?
check "D4 make with a failing post-step: fails ($rc)" [ $rc -ne 0 ]
check "D4 make with a failing post-step: both out.h5 kept" [ "$(find "$R" -name out.h5 | wc -l)" -eq 2 ]
check "D4 make: no post-file, no *.tmp*" test -z "$(find "$R" -name run.json -o -name observables.dat -o -name '*.tmp*')"
rm -f "$tmp/h5fail"
mk results; rc=$?
check "D3 make after the failure: exit 0 ($rc)" [ $rc -eq 0 ]
check "D3 make after the failure: post-files remade" [ "$(find "$R" -name run.json | wc -l)" -eq 2 ]
check "D3 make after the failure: no settle rerun" hasnt "$tmp/make.out" "threads"
rm -f "$(find "$R" -name run.json | head -n 1)"
mk results; rc=$?
check "D3 make remakes a deleted run.json ($rc)" [ "$(find "$R" -name run.json | wc -l)" -eq 2 ]
sleep 0.05; touch "$B/h5tool"   # a rebuilt h5tool
mk results; rc=$?
check "D3 make after a rebuilt h5tool: every post-file remade ($rc)" \
  [ "$(find "$R" \( -name run.json -o -name observables.dat \) -newer "$B/h5tool" | wc -l)" -eq 4 ]
check "D3 make after a rebuilt h5tool: no settle rerun" hasnt "$tmp/make.out" "threads"

# D18: make killed (SIGTERM, as by a scheduler or `kill`) after settle has renamed a finished out.h5 into place but
# before the rule ends: make must not delete it (it is whole: settle writes it under a temporary name).
find "$R" \( -name out.h5 -o -name run.json -o -name observables.dat -o -name 'log*' \) -delete
(cd "$root" && SETTLE_SLOW=3 exec make --no-print-directory -f pipeline/stage2.mk PROFILE=t BIN="$B" RUNS="$R" -j1 \
  results) >"$tmp/make.out" 2>&1 &
mpid=$!
for _ in $(seq 100); do [ -n "$(find "$R" -name out.h5)" ] && break; sleep 0.1; done
kill -TERM $mpid
wait $mpid; rc=$?
check "D18 make killed after settle's rename: make failed ($rc)" [ $rc -ne 0 ]
check "D18 make killed after settle's rename: the finished out.h5 kept" [ "$(find "$R" -name out.h5 | wc -l)" -eq 1 ]
check "D18 make killed after settle's rename: make did not delete it" hasnt "$tmp/make.out" "Deleting file"
mk results; rc=$?
check "D18 make after the kill: exit 0, both runs there ($rc)" [ $rc -eq 0 -a "$(find "$R" -name out.h5 | wc -l)" -eq 2 ]

# D20: the option stamps (stage2.mk, options_guard.sh). A new value rewrites its stamp and redoes what depends on it;
# the same value leaves it alone; a make is refused while another make over the same cache runs with another value,
# and not while one runs with the same values or once that make has ended.
st=$R/.options/measure_opts
mk MEASURE_OPTS=--a results; rc=$?
check "D20 MEASURE_OPTS=--a: exit 0, the stamp holds it ($rc)" test $rc -eq 0 -a "$(cat "$st" 2>/dev/null)" = --a
cp -p "$st" "$tmp/stamp.before"; sleep 0.05
mk MEASURE_OPTS=--a results; rc=$?
check "D20 the same value again: stamp not rewritten ($rc)" test $rc -eq 0 -a ! "$st" -nt "$tmp/stamp.before"
m1=$(find "$R" -name measure.json | head -n 1)
sleep 0.05; touch "$tmp/before.b"; sleep 0.05
mk MEASURE_OPTS=--b results; rc=$?
check "D20 a new value: stamp rewritten, the measurements redone ($rc)" \
  test $rc -eq 0 -a "$(cat "$st")" = --b -a -n "$m1" -a "$m1" -nt "$tmp/before.b"
find "$R" \( -name out.h5 -o -name run.json -o -name observables.dat -o -name 'log*' \) -delete
(cd "$root" && SETTLE_SLOW=3 exec make --no-print-directory -f pipeline/stage2.mk PROFILE=t BIN="$B" RUNS="$R" -j1 \
  MEASURE_OPTS=--a results) >"$tmp/make1.out" 2>&1 &
mpid=$!
for _ in $(seq 100); do [ -n "$(find "$R" -name out.h5)" ] && break; sleep 0.1; done
check "D20 (the first make is still running)" kill -0 $mpid
mk MEASURE_OPTS=--b results; rc=$?
check "D20 another value while a make runs: refused ($rc)" [ $rc -eq 2 ]
check "D20 the refusal names the option, both values and the other make" \
  has "$tmp/make.out" "MEASURE_OPTS='--b': another make (pid [0-9]*) is using the cache .* with MEASURE_OPTS='--a'"
check "D20 the refusal leaves the stamp as the running make wrote it" test "$(cat "$st")" = --a
check "D20 the refusal started nothing" hasnt "$tmp/make.out" "threads"
mk MEASURE_OPTS=--a RDF_WINDOW="1e-4 1e-2" results; rc=$?
check "D20 another RDF_WINDOW while a make runs: refused ($rc)" [ $rc -eq 2 ]
check "D20 that refusal names RDF_WINDOW and its value" has "$tmp/make.out" "RDF_WINDOW='1e-4 1e-2'"
check "D20 (the first make is still running)" kill -0 $mpid
mk MEASURE_OPTS=--a results; rc=$?
check "D20 the same values while a make runs: not refused ($rc)" [ $rc -eq 0 ]
wait $mpid; rc=$?
check "D20 the first make ends well ($rc)" [ $rc -eq 0 ]
printf 'start\t0\nMEASURE_OPTS\t--c\n' >"$R/.options/users/$$"   # a live pid with another start time: a reused pid
: >"$R/.options/users/12345.tmp"   # an interrupted guard's temporary file
printf 'start\t\nMEASURE_OPTS\t--c\n' >"$R/.options/users/999999999"  # no such process, no start time
mk MEASURE_OPTS=--b results; rc=$?
check "D20 once the other make has ended (and past a reused pid, a stray file, a record without start): runs ($rc)" \
  test $rc -eq 0 -a "$(cat "$st")" = --b
check "D20 the records of ended makes and stray files are dropped" test ! -e "$R/.options/users/$$" -a \
  ! -e "$R/.options/users/$mpid" -a ! -e "$R/.options/users/12345.tmp" -a ! -e "$R/.options/users/999999999"
# A refusal quotes the values as they are (backslashes included), and flock failing leaves the guard working, unlocked.
printf 'start\t%s\nRDF_WINDOW\t\nRDF_WIDE_WINDOW\t1e-3 1e-1\nMEASURE_OPTS\t%s\nSERIES_OPTS\t\n' \
  "$(sed 's/^.*) //' /proc/$$/stat | cut -d' ' -f20)" '--x\c --y' >"$R/.options/users/$$"  # this shell as a make
mk MEASURE_OPTS=--b results; rc=$?
check "D20 another value than a live record's: refused ($rc)" [ $rc -eq 2 ]
check "D20 the refusal quotes a value with a backslash as it is" grep -qF -- "MEASURE_OPTS='--x\\c --y'" "$tmp/make.out"
rm -f "$R/.options/users/$$"
mkdir -p "$tmp/noflock"; printf '#!/bin/sh\nexit 1\n' >"$tmp/noflock/flock"; chmod +x "$tmp/noflock/flock"
PATH=$tmp/noflock:$PATH mk MEASURE_OPTS=--b results; rc=$?
check "D20 flock failing: the make runs ($rc)" [ $rc -eq 0 ]
check "D20 flock failing: the make says the guard runs unlocked" has "$tmp/make.out" "option guard runs unlocked"

# ---------------------------------------------------------------------------------------------- D13 sweep.sh submit
sub() { (cd "$root" && env RUNS="$R" SBATCH="$B/sbatch" "$@" bash pipeline/slurm/sweep.sh submit t) >"$tmp/sub.out" 2>&1; }
rm -f "$tmp/sbatch.calls" "$R/plan/t/sweep.jobs"
for e in THREADS=abc NICE=99 CHECKPOINT_EVERY=abc SIGNAL_LEAD=x THROTTLE=0 SLURM_TIME=12h; do
  sub "$e"; rc=$?
  check "D13 $e: exit 2 ($rc)" [ $rc -eq 2 ]
  check "D13 $e: message names ${e%%=*}" has "$tmp/sub.out" "${e%%=*}=${e#*=}: accepted"
done
check "D13 bad variables: sbatch never called, sweep.jobs not written" test ! -e "$tmp/sbatch.calls" -a ! -e "$R/plan/t/sweep.jobs"
sub SBATCH_SAYS="Submitted batch job 17"; rc=$?
check "D13 non-numeric job id: exit non-zero ($rc)" [ $rc -ne 0 ]
check "D13 non-numeric job id: not appended to sweep.jobs" test ! -s "$R/plan/t/sweep.jobs"
sub SBATCH_SAYS="4242;cluster1"; rc=$?
check "D13 job id 4242;cluster1 recorded as 4242 ($rc)" test "$(cut -f1 "$R/plan/t/sweep.jobs" 2>/dev/null)" = 4242

# D19: a held task (squeue reason JobHeldAdmin) is queued, not lost: status counts it apart, todo leaves it alone.
# A stand-in squeue lists task 0 of job 4242 held and task 1 pending on priority.
h=$(basename "$(cut -f2 "$R/plan/t/sweep.jobs")" .tsv)
mkdir -p "$tmp/sq"
printf '#!/bin/sh\nprintf "silbert-t-%s|0|PD|4242_0|JobHeldAdmin\\nsilbert-t-%s|1|PD|4242_1|Priority\\n"\n' "$h" "$h" >"$tmp/sq/squeue"
chmod +x "$tmp/sq/squeue"
find "$R" -name out.h5 -delete
(cd "$root" && PATH=$tmp/sq:$PATH RUNS=$R bash pipeline/slurm/sweep.sh status t) >"$tmp/st.out" 2>&1; rc=$?
check "D19 status with a held task: exit 0 ($rc)" [ $rc -eq 0 ]
check "D19 status: both tasks in the queue" has "$tmp/st.out" "2 in the Slurm queue"
check "D19 status: one of them held" has "$tmp/st.out" "1 of the queued tasks are held"
(cd "$root" && PATH=$tmp/sq:$PATH RUNS=$R bash pipeline/slurm/sweep.sh todo t) >"$tmp/todo.out" 2>&1; rc=$?
check "D19 todo: the queued tasks are not to do ($rc)" test $rc -eq 0 -a -z "$(tr -d "[:space:]" <"$tmp/todo.out")"

# ---------------------------------------------------------------------------------------------- D17 bootstrap.sh
mkdir -p "$tmp/bs1" "$tmp/bs2"
for t in sh cat grep env; do ln -s "$(command -v $t)" "$tmp/bs1/$t"; ln -s "$(command -v $t)" "$tmp/bs2/$t"; done
printf '#!/bin/sh\necho called >>%s/apt.calls\n' "$tmp" >"$tmp/bs1/apt-get"; cp "$tmp/bs1/apt-get" "$tmp/bs2/apt-get"
printf '#!/bin/sh\necho 0\n' >"$tmp/bs1/id"                      # root, but no dpkg-query
printf '#!/bin/sh\necho 1000\n' >"$tmp/bs2/id"                   # not root, no sudo
printf '#!/bin/sh\nexit 1\n' >"$tmp/bs2/dpkg-query"              # every package missing
chmod +x "$tmp"/bs1/* "$tmp"/bs2/*
for c in "bs1 dpkg-query" "bs2 sudo"; do
  d=${c% *} tool=${c#* }
  PATH=$tmp/$d /bin/sh "$root/pipeline/bootstrap.sh" >"$tmp/bs.out" 2>&1; rc=$?
  check "D17 no $tool: exit non-zero ($rc)" [ $rc -ne 0 ]
  check "D17 no $tool: one line naming it and the packages" test "$(wc -l <"$tmp/bs.out")" -eq 1 -a -n "$(grep -- "$tool" "$tmp/bs.out" | grep 'by hand' | grep libhdf5-dev)"
  check "D17 no $tool: no raw 'not found'" hasnt "$tmp/bs.out" "not found"
done
check "D17 apt-get never run" test ! -e "$tmp/apt.calls"

exit $fail
