#!/usr/bin/env bash
# tables.sh PROFILE -- turns the measure/fit JSON of a profile into the plain tables the gnuplot scripts read
# (figures/out/PROFILE/data/*.dat), the paper's overlay tables (from paper_targets/targets.json) and one
# caption file per figure (profile, N, seeds, runs, CPU time). Tables of a series are named after the series
# (see pipeline/profiles/README.profiles):
#   S.dat            x z z_err phi phi_err z_no_rattlers rattler_fraction n_bulk n_runs cpu_s
#   S.pz.dat         one block per point (title line, then z p p_err)                 Fig. 4
#   S.gr.dat         one block per point (r g)                                        Fig. 5
#   S.grlog.dat      one block per point ((r-d)/d g g_err)                            Fig. 6
#   S.grlog_X.dat    the same for the point x = X alone
#   S.rdf_fit.dat    x alpha alpha_err prefactor prefactor_err window_lo window_hi chi2_dof
#   S.rdf_fit_X.dat  the same, the one row of the point x = X
#   S.zeta.dat       one block per point with mu > 0 (zeta P/max)                     Fig. 8
#   S.ftfn.dat       one block per point with mu > 0 (F_t/F_n P)
#   S.stiffness.dat  z_inf z_inf_err a a_err alpha_n alpha_n_err chi2_dof  (free exponent)   Fig. 7
#   S.stiffness_profile.dat  alpha_n chi2  (chi2 profile over the exponent, Fig. 7(b) series)
#   S.stiffness_fixed.dat   the same with the exponent held
#   S.phii_fit.dat   A A_err B B_err C C_err chi2_dof                                 Fig. 9
#   paper_figN.dat   x y yerr "label" of the paper's numbers for figure N
#   paper.gp         the same numbers as gnuplot variables (pipeline/paper_gp.jq; loaded by figures/style.gp)
#   runs.dat         per run: series x seed sha wall_s threads steps stop_reason
#   S.conv.dat       per point: blocks of (time, z_global = 2 contacts / N, KE) of its lowest seed's run
#                    (runs/<sha>/observables.dat)
#   S.conv_bulk.dat  per point whose lowest-seed run stores more than 2 frames: blocks of (time, z_bulk, phi_bulk,
#                    n_bulk, step, block) from runs/<sha>/series.json (`measure --series`), measurable frames
#                    only; `block` is the index of the point's block in S.conv.dat (same colour in the figure)
#   convergence.dat, convergence_bulk.dat   copies of S.conv.dat, S.conv_bulk.dat of the convergence series
# Units: the reduced units of the simulation (d = m = g = 1; README "Units"). x is in the unit of the swept key
# (contact.kn: m g/d; contact.mu and packing.phi_initial: none); r in d; time in sqrt(d/g); KE in m g d per grain;
# wall_s and cpu_s in seconds of wall time (cpu_s = wall_s x threads). z, phi, g, P, zeta, F_t/F_n, alpha, alpha_n,
# chi2_dof, the Eq. 9 constants A, B, C and n_bulk, n_runs, steps are numbers without unit; Eq. 7's prefactor a is
# in (m g/d)^alpha_n (z - z_inf = a k_n^-alpha_n).
set -euo pipefail
set -f
PROFILE=${1:?usage: tables.sh PROFILE}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
. "$ROOT/pipeline/provenance.sh"
BIN=${BIN:-build/bin}
RUNS=${RUNS:-runs}
PLAN=$RUNS/plan/$PROFILE
OUT=figures/out/$PROFILE
[ -f "$PLAN/points.tsv" ] || { echo "tables: no plan for profile $PROFILE ($PLAN/points.tsv); run make plan PROFILE=$PROFILE" >&2; exit 2; }
# Every table and caption is written into a fresh directory of this process, which replaces data/ (and the captions
# replace theirs) only once all are written: a failure or an interrupt leaves the previous tables whole.
FINAL=$OUT/data
DATA=$OUT/data.tmp.$$
CAPS=$OUT/captions.tmp.$$
trap 'rm -rf "$DATA" "$CAPS"' EXIT
rm -rf "$DATA" "$CAPS"
mkdir -p "$DATA" "$CAPS"

num() { jq -r "$1 // \"nan\" | if type == \"number\" then . else \"nan\" end" "$2"; }

label_of() {  # label_of SERIES X -> block title
  case $1 in
    mu_*) echo "μ = $2" ;;
    evr_n_*) echo "N = $2 (${1##*_})" ;;
    evr_h_*) echo "N = $2 in 10x10 (${1##*_})" ;;
    evr_ke_*) echo "ke_{stop} = $2 (${1##*_})" ;;
    kn_*) echo "k_n = $2" ;;
    phii_*) echo "φ_i = $2" ;;
    *) echo "$2" ;;
  esac
}

runjson() {  # runjson SHA -> path of run.json, made from out.h5 if missing or stale (provenance.sh)
  ensure_run_json "$RUNS/$1"
  echo "$RUNS/$1/run.json"
}

cpu_of() {  # cpu_of SHA,SHA,... -> sum of wall_seconds * threads
  local s tot=0 j
  for s in ${1//,/ }; do
    j=$(runjson "$s")
    [ -s "$j" ] || continue
    tot=$(jq -r --argjson t "$tot" '$t + ((.wall_seconds // 0) * (.threads // 1))' "$j")
  done
  echo "$tot"
}

scene_val() { sed -n "s/^$2 *= *\([^#]*\).*/\1/p" "$RUNS/$1/scene.toml" | head -n1 | tr -d ' "'; }
by_seed() { for s in ${1//,/ }; do echo "$(scene_val "$s" seed) $s"; done | sort -n -k1,1 | cut -d' ' -f2; }  # SHA,SHA,... -> one per line, lowest seed first

here=$(checkout_id)
echo "# series x seed sha wall_s threads steps stop_reason   (profile $PROFILE; tables at checkout $here)" >"$DATA/runs.dat"

# ---- per series tables ------------------------------------------------------------------------------------
series_list=$(cut -f1 "$PLAN/points.tsv" | awk '!s[$0]++')
for S in $series_list; do
  rows=$(awk -F'\t' -v s="$S" '$1 == s' "$PLAN/points.tsv" | sort -t$'\t' -k2,2g)
  {
    echo "# $S: x z z_err phi phi_err z_no_rattlers rattler_fraction n_bulk n_runs cpu_s   (profile $PROFILE)"
  } >"$DATA/$S.dat"
  : >"$DATA/$S.pz.dat"; : >"$DATA/$S.gr.dat"; : >"$DATA/$S.grlog.dat"; : >"$DATA/$S.zeta.dat"
  : >"$DATA/$S.ftfn.dat"; : >"$DATA/$S.conv.dat"; : >"$DATA/$S.conv_bulk.dat"; conv_block=0
  echo "# x alpha alpha_err prefactor prefactor_err window_lo window_hi chi2_dof" >"$DATA/$S.rdf_fit.dat"
  while IFS=$'\t' read -r _ x key _ shas _; do
    m=$RUNS/points/$key/measure.json
    [ -s "$m" ] || { echo "tables: $S x=$x: no $m yet" >&2; continue; }
    cpu=$(cpu_of "$shas")
    jq -r --arg x "$x" --arg cpu "$cpu" \
      '[$x, .z, .z_err, .phi, .phi_err, .z_no_rattlers, .rattler_fraction, .n_bulk, .n_runs, ($cpu|tonumber)]
       | map(if . == null then "nan" else tostring end) | join(" ")' "$m" >>"$DATA/$S.dat"
    lab=$(label_of "$S" "$x")
    jq -r --arg l "$lab" '"\"\($l)\" \"p\" \"p_err\"",
       (.pz as $p | range(0; $p.z|length) | "\($p.z[.]) \($p.p[.]) \($p.p_err[.] // 0)"), "", ""' "$m" >>"$DATA/$S.pz.dat"
    jq -r --arg l "$lab" '"\"\($l)\" \"g\"",
       (.gr_linear as $g | range(0; $g.r|length) | "\($g.r[.]) \($g.g[.])"), "", ""' "$m" >>"$DATA/$S.gr.dat"
    jq -r --arg l "$lab" '"\"\($l)\" \"g\" \"g_err\"",
       (.gr_log as $g | range(0; $g.x|length) | "\($g.x[.]) \($g.g[.]) \($g.g_err[.] // 0)"), "", ""' "$m" >>"$DATA/$S.grlog.dat"
    jq -r --arg l "$lab" '"\"\($l)\" \"g\" \"g_err\"",
       (.gr_log as $g | range(0; $g.x|length) | "\($g.x[.]) \($g.g[.]) \($g.g_err[.] // 0)")' "$m" >"$DATA/$S.grlog_$x.dat"
    if jq -e '.zeta != null and (.params.mu // 0) > 0' "$m" >/dev/null; then
      jq -r --arg l "$lab" '"\"\($l)\" \"p_over_max\"",
         (.zeta as $g | range(0; $g.x|length) | "\($g.x[.]) \($g.p_over_max[.])"), "", ""' "$m" >>"$DATA/$S.zeta.dat"
      jq -r --arg l "$lab" 'if .ft_over_fn == null then empty else "\"\($l)\" \"p\"",
         (.ft_over_fn as $g | range(0; $g.x|length) | "\($g.x[.]) \($g.p[.])"), "", "" end' "$m" >>"$DATA/$S.ftfn.dat"
    fi
    f=$RUNS/points/$key/fit_rdf.json
    if [ -s "$f" ] && jq -e '.error == null' "$f" >/dev/null; then
      jq -r --arg x "$x" '[$x, .parameters.alpha, .errors.alpha, .parameters.prefactor, .errors.prefactor,
          (.range.min // (.window // [null])[0]), (.range.max // (.window // [null, null])[1]),
          .chi2_dof] | map(if . == null then "nan" else tostring end) | join(" ")' "$f" >>"$DATA/$S.rdf_fit.dat"
      { head -n1 "$DATA/$S.rdf_fit.dat"; tail -n1 "$DATA/$S.rdf_fit.dat"; } >"$DATA/$S.rdf_fit_$x.dat"
    fi
    # per run rows (in seed order), and the convergence of the lowest seed's run
    first=1
    for s in $(by_seed "$shas"); do
      j=$(runjson "$s")
      [ -s "$j" ] || continue
      jq -r --arg S "$S" --arg x "$x" --arg sha "$s" \
        '"\($S) \($x) \(.seed // "nan") \($sha) \(.wall_seconds // "nan") \(.threads // "nan") \(.steps // "nan") \(.stop_reason // "nan")"' \
        "$j" >>"$DATA/runs.dat"
      if [ $first = 1 ] && [ -s "$RUNS/$s/observables.dat" ]; then
        n=$(jq -r '.n_grains // empty' "$j"); [ -n "$n" ] || n=$(scene_val "$s" n)
        { echo "\"$lab\" \"z_global\" \"ke\""
          awk -v n="$n" '!/^#/ && NF >= 4 { printf "%s %.6g %s\n", $2, 2 * $4 / n, $3 }' "$RUNS/$s/observables.dat"
          echo; echo; } >>"$DATA/$S.conv.dat"
        # bulk z and phi of the stored frames (made by measure_one.sh; made here if missing or stale)
        "$ROOT/pipeline/measure_one.sh" --series "$RUNS/$s"
        if [ -s "$RUNS/$s/series.json" ] && jq -e '.n_measurable > 0' "$RUNS/$s/series.json" >/dev/null; then
          jq -r --arg l "$lab" --argjson b "$conv_block" '"\"\($l)\" \"z_bulk\" \"phi_bulk\" \"n_bulk\" \"step\" \"block\"",
             (.frames[] | select(.measurable) | "\(.time) \(.z) \(.phi) \(.n_bulk) \(.step) \($b)"), "", ""' \
            "$RUNS/$s/series.json" >>"$DATA/$S.conv_bulk.dat"
        fi
        conv_block=$((conv_block + 1))
        first=0
      fi
    done
  done <<<"$rows"
done

# the convergence figure shows one series: mu_e0.88 when the profile has it, else its first series
conv=mu_e0.88; grep -q "^mu_e0.88	" "$PLAN/points.tsv" || conv=$(echo "$series_list" | head -n1)
[ -f "$DATA/$conv.conv.dat" ] && cp -f "$DATA/$conv.conv.dat" "$DATA/convergence.dat"
[ -f "$DATA/$conv.conv_bulk.dat" ] && cp -f "$DATA/$conv.conv_bulk.dat" "$DATA/convergence_bulk.dat"

# ---- series fits ------------------------------------------------------------------------------------------
while IFS=$'\t' read -r S kind opts f; do
  [ "$opts" = - ] && opts=""
  [ -s "$f" ] || continue
  if ! jq -e '.error == null' "$f" >/dev/null; then echo "tables: $S $kind $opts: fit failed, not drawn" >&2; continue; fi
  case $kind in
    stiffness)
      if [ "$opts" = --profile-exponent ]; then  # the chi2 profile over alpha_n (for the Eq. 7 exponent checks)
        { echo "# alpha_n chi2   (z_inf, a solved at each alpha_n; chi2_min $(jq -r .chi2 "$f"))"
          jq -r '[.profile.alpha_n, .profile.chi2] | transpose[] | map(tostring) | join(" ")' "$f"; } \
          >"$DATA/$S.stiffness_profile.dat"
        continue
      fi
      fix=${opts#--fix-exponent }; [ "$fix" = "$opts" ] && fix=null
      t=$DATA/$S.stiffness.dat; [ "$fix" != null ] && t=$DATA/$S.stiffness_fixed.dat
      { echo "# z_inf z_inf_err a a_err alpha_n alpha_n_err chi2_dof   ($opts)"
        jq -r --argjson fix "$fix" '[.parameters.z_inf, .errors.z_inf, .parameters.a, .errors.a,
            (.parameters.alpha_n // $fix), (.errors.alpha_n // 0), .chi2_dof]
            | map(if . == null then "nan" else tostring end) | join(" ")' "$f"; } >"$t" ;;
    phi-initial)
      { echo "# A A_err B B_err C C_err chi2_dof"
        jq -r '[.parameters.A, .errors.A, .parameters.B, .errors.B, .parameters.C, .errors.C, .chi2_dof]
            | map(if . == null then "nan" else tostring end) | join(" ")' "$f"; } >"$DATA/$S.phii_fit.dat" ;;
  esac
done <"$PLAN/fits.tsv"

# ---- the paper's numbers, for overlays --------------------------------------------------------------------
for fig in 2 3 4 5 6 7a 7b 8 9 9z; do
  jq -r --arg f "fig$fig" '.targets[] | select(.plot != null) | .plot[] | select(.figure == $f)
     | "\(.x) \(.y) \(.yerr // 0) \"\(.label)\""' paper_targets/targets.json >"$DATA/paper_fig$fig.dat"
done
# ... and as gnuplot variables (published values, errors, overlay labels, the Eq. 9 curve), loaded by style.gp
jq -r -f pipeline/paper_gp.jq paper_targets/targets.json >"$DATA/paper.gp"

# ---- captions -----------------------------------------------------------------------------------------------
declare -A TITLE=(
  [2]="Bulk coordination number z against the friction coefficient mu, k_n = 2e5 mg/d, phi_i = 0.13, eps = 0.88 and 0.26."
  [3]="Final packing fraction phi_f against mu, same parameters as Fig. 2."
  [4]="Distribution P(z_i) of per-grain contact numbers in the bulk for several mu, k_n = 2e5 mg/d, eps = 0.88, phi_i = 0.13."
  [5]="Radial distribution function g(r) for several mu, k_n = 2e5 mg/d, eps = 0.88; inset: the split second peak."
  [6]="g(r) against (r - d)/d, log-log, with the Eq. 6 fit and a slope -1/2 guide."
  [7]="z against k_n: (a) frictionless with the Eq. 7 fit and z = 6; (b) [mu, eps] = [0.5, 0.88], [0.5, 0.50], [0.5, 0.26], [10, 0.26] with Eq. 7 fits."
  [8]="P(zeta), zeta = F_t/(mu F_n), normalised by its maximum, for several mu."
  [9]="phi_f and z against phi_i for k_n = 2e5 mg/d, eps = 0.88, mu = 0.5, with the Eq. 9 fit and the paper's curve."
  [convergence]="Settling of each point's lowest-seed run against time: bulk z and bulk phi of every stored frame (measure --series; points, runs with run.frame_every > 0 only), z_global = 2 x (touching pairs) / N and mean KE per grain (lines, from /observables)."
)
for fig in 2 3 4 5 6 7 8 9 convergence; do
  case $fig in
    7) pat='(^|,)7[ab](,|$)' ;;
    convergence) pat='.' ;;
    *) pat="(^|,)$fig(,|\$)" ;;
  esac
  sel=$(awk -F'\t' -v p="$pat" '$4 ~ p' "$PLAN/points.tsv")
  # The caption counts what the figure draws: Fig. 6 the mu = 0 and 0.5 points of mu_e0.88 (the other points are
  # in the plan for their Eq. 6 fits), Fig. 8 the points with mu > 0, the convergence figure the lowest-seed run of
  # each point of its one series.
  case $fig in
    6) sel=$(echo "$sel" | awk -F'\t' '$1 == "mu_e0.88" && ($2 + 0 == 0 || $2 + 0 == 0.5)') ;;
    8) sel=$(echo "$sel" | awk -F'\t' '$2 + 0 > 0') ;;
    convergence) sel=$(echo "$sel" | awk -F'\t' -v s="$conv" '$1 == s') ;;
  esac
  [ -n "$sel" ] || continue
  if [ "$fig" = convergence ]; then
    shas=$(echo "$sel" | cut -f5 | while read -r list; do by_seed "$list" | sed -n 1p; done | sort -u)
  else
    shas=$(echo "$sel" | cut -f5 | tr ',' '\n' | sort -u)
  fi
  nruns=$(echo "$shas" | grep -c .)
  cpu=$(cpu_of "$(echo "$shas" | tr '\n' ',')")
  sizes=$(for s in $shas; do echo "N = $(scene_val "$s" n) in $(scene_val "$s" cell | tr ',' 'x' | tr -d '[]') d"; done | sort -u | paste -sd';' | sed 's/;/; /g')
  seeds=$(echo "$sel" | while IFS=$'\t' read -r _ _ _ _ sh _; do echo "${sh//[^,]/}" | awk '{print length($0)+1}'; done | sort -u | paste -sd'/')
  if [ "$fig" = convergence ]; then seeds=1; fi
  seedlist=$(for s in $shas; do scene_val "$s" seed; done | sort -un | paste -sd' ')
  npts=$(echo "$sel" | grep -c .)
  # Provenance: the settle builds of the runs (their run.json), the analysis of the points (measure.json), this checkout.
  # (if, not &&: a missing last point must not end the loop, and so the script, with a failure)
  builds=$(run_builds $(for s in $shas; do echo "$RUNS/$s"; done))
  analysis=$(echo "$sel" | cut -f3 | sort -u | while read -r k; do
    f=$RUNS/points/$k/measure.json
    if [ -s "$f" ]; then jq -r '.git_commit[0:12]' "$f"; fi
  done | sort -u | paste -sd' ')
  # points of the plan without a measurement yet (a sweep in progress): drawn without them, and said so
  unmeasured=$(echo "$sel" | cut -f3 | while read -r k; do [ -s "$RUNS/points/$k/measure.json" ] || echo "$k"; done | grep -c . || true)
  gapline=""
  if [ "$unmeasured" -gt 0 ]; then
    gapline="
Not measured yet: $unmeasured of the $npts points (runs not all done, or the measurement failed); the figure and its fits are drawn without them."
  fi
  cat >"$CAPS/fig$fig.caption.txt" <<EOF
Fig. ${fig}: ${TITLE[$fig]}
Profile: $PROFILE. $sizes. Points: $npts, seeds per point: $seeds (seeds $seedlist). Runs: $nruns.$gapline
CPU time: $(printf '%.0f' "$cpu") s (sum over the runs of settle's wall_seconds x threads).
Made by: settle ${builds:-?}; measure ${analysis:-?}; tables at checkout $here. Every run is listed in data/runs.dat.
Paper values from paper_targets/targets.json in black open symbols / dashed lines; this work in colour with 1-sigma error bars.
EOF
  if [ "$fig" = convergence ]; then mv -f "$CAPS/figconvergence.caption.txt" "$CAPS/convergence.caption.txt"; fi
done
# Swap the new tables in, then the captions. A swap interrupted between its two moves left $FINAL.old.PID behind:
# removed here once that PID is gone (a live one is another tables.sh in its own swap).
set +f
for old in "$FINAL".old.*; do
  [ -d "$old" ] || continue
  pid=${old##*.}
  case $pid in '' | *[!0-9]*) continue ;; esac
  kill -0 "$pid" 2>/dev/null || rm -rf "$old"
done
set -f
rm -rf "$FINAL.old.$$"
if [ -d "$FINAL" ]; then mv "$FINAL" "$FINAL.old.$$"; fi
mv "$DATA" "$FINAL"
rm -rf "$FINAL.old.$$"
find "$CAPS" -maxdepth 1 -name '*.caption.txt' -exec mv -f {} "$OUT/" \;  # (set -f: no globbing here)
echo "tables: $PROFILE -> $FINAL ($(ls "$FINAL" | wc -l) files)"
