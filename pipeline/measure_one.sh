#!/bin/sh
# measure_one.sh runs/points/<key> -- pools the runs listed in <key>/inputs (one per seed) with `measure`.
set -eu
dir=$1
BIN=${BIN:-build/bin}
if [ "${LOCAL_RUNS:-yes}" = no ]; then  # make figures over a sweep's completed runs: measure complete points only
  missing=0 total=0
  for f in $(cat "$dir/inputs"); do total=$((total + 1)); [ -f "$f" ] || missing=$((missing + 1)); done
  if [ $missing -gt 0 ]; then
    echo "[measure] $dir: not measured, $missing of $total runs missing" >&2; rm -f "$dir/measure.json"; exit 0
  fi
fi
# shellcheck disable=SC2046
if ! "$BIN/measure" $(cat "$dir/inputs") -o "$dir/measure.json.tmp" ${MEASURE_OPTS:-} >"$dir/measure.log" 2>&1; then
  echo "[measure] $dir FAILED:" >&2; tail -n 5 "$dir/measure.log" >&2; rm -f "$dir/measure.json.tmp"; exit 1
fi
mv -f "$dir/measure.json.tmp" "$dir/measure.json"
echo "[measure] $dir: z = $(jq -r '"\(.z) ± \(.z_err), phi = \(.phi) ± \(.phi_err), n_bulk = \(.n_bulk)"' "$dir/measure.json")"
