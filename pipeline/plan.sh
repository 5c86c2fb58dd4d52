#!/usr/bin/env bash
# plan.sh PROFILE [FIGURE ...]
#
# Expands pipeline/profiles/PROFILE.profile into concrete runs, points and fits and writes the make fragment
# runs/plan/PROFILE/plan.mk that pipeline/stage2.mk includes. Only the series some requested figure needs are
# planned (default: every figure of the profile).
#
#   run    one `settle` invocation; identity = SHA-256 of the resolved scene (settle --print-scene);
#          runs/<sha>/{scene.toml, out.h5, log, run.json, observables.dat}
#   point  one parameter point = the runs of its seeds, pooled by `measure`;
#          runs/points/<key>/{inputs, measure.json[, fit_rdf.json, fit_rdf_wide.json]}, key = hash of the sorted
#          run identities (fit_rdf_wide.json: the Eq. 6 fit in the window RDF_WIDE_WINDOW, Fig. 6 points only)
#   fit    a fit over the points of a series (Eq. 7 or Eq. 9); runs/fits/<key>/{inputs, fit.json}
#
# Files under runs/ are written only when missing, so their time stamps say when their content was made and
# make recomputes only what is missing or depends on something newer. Environment: BIN (directory with
# settle, default build/bin), RUNS (default runs).
set -euo pipefail
set -f   # values like [10,10] must not glob

PROFILE=${1:?usage: plan.sh PROFILE [FIGURE ...]}
shift
WANT_FIGS="$*"
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
BIN=${BIN:-build/bin}
RUNS=${RUNS:-runs}
SETTLE="$BIN/settle"
BASE=pipeline/scenes/base.toml
PFILE=pipeline/profiles/$PROFILE.profile
PLAN=$RUNS/plan/$PROFILE

[ -f "$PFILE" ] || { echo "plan: no profile $PFILE" >&2; exit 2; }
[ -x "$SETTLE" ] || { echo "plan: $SETTLE not built (run make build)" >&2; exit 2; }

# Nothing is written under $RUNS until the whole profile has been read and every scene resolved: the files are
# staged in $STAGE and put in place at the end, so a refused profile leaves the run cache as it was.
STAGE=$(mktemp -d)
trap 'rm -rf "$STAGE"' EXIT
mkdir -p "$STAGE/scenes" "$STAGE/cache" "$STAGE/points" "$STAGE/fits"

hash16() { sha256sum | cut -c1-16; }

# write FILE from stdin only if FILE is missing or its content differs (keeps time stamps meaningful)
put() {
  local f=$1 tmp
  tmp=$(mktemp "$f.XXXXXX")
  cat >"$tmp"
  if [ -f "$f" ] && cmp -s "$tmp" "$f"; then rm -f "$tmp"; else mv -f "$tmp" "$f"; fi
}

wanted() {  # wanted "2,3,7a" -> 0 if any of the series' figures was requested
  [ -z "$WANT_FIGS" ] && return 0
  local f w
  for f in ${1//,/ }; do for w in $WANT_FIGS; do
    [ "$f" = "$w" ] || [ "$f" = "fig$w" ] || [ "fig$f" = "$w" ] && return 0
  done; done
  return 1
}

# cache of `settle --print-scene` answers keyed by the argument list (the binary's mtime is part of the key)
SCACHE=$RUNS/plan/scene-cache
settle_stamp=$(stat -c %Y "$SETTLE")
resolve() {  # resolve OVERRIDE... -> prints sha; the scene is staged for $RUNS/<sha>/scene.toml
  local args=() o key sha out
  for o in "$@"; do args+=(--set "$o"); done
  key=$( { echo "$settle_stamp"; sha256sum "$BASE"; printf '%s\n' "$@"; } | hash16)
  if [ -s "$STAGE/cache/$key" ]; then cat "$STAGE/cache/$key"; return; fi
  if [ -s "$SCACHE/$key" ] && [ -f "$RUNS/$(cat "$SCACHE/$key")/scene.toml" ]; then
    cat "$SCACHE/$key"; return
  fi
  if ! out=$("$SETTLE" "$BASE" "${args[@]}" --print-scene); then
    echo "plan: $PFILE:$lineno: settle rejected the scene: $BASE ${args[*]}" >&2; exit 2
  fi
  sha=$(printf '%s\n' "$out" | sed -n 's/^# sha256 \([0-9a-f]\{64\}\)[[:space:]]*$/\1/p' | tail -n1)
  [ -n "$sha" ] || { echo "plan: no '# sha256' line from settle --print-scene" >&2; exit 2; }
  [ -f "$RUNS/$sha/scene.toml" ] || [ -f "$STAGE/scenes/$sha" ] ||
    printf '%s\n' "$out" | grep -v '^# sha256 ' >"$STAGE/scenes/$sha"
  echo "$sha" >"$STAGE/cache/$key"
  echo "$sha"
}

# ---------------------------------------------------------------------------------------------- 1. read
# Every line is checked here, whichever figures were requested (README.profiles has the grammar).
KNOWN_FIGS="2 3 4 5 6 7a 7b 8 9 anchor evr"
bad() { echo "plan: $PFILE:$lineno: $*" >&2; exit 2; }
is_seed() { [[ $1 =~ ^[0-9]+$ ]]; }
is_kv() { [[ $1 == [!=]*=* ]]; }
DEFAULTS=()
SEEDS=(1)
declare -A SERIES_LINE=()
S_LINE=() S_NAME=() S_FIGS=() S_AXIS=() S_VALS=() S_FIXED=() S_SEEDS=() S_DEFAULTS=()
PROFILE_FIGS=""
lineno=0
while IFS= read -r line || [ -n "$line" ]; do
  lineno=$((lineno + 1))
  line=${line%%#*}
  read -r -a w <<<"$line" || true
  [ ${#w[@]} -eq 0 ] && continue
  case ${w[0]} in
    set)
      [ ${#w[@]} -ge 2 ] || bad "set with no KEY=VALUE"
      for t in "${w[@]:1}"; do is_kv "$t" || bad "set: '$t' is not KEY=VALUE"; done
      DEFAULTS+=("${w[@]:1}") ;;
    seeds)
      [ ${#w[@]} -ge 2 ] || bad "seeds with no values; accepted: seeds S1 S2 ... (integers >= 0)"
      for t in "${w[@]:1}"; do is_seed "$t" || bad "seeds: '$t' is not a seed; accepted: integers >= 0"; done
      SEEDS=("${w[@]:1}") ;;
    sweep)
      [ ${#w[@]} -ge 4 ] || bad "sweep NAME FIGS AXIS VALUES... [; KEY=VALUE ... [seeds=S1,S2,...]]"
      name=${w[1]} figs=${w[2]} axis=${w[3]}
      [ -z "${SERIES_LINE[$name]:-}" ] || bad "series $name is already defined at line ${SERIES_LINE[$name]}"
      [[ $figs =~ ^[^,]+(,[^,]+)*$ ]] || bad "series $name: FIGS '$figs' is not a comma list of figures"
      [[ $axis =~ ^[^+=]+(\+[^+=]+)*$ ]] || bad "series $name: AXIS '$axis' is not KEY or KEY+KEY+..."
      vals=() fixed=() seeds=("${SEEDS[@]}") after=0
      for t in "${w[@]:4}"; do
        if [ "$t" = ";" ]; then
          [ $after -eq 0 ] || bad "series $name: a second ';'"
          after=1; continue
        fi
        if [ $after -eq 0 ]; then vals+=("$t")
        elif [[ $t == seeds=* ]]; then
          [[ ${t#seeds=} =~ ^[0-9]+(,[0-9]+)*$ ]] || bad "series $name: '$t'; accepted: seeds=S1,S2,... (integers >= 0)"
          IFS=, read -r -a seeds <<<"${t#seeds=}"
        else
          is_kv "$t" || bad "series $name: '$t' after ';' is not KEY=VALUE"
          fixed+=("$t")
        fi
      done
      [ ${#vals[@]} -gt 0 ] || bad "series $name: no values for axis $axis"
      IFS=+ read -r -a akeys <<<"$axis"
      for v in "${vals[@]}"; do
        IFS=+ read -r -a avals <<<"$v"
        if [[ $v == *+ ]] || [ ${#avals[@]} -ne ${#akeys[@]} ]; then bad "value $v does not match axis $axis"; fi
        for a in "${avals[@]}"; do [ -n "$a" ] || bad "value $v does not match axis $axis"; done
      done
      SERIES_LINE[$name]=$lineno
      S_LINE+=("$lineno") S_NAME+=("$name") S_FIGS+=("$figs") S_AXIS+=("$axis")
      S_VALS+=("${vals[*]}") S_FIXED+=("${fixed[*]}") S_SEEDS+=("${seeds[*]}") S_DEFAULTS+=("${DEFAULTS[*]}")
      PROFILE_FIGS="$PROFILE_FIGS ${figs//,/ }" ;;
    *) bad "unknown directive '${w[0]}'; accepted: set, seeds, sweep" ;;
  esac
done <"$PFILE"
lineno=0

[ ${#S_NAME[@]} -gt 0 ] || { echo "plan: $PFILE has no sweep line: the profile plans no run" >&2; exit 2; }
# requested figures: each must be one of the grammar's (or a figure id this profile uses); fig2 = 2
accepted=$KNOWN_FIGS
for f in $PROFILE_FIGS; do [[ " $accepted " == *" $f "* ]] || accepted="$accepted $f"; done
unknown=""
for f in $WANT_FIGS; do [[ " $accepted " == *" ${f#fig} "* ]] || unknown="$unknown $f"; done
if [ -n "$unknown" ]; then
  echo "plan: FIGS: unknown figure id(s):$unknown; accepted: ${accepted// /, }" >&2; exit 2
fi

# ---------------------------------------------------------------------------------------------- 2. plan
declare -A RUN_SEEN=() POINT_SEEN=()
MK=$STAGE/plan.mk PTS=$STAGE/points.tsv FITS=$STAGE/fits.tsv
: >"$PTS"; : >"$FITS"
ALL_RUNS=(); ALL_POSTS=(); ALL_MEAS=(); ALL_FITS=()

{
  echo "# generated by pipeline/plan.sh $PROFILE $WANT_FIGS -- do not edit"
  echo "PLAN_PROFILE := $PROFILE"
} >"$MK"

emit_fit() {  # emit_fit SERIES KIND OPTS POINTKEY...
  local series=$1 kind=$2 opts=$3; shift 3
  local k fkey deps=""
  fkey=$( { echo "fit-v1 $kind $opts"; printf '%s\n' "$@"; } | hash16)
  for k in "$@"; do echo "$RUNS/points/$k/measure.json"; done >"$STAGE/fits/$fkey"
  for k in "$@"; do deps="$deps $RUNS/points/$k/measure.json"; done
  if [ -z "${POINT_SEEN[fit$fkey]:-}" ]; then
    POINT_SEEN[fit$fkey]=1
    {
      echo "$RUNS/fits/$fkey/fit.json:$deps $RUNS/fits/$fkey/inputs \$(BIN)/fit"
      echo "	@\$(PIPE)/fit_one.sh $kind \$@ '$opts' $RUNS/fits/$fkey/inputs"
    } >>"$MK"
    ALL_FITS+=("$RUNS/fits/$fkey/fit.json")
  fi
  printf '%s\t%s\t%s\t%s\n' "$series" "$kind" "${opts:--}" "$RUNS/fits/$fkey/fit.json" >>"$FITS"  # "-": no options
}

for si in "${!S_NAME[@]}"; do
  lineno=${S_LINE[$si]} name=${S_NAME[$si]} figs=${S_FIGS[$si]} axis=${S_AXIS[$si]}
  wanted "$figs" || continue
  read -r -a vals <<<"${S_VALS[$si]}"
  read -r -a fixed <<<"${S_FIXED[$si]}"
  read -r -a seeds <<<"${S_SEEDS[$si]}"
  read -r -a defaults <<<"${S_DEFAULTS[$si]}"
  IFS=+ read -r -a akeys <<<"$axis"
  pkeys=()
  for v in "${vals[@]}"; do
    IFS=+ read -r -a avals <<<"$v"
    ov=("${defaults[@]}" "${fixed[@]}")
    for i in "${!akeys[@]}"; do ov+=("${akeys[$i]}=${avals[$i]}"); done
    shas=()
    for s in "${seeds[@]}"; do
      sha=$(resolve "${ov[@]}" "packing.seed=$s")
      shas+=("$sha")
      if [ -z "${RUN_SEEN[$sha]:-}" ]; then
        RUN_SEEN[$sha]=1
        ALL_RUNS+=("$RUNS/$sha/out.h5")
        ALL_POSTS+=("$RUNS/$sha/run.json" "$RUNS/$sha/observables.dat")
        {
          echo "$RUNS/$sha/out.h5: $RUNS/$sha/scene.toml"
          echo "	@\$(PIPE)/run_one.sh $RUNS/$sha"
        } >>"$MK"
      fi
    done
    sorted=$(printf '%s\n' "${shas[@]}" | sort -u)
    pkey=$( { echo "point-v1"; echo "$sorted"; } | hash16)
    pkeys+=("$pkey")
    pdir=$RUNS/points/$pkey
    echo "$sorted" | sed "s|^|$RUNS/|; s|\$|/out.h5|" >"$STAGE/points/$pkey"
    if [ -z "${POINT_SEEN[$pkey]:-}" ]; then
      POINT_SEEN[$pkey]=1
      deps=$(echo "$sorted" | sed "s|^|$RUNS/|; s|\$|/out.h5|" | tr '\n' ' ')
      {
        # measurements and fits depend on their programs (a new analysis is re-applied to the cached runs);
        # the runs themselves do not depend on `settle` (they are the expensive part, keyed by their scene)
        # and on the stamps of the options that change them (stage2.mk: a new value redoes them)
        echo "$pdir/measure.json: $deps $pdir/inputs \$(BIN)/measure \$(MEASURE_OPTS_STAMP) \$(SERIES_OPTS_STAMP)"
        echo "	@\$(PIPE)/measure_one.sh $pdir"
        echo "$pdir/fit_rdf.json: $pdir/measure.json \$(BIN)/fit \$(RDF_WINDOW_STAMP)"
        echo "	@\$(PIPE)/fit_one.sh rdf \$@ '\$(RDF_WINDOW)' $pdir/measure.json"
        echo "$pdir/fit_rdf_wide.json: $pdir/measure.json \$(BIN)/fit \$(RDF_WIDE_WINDOW_STAMP)"
        echo "	@\$(PIPE)/fit_one.sh rdf \$@ '\$(RDF_WIDE_WINDOW)' $pdir/measure.json"
      } >>"$MK"
      ALL_MEAS+=("$pdir/measure.json")
    fi
    # Eq. 6 fits for Fig. 6 and for every point of the k_n sweeps (the Fig. 6 caption's claim that the
    # same power law holds up to the largest k_n: targets alpha_all_kn_*)
    case ",$figs," in *,6,* | *,7a,* | *,7b,*) ALL_FITS+=("$pdir/fit_rdf.json") ;; esac
    # and for the Fig. 6 points the same fit two decades wide above the overlap scale (target alpha_window:
    # the paper states no window, and the mu = 0 exponent depends on it)
    case ",$figs," in *,6,*) ALL_FITS+=("$pdir/fit_rdf_wide.json") ;; esac
    x=${avals[0]}
    printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$name" "$x" "$pkey" "$figs" "$(echo "$sorted" | tr '\n' ',' | sed 's/,$//')" \
      "$(printf '%s ' "${ov[@]}" | sed 's/ $//')" >>"$PTS"
  done
  # Fits over a series. Eq. 7: free exponent, and the exponent the paper reads off (1/2 frictionless,
  # 1/4 frictional) held fixed, which is stable with few k_n points; for Fig. 7(b) also the chi2 profile over
  # the exponent (its 2-sigma interval is the check of alpha_f = 1/4). Eq. 9: A + B exp(-C phi_i).
  case ",$figs," in
    *,7a,*) emit_fit "$name" stiffness "" "${pkeys[@]}"; emit_fit "$name" stiffness "--fix-exponent 0.5" "${pkeys[@]}" ;;
    *,7b,*) emit_fit "$name" stiffness "" "${pkeys[@]}"; emit_fit "$name" stiffness "--fix-exponent 0.25" "${pkeys[@]}"
      emit_fit "$name" stiffness "--profile-exponent" "${pkeys[@]}" ;;
  esac
  case ",$figs," in *,9,*) emit_fit "$name" phi-initial "" "${pkeys[@]}" ;; esac
done

if [ ${#ALL_RUNS[@]} -eq 0 ]; then
  echo "plan: $PFILE: no series for the requested figures ($WANT_FIGS): the plan would have no run;" \
       "this profile's figures: $(tr ' ' '\n' <<<"$PROFILE_FIGS" | awk 'NF && !s[$0]++' | tr '\n' ' ' | sed 's/ $//')" >&2
  exit 2
fi
{
  echo "PLAN_RUNS := ${ALL_RUNS[*]}"
  echo "PLAN_POSTS := ${ALL_POSTS[*]}"
  echo "PLAN_MEASURES := ${ALL_MEAS[*]}"
  echo "PLAN_FITS := $(printf '%s\n' "${ALL_FITS[@]}" | sort -u | tr '\n' ' ')"
} >>"$MK"

# ---------------------------------------------------------------------------------------------- 3. write
# (only files that are missing or whose content changed: scenes, the scene cache, points' and fits' inputs, plan)
mkdir -p "$PLAN" "$RUNS/points" "$RUNS/fits" "$SCACHE"
set +f   # the staged files' names are hex hashes
for f in "$STAGE"/scenes/*; do
  [ -e "$f" ] || continue
  sha=${f##*/}; mkdir -p "$RUNS/$sha"
  [ -f "$RUNS/$sha/scene.toml" ] || put "$RUNS/$sha/scene.toml" <"$f"
done
for f in "$STAGE"/cache/*; do [ -e "$f" ] && cp -f "$f" "$SCACHE/${f##*/}"; done
for f in "$STAGE"/points/* "$STAGE"/fits/*; do
  [ -e "$f" ] || continue
  d=$RUNS/${f#"$STAGE"/}; mkdir -p "$d"; put "$d/inputs" <"$f"
done
put "$PLAN/points.tsv" <"$PTS"
put "$PLAN/fits.tsv" <"$FITS"
put "$PLAN/plan.mk" <"$MK"
echo "plan: $PROFILE: ${#ALL_RUNS[@]} runs, ${#ALL_MEAS[@]} points, $(wc -l <"$PLAN/fits.tsv") series fits -> $PLAN/plan.mk" >&2
