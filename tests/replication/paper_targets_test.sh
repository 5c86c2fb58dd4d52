#!/usr/bin/env bash
# paper_targets_test.sh ROOT -- the paper's numbers have one source, paper_targets/targets.json:
#  1. each eq9_phii* target's published value is the file's Eq. 9 curve (.curves.eq9) at its phi_i, to 4 decimals;
#  2. each overlay point (.plot[].y) of a target with a numeric published value equals that value;
#  3. pipeline/paper_gp.jq turns the file into gnuplot variables that gnuplot loads, each name defined once (ids
#     are sanitised, "." -> "p": mu0.5 and mu0p5 would collide, and gnuplot would keep the last quietly), and every
#     paper_* variable a figure script names is defined there (a renamed target id or curve key would otherwise
#     break that figure); an overlay point without a label is accepted, as tables.sh's paper_fig*.dat accept it.
set -euo pipefail
ROOT=${1:?usage: paper_targets_test.sh ROOT}
T=$ROOT/paper_targets/targets.json
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

bad=$(jq -r '.curves.eq9 as $c | [.targets[] | select(.test.type == "eq9")] as $e
  | if ($e | length) == 0 then "no eq9 targets" else
      ($e[] | (($c.A + $c.B * ((-$c.C * .test.at) | exp)) * 1e4 | round / 1e4) as $v
       | select(.published != $v) | "\(.id): published \(.published), the curve gives \($v)") end' "$T")
if [ -n "$bad" ]; then echo "FAIL eq9 curve: $bad"; fail=1; else echo "ok   eq9 targets on the file's Eq. 9 curve"; fi

bad=$(jq -r '.targets[] | select(.published | type == "number") | .id as $id | .published as $p
  | .plot[]? | select(.y != $p) | "\($id): plot y \(.y) against published \($p)"' "$T")
if [ -n "$bad" ]; then echo "FAIL overlay points: $bad"; fail=1; else echo "ok   overlay points equal the published values"; fi

jq -r -f "$ROOT/pipeline/paper_gp.jq" "$T" >"$tmp/paper.gp"
if ! gnuplot -e "load '$tmp/paper.gp'" 2>"$tmp/gp.err"; then
  echo "FAIL gnuplot cannot load paper.gp: $(cat "$tmp/gp.err")"; fail=1
fi
dups=$(grep -o '^[A-Za-z0-9_]* =' "$tmp/paper.gp" | sort | uniq -d | tr -d ' =' | tr '\n' ' ')
if [ -n "$dups" ]; then echo "FAIL names defined twice in paper.gp: $dups"; fail=1; else echo "ok   every paper.gp name defined once"; fi
jq '.targets[0].plot = [{"figure": "figX", "x": 1, "y": 2}]' "$T" >"$tmp/nolabel.json"
if ! jq -r -f "$ROOT/pipeline/paper_gp.jq" "$tmp/nolabel.json" >/dev/null 2>"$tmp/jq.err"; then
  echo "FAIL paper_gp.jq on an overlay point without a label: $(cat "$tmp/jq.err")"; fail=1
fi
# Variables, not file names (paper_fig2.dat, paper_targets/): outside comments, not followed by "." or "/".
# A name followed by a quote is a prefix the script completes at run time (value("paper_..._".word(...))): some
# variable must start with it.
used=$(grep -hv '^[[:space:]]*#' "$ROOT"/figures/*.gp | grep -oP 'paper_\w+(?![\w./"])' | sort -u)
prefixes=$(grep -hv '^[[:space:]]*#' "$ROOT"/figures/*.gp | grep -oP 'paper_\w+(?=")' | sort -u)
for v in $prefixes; do
  grep -q "^${v}[A-Za-z0-9_]* = " "$tmp/paper.gp" || { echo "FAIL no paper.gp name starts with $v (named by $(grep -l "$v" "$ROOT"/figures/*.gp | xargs -n1 basename | tr '\n' ' '))"; fail=1; }
done
[ -n "$used" ] || { echo "FAIL no figure script names a paper_* variable"; fail=1; }
for v in $used; do
  grep -q "^$v = " "$tmp/paper.gp" || { echo "FAIL $v (named by $(grep -l "$v" "$ROOT"/figures/*.gp | xargs -n1 basename | tr '\n' ' ')) is not in paper.gp"; fail=1; }
done
[ $fail = 0 ] && echo "ok   $(echo "$used" | wc -w) paper_* variables of the figure scripts defined"
exit $fail
