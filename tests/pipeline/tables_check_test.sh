#!/bin/bash
# pipeline/tables.sh and pipeline/check.sh on a plan whose runs are not made yet (no build products, no runs):
# the tables and captions are still written (a missing last run once ended tables.sh with a failure under
# pipefail, leaving the tables half rewritten); an unknown profile is refused without creating its tables; check.sh
# refuses a profile without tolerances, a TOLERANCES value naming none, an empty --only, and takes an --only id
# with quotes as data, never as part of its jq program.
# Usage: tables_check_test.sh SOURCE_DIR
set -euo pipefail
src=$1
tmp=$(mktemp -d)
profile=tt_check_$$
out=$src/figures/out/$profile
trap 'rm -rf "$tmp" "$out"' EXIT
export RUNS=$tmp/runs
mkdir -p "$RUNS/plan/$profile"
printf 'mu_e0.88\t0\tk1\t2,3\tsha1,sha2\tpacking.n=50\n' >"$RUNS/plan/$profile/points.tsv"
: >"$RUNS/plan/$profile/fits.tsv"
for s in sha1 sha2; do  # planned, not run: a scene and nothing else
  mkdir -p "$RUNS/$s"
  printf '[packing]\nn = 50\ncell = [4.0, 4.0]\nseed = 1\n' >"$RUNS/$s/scene.toml"
done
fail=0
expect() {  # expect RC "fragment of stderr" command...
  local want=$1 say=$2 rc=0
  shift 2
  "$@" >"$tmp/stdout" 2>"$tmp/stderr" || rc=$?
  if [ "$rc" != "$want" ] || ! grep -qF -- "$say" "$tmp/stderr" "$tmp/stdout"; then
    echo "FAIL: $* -> rc $rc (want $want), output:"; cat "$tmp/stderr" "$tmp/stdout"; fail=1
  else
    echo "ok   $*"
  fi
}
expect 0 "tables: $profile" bash "$src/pipeline/tables.sh" "$profile"
for f in runs.dat mu_e0.88.dat; do
  [ -f "$out/data/$f" ] || { echo "FAIL: $out/data/$f not written"; fail=1; }
done
grep -q "Made by: settle ?" "$out/fig2.caption.txt" || { echo "FAIL: caption of unmade runs"; cat "$out/fig2.caption.txt"; fail=1; }
ls -d "$src/figures/out/$profile"/*.tmp.* >/dev/null 2>&1 && { echo "FAIL: temporary directory left"; fail=1; }
expect 2 "no plan for profile nosuch_$$" bash "$src/pipeline/tables.sh" "nosuch_$$"
[ -e "$src/figures/out/nosuch_$$" ] && { echo "FAIL: tables of an unknown profile created"; rm -rf "$src/figures/out/nosuch_$$"; fail=1; }
expect 2 "no tolerances for profile $profile" bash "$src/pipeline/check.sh" "$profile"
expect 2 "TOLERANCES=bogus" env TOLERANCES=bogus bash "$src/pipeline/check.sh" "$profile"
expect 2 "--only needs a target id" env TOLERANCES=reduced bash "$src/pipeline/check.sh" "$profile" --only ''
expect 2 'no target x" or .id == "z_mu0_e0.88' env TOLERANCES=reduced bash "$src/pipeline/check.sh" "$profile" \
  --only 'x" or .id == "z_mu0_e0.88'
expect 1 "MISSING" env TOLERANCES=reduced bash "$src/pipeline/check.sh" "$profile" --only z_mu0_e0.88
exit $fail
