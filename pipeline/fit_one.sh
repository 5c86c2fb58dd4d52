#!/bin/sh
# fit_one.sh KIND OUT.json 'OPTIONS' INPUTS -- one `fit` (rdf: INPUTS is a measure.json; stiffness,
# phi-initial: INPUTS is a file listing measure.json paths). A fit that fails (too few points, no convergence)
# writes {"error": ...} instead, so the figures are still drawn and the checks report the failure honestly.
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
# shellcheck disable=SC2086
if "$BIN/fit" "$kind" $files $opts -o "$out.tmp" >"$log" 2>&1; then
  if [ $missing -gt 0 ]; then
    jq --argjson m $missing '. + {points_missing: $m}' "$out.tmp" >"$out.tmp2" && mv -f "$out.tmp2" "$out.tmp"
    echo "[fit] $kind $opts: $missing points not measured yet (points_missing in $out)" >&2
  fi
  mv -f "$out.tmp" "$out"
  echo "[fit] $kind $opts -> $out: $(jq -c '.parameters' "$out")"
else
  rm -f "$out.tmp"
  jq -n --arg kind "$kind" --arg opts "$opts" --rawfile msg "$log" '{error: $msg, kind: $kind, options: $opts}' >"$out"
  echo "[fit] $kind $opts FAILED (recorded in $out): $(tail -n 1 "$log")" >&2
fi
