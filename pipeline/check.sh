#!/usr/bin/env bash
# check.sh PROFILE [--only ID] [--anchor] [--report] [--strict]
#
# Compares the profile's measurements and fits (from the run cache, as planned in runs/plan/PROFILE/) with
# paper_targets/targets.json and prints, per target, "measured ± err | published | tolerance | verdict".
#   --only ID   check one target; exit 0 on PASS or INFO, 1 on FAIL or MISSING (one ctest test per target)
#   --anchor    only the targets marked "anchor" (the fast subset of `make test`)
#   --report    also write paper_targets/REPORT.md (profile reduced) or paper_targets/REPORT.PROFILE.md
#   --strict    exit 1 if any checked target is FAIL or MISSING
# Nothing here runs a simulation; run `make results PROFILE=...` (or the ctest fixture) first.
set -euo pipefail
PROFILE=${1:?usage: check.sh PROFILE [--only ID] [--anchor] [--report] [--strict]}
shift
ONLY="" REPORT=0 STRICT=0 ANCHOR=0
while [ $# -gt 0 ]; do
  case $1 in
    --only)
      [ $# -ge 2 ] && [ -n "$2" ] || { echo "check.sh: --only needs a target id (see paper_targets/targets.json)" >&2; exit 2; }
      ONLY=$2; shift 2 ;;
    --report) REPORT=1; shift ;;
    --strict) STRICT=1; shift ;;
    --anchor) ANCHOR=1; shift ;;
    *) echo "check.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
RUNS=${RUNS:-runs}
BIN=${BIN:-build/bin}
PLAN=$RUNS/plan/$PROFILE
TARGETS=paper_targets/targets.json
. "$ROOT/pipeline/provenance.sh"
# This process's temporary files go with it, whatever ends it.
trap 'rm -f "$PLAN"/*.tmp.$$ paper_targets/REPORT*.md.tmp.$$' EXIT
[ -f "$PLAN/points.tsv" ] || { echo "check.sh: no plan for profile $PROFILE ($PLAN/points.tsv); run make results PROFILE=$PROFILE" >&2; exit 2; }
# targets are graded against the profile's own tolerances; TOLERANCES=NAME grades an evidence profile (e.g.
# height) against another profile's (e.g. reduced)
TOLP=${TOLERANCES:-$PROFILE}
# Grading against a profile that has no tolerances would pass every target vacuously (INFO): refused.
tol_profiles=$(jq -r '[.. | objects | select(has("tolerance")) | .tolerance | objects | keys[]] | unique | join(" ")' "$TARGETS")
case " $tol_profiles " in
  *" $TOLP "*) ;;
  *) if [ -n "${TOLERANCES:-}" ]; then
       echo "check.sh: TOLERANCES=$TOLP: $TARGETS has no tolerances for it; accepted: $tol_profiles" >&2
     else
       echo "check.sh: $TARGETS has no tolerances for profile $PROFILE; accepted: $tol_profiles (an evidence profile is graded with TOLERANCES=reduced)" >&2
     fi
     exit 2 ;;
esac

# ---- bundle: every point with its measurement, rdf fit and runs (with CPU seconds), every series fit ------
BUNDLE=$PLAN/bundle.json
{
  echo '{"profile": "'"$PROFILE"'", "points": ['
  first=1
  while IFS=$'\t' read -r series x key figs shas _; do
    m=$RUNS/points/$key/measure.json; r=$RUNS/points/$key/fit_rdf.json; w=$RUNS/points/$key/fit_rdf_wide.json
    runs="["; sep=""
    for s in ${shas//,/ }; do
      j=$RUNS/$s/run.json
      ensure_run_json "$RUNS/$s"
      if [ -s "$j" ]; then
        runs="$runs$sep$(jq -c --arg s "$s" '{sha: $s, cpu: ((.wall_seconds // 0) * (.threads // 1)), done: true, stop: (.stop_reason // null), steps: (.steps // null)}' "$j")"
      else
        runs="$runs$sep{\"sha\": \"$s\", \"cpu\": 0, \"done\": false}"
      fi
      sep=","
    done
    runs="$runs]"
    [ $first = 1 ] || echo ","
    first=0
    jq -cn --arg series "$series" --arg x "$x" --arg key "$key" --arg figs "$figs" --argjson runs "$runs" \
      --slurpfile m <( [ -s "$m" ] && cat "$m" || echo null ) --slurpfile r <( [ -s "$r" ] && cat "$r" || echo null ) \
      --slurpfile w <( [ -s "$w" ] && cat "$w" || echo null ) \
      '{series: $series, x: ($x | tonumber), key: $key, figs: $figs, runs: $runs, measure: $m[0], rdf: $r[0], rdf_wide: $w[0]}'
  done <"$PLAN/points.tsv"
  echo '], "fits": ['
  first=1
  while IFS=$'\t' read -r series kind opts f; do
    [ "$opts" = - ] && opts=""
    [ $first = 1 ] || echo ","
    first=0
    jq -cn --arg series "$series" --arg kind "$kind" --arg opts "$opts" \
      --slurpfile f <( [ -s "$f" ] && cat "$f" || echo null ) '{series: $series, kind: $kind, opts: $opts, fit: $f[0]}'
  done <"$PLAN/fits.tsv"
  echo ']}'
} >"$BUNDLE.tmp.$$"
# Per-process temporary names: ctest runs several checks of one profile at once; rename is atomic.
mv -f "$BUNDLE.tmp.$$" "$BUNDLE"

RESULTS=$PLAN/check.json
jq -n --slurpfile T0 "$TARGETS" --slurpfile B0 "$BUNDLE" --arg P "$TOLP" -f pipeline/check.jq >"$RESULTS.tmp.$$"
mv -f "$RESULTS.tmp.$$" "$RESULTS"

# The id is passed as a jq variable ($only), never pasted into the program.
SEL='.[]'
[ -n "$ONLY" ] && SEL='.[] | select(.id == $only)'
[ $ANCHOR = 1 ] && SEL="$SEL | select(.anchor)"

LINE='def s3: if type == "number" then (if . == 0 then "0" else (((fabs | log10) | floor) as $e | (3 - $e) as $d
        | (pow(10; if $d > 0 then $d else 0 end)) as $p | ((. * $p) | round) / $p | tostring) end)
        elif . == null then "-" else tostring end;
      def tol: if . == null then "-" elif type == "object" then "\(.nsigma) sigma" else "± \(.)" end;
      "\(.verdict)\t\(.id)\t" + (if .measured == null then "-" else (.measured | s3) + (if .err != null then " ± " + (.err | s3) else "" end) end)
      + "\tpublished \(.published | s3)" + (if .published_err != null then " ± \(.published_err | s3)" else "" end)
      + "\ttolerance \(.tolerance | tol)\t\(.detail)"'

if [ -n "$ONLY" ] && [ "$(jq --arg only "$ONLY" "[$SEL] | length" "$RESULTS")" = 0 ]; then
  echo "check.sh: no target $ONLY in $TARGETS" >&2; exit 2
fi
echo "# profile $PROFILE: verdict | target | measured ± err | published | tolerance | detail"
jq -r --arg only "$ONLY" "$SEL | $LINE" "$RESULTS"

if [ $REPORT = 1 ]; then
  rep=paper_targets/REPORT.md
  [ "$PROFILE" = reduced ] || rep=paper_targets/REPORT.$PROFILE.md
  {
    echo "# Replication report — profile \`$PROFILE\`"
    echo
    echo "Generated by \`pipeline/check.sh $PROFILE --report\` on $(date -u +%Y-%m-%dT%H:%MZ) from the run cache \`$RUNS/\`"
    echo "against \`paper_targets/targets.json\` (Silbert et al., PRE 65, 031304 (2002))."
    # Provenance: the checkout that graded (its targets file and the analysis it ran) and the builds that made the runs.
    here=$(checkout_id)
    builds=$(run_builds $(jq -r --arg R "$RUNS" '[.points[].runs[] | select(.done) | .sha] | unique | .[] | "\($R)/\(.)"' "$BUNDLE"))
    echo "Graded by checkout $here; targets.json sha256 $(sha256sum "$ROOT/paper_targets/targets.json" | cut -c1-16)…; the runs were made by settle of ${builds:-no finished run}."
    echo "Sizes: $(cut -f6 "$PLAN/points.tsv" | grep -o 'packing\.n=[0-9]*\|packing\.cell=\[[0-9,]*\]' | sort | uniq -c | awk '{printf "%s%s (%d points)", (NR>1?"; ":""), $2, $1}')."
    echo "Verdicts: $(jq -r '[.[] | .verdict] | group_by(.) | map("\(.[0]) \(length)") | join(", ")' "$RESULTS");"
    echo "CPU seconds = settle wall_seconds × threads summed over the runs a target uses (runs are shared between targets)."
    echo "Total CPU of the profile's finished runs: $(jq '[.points[].runs[]] | unique_by(.sha) | map(.cpu) | add // 0 | round' "$BUNDLE") s."
    capped=$(jq -r '[.points[] | .series as $s | .x as $x | .runs[] | select(.stop == "max_steps")
      | {sha, t: "\($s) x = \($x) (run \(.sha[0:8]), \(.steps) steps)"}] | group_by(.sha) | map(map(.t) | join(" = ")) | join("; ")' "$BUNDLE")
    if [ -n "$capped" ]; then
      echo "Runs stopped by run.max_steps before KE per grain fell below run.ke_stop (measured as they stand): $capped."
    else
      echo "Every finished run stopped at run.ke_stop."
    fi
    echo
    echo "| verdict | target | published | measured ± err | tolerance | profile | CPU s | source | detail |"
    echo "|---|---|---|---|---|---|---|---|---|"
    jq -r --arg P "$PROFILE" 'def s3: if type == "number" then (if . == 0 then "0" else (((fabs | log10) | floor) as $e | (3 - $e) as $d
        | (pow(10; if $d > 0 then $d else 0 end)) as $p | ((. * $p) | round) / $p | tostring) end)
        elif . == null then "–" else tostring end;
      def tol: if . == null then "–" elif type == "object" then "\(.nsigma)σ" else "± \(.)" end;
      .[] | "| **\(.verdict)** | `\(.id)` \(.quantity) | \(.published | s3)" + (if .published_err != null then " ± \(.published_err | s3)" else "" end)
      + " | " + (if .measured == null then "–" else (.measured | s3) + (if .err != null then " ± " + (.err | s3) else "" end) end)
      + " | \(.tolerance | tol) | \($P) | \(.cpu_s | round) | \(.source) | \(.detail | gsub("\\|"; "/") | gsub("\n"; " "))"' "$RESULTS"
    # The error-against-run-time table (make error-vs-runtime) belongs to the reduced report, when it has rows.
    evr_md=figures/out/error_vs_runtime.md
    if [ "$PROFILE" = reduced ] && [ -f "$evr_md" ] && grep -q '^| evr_' "$evr_md"; then echo; cat "$evr_md"; fi
  } >"$rep.tmp.$$"
  mv -f "$rep.tmp.$$" "$rep"  # an interrupted report leaves the previous one whole
  echo "check.sh: wrote $rep"
fi

if [ -n "$ONLY" ]; then
  v=$(jq -r --arg only "$ONLY" "$SEL | .verdict" "$RESULTS")
  case $v in PASS|INFO) exit 0 ;; *) exit 1 ;; esac
fi
if [ $STRICT = 1 ] && jq -e --arg only "$ONLY" "[$SEL | select(.verdict == \"FAIL\" or .verdict == \"MISSING\")] | length > 0" "$RESULTS" >/dev/null; then
  exit 1
fi
exit 0
