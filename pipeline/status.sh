#!/usr/bin/env bash
# status.sh PROFILE -- which runs of the profile's plan exist, with their wall time (make plan PROFILE=...).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd); cd "$ROOT"
RUNS=${RUNS:-runs}
PLAN=$RUNS/plan/${1:?usage: status.sh PROFILE}
done_n=0 total=0 wall=0
printf '%-18s %-8s %-5s %s\n' series x done "runs (sha prefix: wall s)"
while IFS=$'\t' read -r S x _ _ shas _; do
  line="" d=0 t=0
  for s in ${shas//,/ }; do
    t=$((t + 1))
    if [ -f "$RUNS/$s/out.h5" ]; then
      d=$((d + 1)); w=$(jq -r '.wall_seconds // 0 | round' "$RUNS/$s/run.json" 2>/dev/null || echo "?")
      line="$line ${s:0:8}:${w}"; [ "$w" != "?" ] && wall=$((wall + w))
    else line="$line ${s:0:8}:-"; fi
  done
  done_n=$((done_n + d)); total=$((total + t))
  printf '%-18s %-8s %d/%-3d%s\n' "$S" "$x" "$d" "$t" "$line"
done <"$PLAN/points.tsv"
echo "runs done: $done_n/$total (shared runs counted once per point), wall seconds of the done ones: $wall"
