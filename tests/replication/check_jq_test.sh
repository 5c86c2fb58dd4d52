#!/usr/bin/env bash
# check_jq_test.sh ROOT -- grades hand-made bundles with pipeline/check.jq and compares the verdicts with the
# ones worked out by hand. Covers the rdf_all test (the Eq. 6 exponent at every point of a k_n sweep): a point
# beyond the bar fails the claim even when the others pass, a point below xmin is ignored, a missing fit is
# MISSING, and the k-sigma form uses each point's own error bar; plateau_differs (two series' mu >= xmin levels),
# eq8_fails (an interval open at the grid edge counts as open) and z_phii_limit (a straight line evaluated at the
# fixed point of an Eq. 9 fit); rdf_window_info (the Eq. 6 exponent in a second window, INFO only); gr_split_peak
# (a peak found away from its position fails), gr_peaks_weaken (errors are measure's g_err, not made from a pair
# count), pz_shift (a histogram that does not move fails), a series claim with a point not measured (MISSING), and
# fits_differ (every pair of one fit parameter over several series more than k sigma apart).
set -euo pipefail
ROOT=${1:?usage: check_jq_test.sh ROOT}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

cat >"$tmp/targets.json" <<'EOF'
{"targets": [
  {"id": "t_abs", "published": 0.52, "test": {"type": "rdf_all", "series": "kn", "xmin": 2e5},
   "tolerance": {"p": 0.10}},
  {"id": "t_sigma", "published": 0.52, "test": {"type": "rdf_all", "series": "kn", "xmin": 2e5},
   "tolerance": {"p": {"nsigma": 2}}}
]}
EOF
point() {  # point X ALPHA ERR  (ALPHA = null: no fit)
  if [ "$2" = null ]; then
    echo "{\"series\": \"kn\", \"x\": $1, \"runs\": [], \"measure\": {}, \"rdf\": null}"
  else
    echo "{\"series\": \"kn\", \"x\": $1, \"runs\": [], \"measure\": {}, \"rdf\": {\"parameters\": {\"alpha\": $2}, \"errors\": {\"alpha\": $3}}}"
  fi
}
grade() {  # grade ID POINTS_JSON [FITS_JSON] -> "VERDICT MEASURED" of target ID in $tmp/targets.json
  echo "{\"points\": [$2], \"fits\": [${3:-}]}" >"$tmp/b.json"
  jq -n --slurpfile T0 "$tmp/targets.json" --slurpfile B0 "$tmp/b.json" --arg P p -f "$ROOT/pipeline/check.jq" \
    | jq -r --arg id "$1" '.[] | select(.id == $id) | .verdict + " " + (.measured | tostring)'
}
verdict() { grade "$@" | cut -d' ' -f1; }
joined() { local IFS=,; echo "$*"; }  # joined JSON... -> one comma-separated list
fail=0
expect() {  # expect WANT GOT WHAT
  if [ "$1" = "$2" ]; then echo "ok   $3: $2"; else echo "FAIL $3: expected $1, got $2"; fail=1; fi
}
# all three within 0.10 of 0.52; the soft point (x < xmin) far off is not part of the claim
expect PASS "$(verdict t_abs "$(joined "$(point 2e4 0.20 0.03)" "$(point 2e5 0.45 0.03)" "$(point 6e5 0.61 0.03)" "$(point 2e6 0.55 0.03)")")" \
  "every point within 0.10"
# one point 0.101 off
expect FAIL "$(verdict t_abs "$(joined "$(point 2e5 0.52 0.03)" "$(point 6e5 0.621 0.03)" "$(point 2e6 0.55 0.03)")")" \
  "one point 0.101 off"
# a missing fit at one k_n
expect MISSING "$(verdict t_abs "$(joined "$(point 2e5 0.52 0.03)" "$(point 6e5 null 0)" "$(point 2e6 0.55 0.03)")")" \
  "one fit missing"
# fewer than two points at or above xmin
expect MISSING "$(verdict t_abs "$(joined "$(point 2e4 0.52 0.03)" "$(point 2e5 0.52 0.03)")")" "one point above xmin"
# 2 sigma with each point's own error: 0.60 ± 0.05 passes (0.08 <= 0.10), 0.60 ± 0.03 fails (0.08 > 0.06)
expect PASS "$(verdict t_sigma "$(joined "$(point 2e5 0.60 0.05)" "$(point 2e6 0.50 0.02)")")" "2 sigma, wide bar"
expect FAIL "$(verdict t_sigma "$(joined "$(point 2e5 0.60 0.03)" "$(point 2e6 0.50 0.02)")")" "2 sigma, narrow bar"

# ---- plateau_differs, eq8_fails, z_phii_limit --------------------------------------------------------------------
cat >"$tmp/targets.json" <<'EOF2'
{"targets": [
  {"id": "t_diff", "test": {"type": "plateau_differs", "series_a": "a", "series_b": "b", "field": "z", "err": "z_err", "xmin": 1},
   "tolerance": {"p": {"nsigma": 2}}},
  {"id": "t_eq8f", "test": {"type": "eq8_fails", "rdf_series": "mu", "rdf_x": 0.5, "fit_series": "kn"},
   "tolerance": {"p": {"nsigma": 2}}},
  {"id": "t_lim", "test": {"type": "z_phii_limit", "series": "phii", "bound": 4}, "tolerance": {"p": {"nsigma": 2}}}
]}
EOF2
zpt() {  # zpt SERIES X Z ZERR
  echo "{\"series\": \"$1\", \"x\": $2, \"runs\": [], \"measure\": {\"z\": $3, \"z_err\": $4}, \"rdf\": null}"
}
# levels 4.80 ± 0.01/sqrt(2) and 4.70 ± 0.01/sqrt(2) (x = 0.5 ignored): 0.10 apart = 10 sigma; 4.80 vs 4.79: 1 sigma
# (a point at x = 0.5 < xmin far off must not count)
expect PASS "$(verdict t_diff "$(zpt a 0.5 5.5 0.01),$(zpt a 1 4.8 0.01),$(zpt a 10 4.8 0.01),$(zpt b 1 4.7 0.01),$(zpt b 10 4.7 0.01)" "")" \
  "levels 10 sigma apart"
expect FAIL "$(verdict t_diff "$(zpt a 0.5 6.0 0.01),$(zpt a 1 4.8 0.01),$(zpt a 10 4.8 0.01),$(zpt b 1 4.79 0.01),$(zpt b 10 4.79 0.01)" "")" \
  "levels 1 sigma apart"
rdf() { echo "{\"series\": \"mu\", \"x\": 0.5, \"runs\": [], \"measure\": {}, \"rdf\": {\"parameters\": {\"alpha\": $1}, \"errors\": {\"alpha\": $2}}}"; }
prof() {  # prof LO HI LO_EDGE HI_EDGE
  echo "{\"series\": \"kn\", \"kind\": \"stiffness\", \"opts\": \"--profile-exponent\", \"fit\": {\"parameters\": {\"alpha_n\": 0.25}, \"interval\": {\"alpha_n_lo\": $1, \"alpha_n_hi\": $2, \"lo_at_grid_edge\": $3, \"hi_at_grid_edge\": $4, \"nsigma\": 2}}}"
}
# 1 - alpha = 0.40 ± 0.02: [0.30, 0.35] vs 0.36 .. 0.44 do not overlap: PASS; [0.30, 0.37] overlaps: FAIL;
# an interval open below (lo at the grid edge; its nominal lo 0.45 must be ignored) up to 0.79 contains it: FAIL
expect PASS "$(verdict t_eq8f "$(rdf 0.60 0.02)" "$(prof 0.30 0.35 false false)")" "Eq. 8 violated"
expect FAIL "$(verdict t_eq8f "$(rdf 0.60 0.02)" "$(prof 0.30 0.37 false false)")" "intervals touch"
expect FAIL "$(verdict t_eq8f "$(rdf 0.60 0.02)" "$(prof 0.45 0.79 true false)")" "open interval"
# z = 5 - 2 phi_i exactly; Eq. 9 fit A = 0.5, B = 0, C = 1 puts phi_i = phi_f at 0.5, so z there = 4.0 (FAIL at
# bound 4); with z = 5.2 - 2 phi_i it is 4.2 with a tiny error (PASS)
e9() { echo "{\"series\": \"phii\", \"kind\": \"phi-initial\", \"opts\": \"\", \"fit\": {\"parameters\": {\"A\": 0.5, \"B\": 0, \"C\": 1}}}"; }
lin() {  # lin C: points of z = C - 2 phi_i at phi_i = 0.02, 0.13, 0.3
  local c=$1 x sep=""
  for x in 0.02 0.13 0.3; do printf '%s%s' "$sep" "$(zpt phii $x "$(awk -v c="$c" -v x="$x" 'BEGIN { printf "%.12g", c - 2 * x }')" 0.001)"; sep=","; done
}
expect FAIL "$(verdict t_lim "$(lin 5)" "$(e9)")" "limit exactly at 4"
got=$(grade t_lim "$(lin 5.2)" "$(e9)")
expect PASS "${got%% *}" "limit at 4.2"
expect 4.2 "$(printf '%.6f' "${got#* }" | sed 's/0*$//')" "limit value"

# ---- rdf_window_info (reported, never graded) -------------------------------------------------------------------
cat >"$tmp/targets.json" <<'EOF3'
{"targets": [{"id": "t_win", "published": 0.52, "test": {"type": "rdf_window_info", "series": "mu", "x": 0, "reason": "r"}}]}
EOF3
wpt() {  # wpt X ALPHA_DEFAULT ALPHA_WIDE  (ALPHA_WIDE = null: no second-window fit)
  local w=null
  [ "$3" = null ] || w="{\"parameters\": {\"alpha\": $3}, \"errors\": {\"alpha\": 0.01}, \"range\": {\"min\": 0.001, \"max\": 0.1}}"
  echo "{\"series\": \"mu\", \"x\": $1, \"runs\": [], \"measure\": {}, \"rdf\": {\"parameters\": {\"alpha\": $2}, \"errors\": {\"alpha\": 0.03}}, \"rdf_wide\": $w}"
}
# INFO whatever the values (0.25 is far from 0.52: still not a FAIL), measured = the second window's alpha at x = 0
expect "INFO 0.45" "$(grade t_win "$(wpt 0 0.25 0.45),$(wpt 0.5 0.60 0.55)")" "second window reported at x = 0"
expect MISSING "$(verdict t_win "$(wpt 0 0.25 null),$(wpt 0.5 0.60 null)")" "no second-window fit"
# ---- gr_split_peak, gr_peaks_weaken (g(r) errors from measure's g_err), pz_shift ----------------------------------
cat >"$tmp/targets.json" <<'EOF4'
{"targets": [
  {"id": "t_split", "test": {"type": "gr_split_peak", "series": "mu", "x": 0, "peaks": [1.7320508, 2.0], "dr": 0.05},
   "tolerance": {"p": {"nsigma": 2}}},
  {"id": "t_weaken", "test": {"type": "gr_peaks_weaken", "series": "mu", "peaks": [1.7320508, 2.0], "dr": 0.05},
   "tolerance": {"p": {"nsigma": 2}}},
  {"id": "t_shift", "test": {"type": "pz_shift", "series": "mu"}, "tolerance": {"p": {"nsigma": 2}}}
]}
EOF4
# grpt X P1 G1 P2 G2 ERR: g(r) on r = 1.50, 1.52, ... 2.30 at 1, with g = G1 at r = P1, G2 at r = P2 and 0.9 at 1.86;
# every bin's g_err = ERR; n_bulk is huge, so an error made from the pair count instead of g_err would be ~0
grpt() {
  jq -nc --argjson x "$1" --argjson p1 "$2" --argjson g1 "$3" --argjson p2 "$4" --argjson g2 "$5" --argjson e "$6" '
    [range(0; 41) | 1.5 + 0.02 * . | (. * 100 | round) / 100] as $r
    | {series: "mu", x: $x, runs: [], rdf: null,
       measure: {n_bulk: 1e12, phi: 0.64, gr_linear: {r: $r,
         g: [$r[] | if . == $p1 then $g1 elif . == $p2 then $g2 elif . == 1.86 then 0.9 else 1 end],
         g_err: [$r[] | $e]}}}'
}
expect PASS "$(verdict t_split "$(grpt 0 1.74 1.6 2.02 1.9 0.05)")" "split peak at 1.74 and 2.02"
# the first peak at 1.64 is 0.09 from sqrt(3): the position test must fail it (it used to look only within 0.05)
expect FAIL "$(verdict t_split "$(grpt 0 1.64 1.6 2.02 1.9 0.05)")" "first peak 0.09 d off"
# the sqrt(3) peak rises 1.50 -> 1.56: 2.1 sigma with g_err = 0.02, 1.4 sigma with g_err = 0.03
expect FAIL "$(verdict t_weaken "$(grpt 0 1.74 1.50 2.02 1.9 0.02),$(grpt 1 1.74 1.56 2.02 1.8 0.02)")" "rise of 2.1 sigma"
expect PASS "$(verdict t_weaken "$(grpt 0 1.74 1.50 2.02 1.9 0.03),$(grpt 1 1.74 1.56 2.02 1.8 0.03)")" "rise of 1.4 sigma"
# pzpt X P3 P4 P5 P6 P7 ERR: P(z_i) on z = 3..7
pzpt() { echo "{\"series\": \"mu\", \"x\": $1, \"runs\": [], \"rdf\": null, \"measure\": {\"pz\": {\"z\": [3,4,5,6,7], \"p\": [$2,$3,$4,$5,$6], \"p_err\": [$7,$7,$7,$7,$7]}}}"; }
# the same histogram shifted down by one contact: PASS; the same histogram at both ends (no shift): FAIL
expect PASS "$(verdict t_shift "$(pzpt 0 0 0.1 0.3 0.5 0.1 0.005),$(pzpt 1 0.1 0.3 0.5 0.1 0 0.005)")" "shift by one contact"
expect FAIL "$(verdict t_shift "$(pzpt 0 0 0.1 0.3 0.5 0.1 0.005),$(pzpt 1 0 0.1 0.3 0.5 0.1 0.005)")" "no shift"
# ---- a series claim with a point not measured yet is MISSING, not a verdict on the rest ----------------------------
cat >"$tmp/targets.json" <<'EOF5'
{"targets": [{"id": "t_mono", "test": {"type": "monotonic", "series": "a", "field": "z", "err": "z_err"},
  "tolerance": {"p": {"nsigma": 2}}},
 {"id": "t_plat", "test": {"type": "plateau", "series": "a", "field": "z", "err": "z_err", "xmin": 1},
  "tolerance": {"p": {"nsigma": 2}}},
 {"id": "t_fitval", "published": 4.8, "test": {"type": "value", "from": "fit", "series": "a", "kind": "stiffness",
  "opts": "", "param": "z_inf"}, "tolerance": {"p": 0.5}}]}
EOF5
nopt() { echo "{\"series\": \"$1\", \"x\": $2, \"runs\": [], \"measure\": null, \"rdf\": null}"; }
expect PASS "$(verdict t_mono "$(zpt a 0 6.1 0.01),$(zpt a 1 5.0 0.01),$(zpt a 10 4.8 0.01)")" "falling series"
expect MISSING "$(verdict t_mono "$(zpt a 0 6.1 0.01),$(zpt a 1 5.0 0.01),$(nopt a 10)")" "one point not measured"
# a plateau over x >= 1 is graded with the unread x = 0 point missing, and MISSING with an x >= 1 one missing
expect PASS "$(verdict t_plat "$(nopt a 0),$(zpt a 1 4.8 0.01),$(zpt a 10 4.8 0.01)")" "unread point missing"
expect MISSING "$(verdict t_plat "$(zpt a 0 6.1 0.01),$(zpt a 1 4.8 0.01),$(nopt a 10)")" "plateau point missing"
# a number from a fit over a series with a point missing (a fit of the measured ones: a sweep in progress)
zfit='{"series": "a", "kind": "stiffness", "opts": "", "fit": {"parameters": {"z_inf": 4.8}, "errors": {"z_inf": 0.01}}}'
expect PASS "$(verdict t_fitval "$(zpt a 1 4.8 0.01),$(zpt a 10 4.8 0.01)" "$zfit")" "fit value, all measured"
expect MISSING "$(verdict t_fitval "$(zpt a 1 4.8 0.01),$(nopt a 10)" "$zfit")" "fit value, a point missing"

# ---- fits_differ: one parameter of one fit over several series, every pair more than k sigma apart ----------------
cat >"$tmp/targets.json" <<'EOF6'
{"targets": [{"id": "t_fd", "test": {"type": "fits_differ", "series": ["a", "b", "c"], "kind": "stiffness",
  "opts": "--fix-exponent 0.25", "param": "z_inf"}, "tolerance": {"p": {"nsigma": 2}}}]}
EOF6
zf() { echo "{\"series\": \"$1\", \"kind\": \"stiffness\", \"opts\": \"--fix-exponent 0.25\", \"fit\": {\"parameters\": {\"z_inf\": $2}, \"errors\": {\"z_inf\": $3}}}"; }
three="$(zpt a 1 4.8 0.01),$(zpt b 1 4.6 0.01),$(zpt c 1 4.5 0.01)"
# 4.8, 4.6, 4.5 +- 0.01: the closest pair (b, c) 7.1 sigma apart
expect "PASS 0.100" "$(grade t_fd "$three" "$(zf a 4.8 0.01),$(zf b 4.6 0.01),$(zf c 4.5 0.01)" | awk '{printf "%s %.3f", $1, $2}')" \
  "three limits apart (measured: the closest pair's difference)"
# a and c 0.02 apart with errors 0.01 (1.4 sigma): the far pairs must not hide the close one
expect FAIL "$(verdict t_fd "$three" "$(zf a 4.8 0.01),$(zf b 4.6 0.01),$(zf c 4.78 0.01)")" "two limits 1.4 sigma apart"
expect MISSING "$(verdict t_fd "$three" "$(zf a 4.8 0.01),$(zf b 4.6 0.01)")" "one fit not made"
expect MISSING "$(verdict t_fd "$(zpt a 1 4.8 0.01),$(zpt b 1 4.6 0.01),$(nopt c 1)" "$(zf a 4.8 0.01),$(zf b 4.6 0.01),$(zf c 4.5 0.01)")" \
  "a point of one series not measured"
exit $fail
