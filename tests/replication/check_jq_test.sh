#!/usr/bin/env bash
# check_jq_test.sh ROOT -- grades hand-made bundles with pipeline/check.jq and compares the verdicts with the
# ones worked out by hand. Covers the rdf_all test (the Eq. 6 exponent at every point of a k_n sweep): a point
# beyond the bar fails the claim even when the others pass, a point below xmin is ignored, a missing fit is
# MISSING, and the k-sigma form uses each point's own error bar.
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
grade() {  # grade ID POINT... -> verdict
  local id=$1
  shift
  { echo '{"points": ['; local sep=""; for p in "$@"; do echo "$sep$p"; sep=","; done; echo '], "fits": []}'; } >"$tmp/b.json"
  jq -n --slurpfile T0 "$tmp/targets.json" --slurpfile B0 "$tmp/b.json" --arg P p -f "$ROOT/pipeline/check.jq" \
    | jq -r --arg id "$id" '.[] | select(.id == $id) | .verdict'
}
fail=0
expect() {  # expect WANT GOT WHAT
  if [ "$1" = "$2" ]; then echo "ok   $3: $2"; else echo "FAIL $3: expected $1, got $2"; fail=1; fi
}
# all three within 0.10 of 0.52; the soft point (x < xmin) far off is not part of the claim
expect PASS "$(grade t_abs "$(point 2e4 0.20 0.03)" "$(point 2e5 0.45 0.03)" "$(point 6e5 0.61 0.03)" "$(point 2e6 0.55 0.03)")" \
  "every point within 0.10"
# one point 0.101 off
expect FAIL "$(grade t_abs "$(point 2e5 0.52 0.03)" "$(point 6e5 0.621 0.03)" "$(point 2e6 0.55 0.03)")" \
  "one point 0.101 off"
# a missing fit at one k_n
expect MISSING "$(grade t_abs "$(point 2e5 0.52 0.03)" "$(point 6e5 null 0)" "$(point 2e6 0.55 0.03)")" \
  "one fit missing"
# fewer than two points at or above xmin
expect MISSING "$(grade t_abs "$(point 2e4 0.52 0.03)" "$(point 2e5 0.52 0.03)")" "one point above xmin"
# 2 sigma with each point's own error: 0.60 ± 0.05 passes (0.08 <= 0.10), 0.60 ± 0.03 fails (0.08 > 0.06)
expect PASS "$(grade t_sigma "$(point 2e5 0.60 0.05)" "$(point 2e6 0.50 0.02)")" "2 sigma, wide bar"
expect FAIL "$(grade t_sigma "$(point 2e5 0.60 0.03)" "$(point 2e6 0.50 0.02)")" "2 sigma, narrow bar"
exit $fail
