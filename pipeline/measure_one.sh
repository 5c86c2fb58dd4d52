#!/bin/sh
# shellcheck disable=SC3013 # (-nt: dash and bash have it)
# measure_one.sh runs/points/<key> -- pools the runs listed in <key>/inputs (one per seed) with `measure`, then
#   makes the settling series of each of its runs (below).
# measure_one.sh --series runs/<sha> -- `measure --series` of one run: runs/<sha>/series.json (bulk z and phi of
#   every stored frame, for the convergence figure) when its out.h5 holds more than 2 frames and series.json is
#   missing or older than out.h5, than the `measure` binary or than the SERIES_OPTS stamp (stage2.mk); otherwise
#   nothing. A failure is reported and leaves no series.json, but does not fail the caller (the convergence figure
#   is then drawn without z_bulk, phi_bulk for that run). Temporary files carry the pid: a run shared by two points
#   may be measured by two jobs of `make -j` at once.
set -eu
BIN=${BIN:-build/bin}
if [ "$1" = --series ]; then
  run=$2
  [ -f "$run/out.h5" ] || exit 0
  stale=no
  for dep in "$run/out.h5" "$BIN/measure" ${SERIES_OPTS_STAMP:-}; do
    if [ -e "$dep" ] && [ "$dep" -nt "$run/series.json" ]; then stale=yes; fi
  done
  if [ -s "$run/series.json" ] && [ $stale = no ]; then exit 0; fi
  if [ -s "$run/run.json" ] && [ ! "$run/out.h5" -nt "$run/run.json" ]; then
    frames=$(jq -r '.frames // 0' "$run/run.json")
  else
    frames=$("$BIN/h5tool" info "$run/out.h5" | jq -r '.frames // 0') || frames=0
  fi
  case $frames in '' | *[!0-9]*) frames=0 ;; esac
  if [ "$frames" -le 2 ]; then rm -f "$run/series.json"; exit 0; fi
  tmp=$run/series.json.tmp.$$ log=$run/series.log.tmp.$$
  # shellcheck disable=SC2086
  if "$BIN/measure" --series "$run/out.h5" -o "$tmp" ${SERIES_OPTS:-} >"$log" 2>&1; then
    mv -f "$tmp" "$run/series.json"
    mv -f "$log" "$run/series.log"
    echo "[series] $run: $(jq -r '"\(.n_measurable) of \(.n_frames) frames measured"' "$run/series.json")"
  else
    echo "[series] $run FAILED (convergence drawn without z, phi):" >&2; tail -n 2 "$log" >&2
    mv -f "$log" "$run/series.log"
    rm -f "$tmp" "$run/series.json"
  fi
  exit 0
fi
dir=$1
if [ "${LOCAL_RUNS:-yes}" = no ]; then  # make figures over a sweep's completed runs: measure complete points only
  missing=0 total=0
  for f in $(cat "$dir/inputs"); do total=$((total + 1)); [ -f "$f" ] || missing=$((missing + 1)); done
  if [ $missing -gt 0 ]; then
    echo "[measure] $dir: not measured, $missing of $total runs missing" >&2; rm -f "$dir/measure.json"; exit 0
  fi
fi
tmp=$dir/measure.json.tmp.$$
# shellcheck disable=SC2046,SC2086
if ! "$BIN/measure" $(cat "$dir/inputs") -o "$tmp" ${MEASURE_OPTS:-} >"$dir/measure.log" 2>&1; then
  echo "[measure] $dir FAILED:" >&2; tail -n 5 "$dir/measure.log" >&2; rm -f "$tmp"; exit 1
fi
mv -f "$tmp" "$dir/measure.json"
echo "[measure] $dir: z = $(jq -r '"\(.z) ± \(.z_err), phi = \(.phi) ± \(.phi_err), n_bulk = \(.n_bulk)"' "$dir/measure.json")"
# every run of the point gets its settling series (the convergence figure draws the first run of each point)
for f in $(cat "$dir/inputs"); do "$0" --series "$(dirname "$f")"; done
