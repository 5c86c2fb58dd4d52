#!/bin/sh
# fit_one.sh KIND OUT.json 'OPTIONS' INPUTS -- one `fit` (rdf: INPUTS is a measure.json; stiffness,
# phi-initial: INPUTS is a file listing measure.json paths). A fit that fails deterministically -- fit's exit 2
# (bad input: too few points, a missing measurement) or 3 (the fit failed: no convergence, singular) -- writes
# {"error": ...} instead (exit 0), so the figures are still drawn and the checks report the failure honestly;
# that record is cached like a result and redone when an input or `fit` changes. Any other failure (killed by
# a signal, exit 4 = the output could not be written, an internal error) is transient: no OUT.json is left,
# one line names the fit, and the exit status is non-zero, so the next make tries again.
# Every OUT.json (result or error record) is written as OUT.json.tmp.<pid> and renamed.
set -eu
kind=$1 out=$2 opts=$3 inputs=$4
BIN=${BIN:-build/bin}
case $kind in
  rdf) files=$inputs; [ -n "$opts" ] && opts="--window $opts" ;;
  *) files=$(cat "$inputs") ;;
esac
# LOCAL_RUNS=no (make figures over a sweep's completed runs): fit the points measured so far
missing=0
if [ "${LOCAL_RUNS:-yes}" = no ] && [ "$kind" != rdf ]; then
  kept=""
  for f in $files; do if [ -f "$f" ]; then kept="$kept $f"; else missing=$((missing + 1)); fi; done
  files=$kept
fi
log=${out%.json}.log
tmp=$out.tmp.$$
trap 'rm -f "$tmp" "$tmp.2"' EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
rc=0
# shellcheck disable=SC2086
"$BIN/fit" "$kind" $files $opts -o "$tmp" >"$log" 2>&1 || rc=$?
if [ $rc -eq 0 ]; then
  if [ $missing -gt 0 ]; then
    if ! { jq --argjson m $missing '. + {points_missing: $m}' "$tmp" >"$tmp.2" && mv -f "$tmp.2" "$tmp"; }; then
      echo "[fit] $kind $opts -> $out: FAILED to record points_missing (jq); nothing written" >&2; exit 1
    fi
    echo "[fit] $kind $opts: $missing points not measured yet (points_missing in $out)" >&2
  fi
  mv -f "$tmp" "$out"
  echo "[fit] $kind $opts -> $out: $(jq -c '.parameters' "$out" 2>/dev/null || echo '(jq failed)')"
elif [ $rc -eq 2 ] || [ $rc -eq 3 ]; then
  rm -f "$tmp"
  if jq -n --arg kind "$kind" --arg opts "$opts" --rawfile msg "$log" \
      '{error: $msg, kind: $kind, options: $opts}' >"$tmp.2" && mv -f "$tmp.2" "$tmp"; then
    mv -f "$tmp" "$out"
    echo "[fit] $kind $opts FAILED (exit $rc, recorded in $out): $(tail -n 1 "$log")" >&2
  else
    echo "[fit] $kind $opts -> $out: FAILED (exit $rc) and the error record could not be written (jq); nothing written" >&2
    exit 1
  fi
else
  if [ $rc -gt 128 ]; then why="killed by signal $((rc - 128))"; else why="exit $rc"; fi
  echo "[fit] $kind $opts -> $out: fit $why, not recorded (transient; the next make retries): $(tail -n 1 "$log" 2>/dev/null)" >&2
  exit 1
fi
