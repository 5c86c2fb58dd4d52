#!/usr/bin/env bash
# evr.sh -- error against run time from the evr profile's measurements (make error-vs-runtime):
# figures/out/error_vs_runtime.{dat,md,png,pdf}. The .md table is appended to paper_targets/REPORT.md by
# pipeline/check.sh --report.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
RUNS=${RUNS:-runs}
PLAN=$RUNS/plan/evr
OUT=figures/out
mkdir -p "$OUT"
[ -f "$PLAN/points.tsv" ] || { echo "error-vs-runtime: no plan of the evr profile ($PLAN/points.tsv); run make error-vs-runtime" >&2; exit 2; }
# Written under this process's temporary names and renamed once complete: a failure leaves the previous files whole
# (and no header-only table for check.sh --report to append).
final_dat=$OUT/error_vs_runtime.dat final_md=$OUT/error_vs_runtime.md
dat=$final_dat.tmp.$$ md=$final_md.tmp.$$
trap 'rm -f "$dat" "$md" "$OUT"/error_vs_runtime.*.tmp.$$' EXIT
# The published values, from the anchor targets (ε = 0.88, k_n = 2e5, φ_i = 0.13, the evr points' scenes):
# {"0": {z, phi}, "0.5": {z, phi}} keyed by μ.
pub=$(jq -ce '[.targets[] | select(.id | IN("z_mu0_e0.88", "phi_mu0_e0.88", "z_mu0.5_e0.88", "phi_mu0.5_e0.88"))
  | {(.id): .published}] | add | {"0": {z: .["z_mu0_e0.88"], phi: .["phi_mu0_e0.88"]},
  "0.5": {z: .["z_mu0.5_e0.88"], phi: .["phi_mu0.5_e0.88"]}} | select([.[][] | numbers] | length == 4)' \
  paper_targets/targets.json) || { echo "error-vs-runtime: paper_targets/targets.json lacks a published z or phi_f at mu = 0 or 0.5" >&2; exit 2; }
# (written with at least 2 decimals for z and 3 for φ_f, as the paper writes them: 4.90, 0.640)
published=$(jq -r 'def dec($n): tostring | (split(".") + [""])[0:2] as [$i, $f]
    | "\($i).\($f + ("0" * ([$n - ($f | length), 0] | max)))";
  "μ = 0: z = \(.["0"].z | dec(2)), φ_f = \(.["0"].phi | dec(3)); μ = 0.5: z = \(.["0.5"].z | dec(2)), φ_f = \(.["0.5"].phi | dec(3))"' <<<"$pub")
echo "# series x N cell ke_stop cpu_s z z_err dz phi phi_err dphi mu   (published: $published)" >"$dat"
{
  echo "## Error against run time (\`make error-vs-runtime\`, one seed per point)"
  echo
  echo "Published: $published (ε = 0.88, k_n = 2e5, φ_i = 0.13)."
  echo "CPU s = settle wall_seconds × threads. Δ = |measured − published|."
  echo
  echo "| series | N | cell | ke_stop | CPU s | z ± err | Δz | φ_f ± err | Δφ_f |"
  echo "|---|---|---|---|---|---|---|---|---|"
} >"$md"
while IFS=$'\t' read -r S x key _ shas ov; do
  m=$RUNS/points/$key/measure.json
  [ -s "$m" ] || continue
  cpu=0
  for s in ${shas//,/ }; do
    [ -s "$RUNS/$s/run.json" ] && cpu=$(jq -r --argjson c "$cpu" '$c + .wall_seconds * .threads' "$RUNS/$s/run.json")
  done
  s1=${shas%%,*}
  n=$(sed -n 's/^n *= *//p' "$RUNS/$s1/scene.toml" | head -1)
  cell=$(sed -n 's/^cell *= *//p' "$RUNS/$s1/scene.toml" | head -1 | tr -d ' []' | sed 's/\.0//g; s/,/x/')
  ke=$(sed -n 's/^ke_stop *= *//p' "$RUNS/$s1/scene.toml" | head -1 | awk '{printf "%g", $1}')
  jq -r --arg S "$S" --arg x "$x" --arg n "$n" --arg cell "$cell" --arg ke "$ke" --argjson cpu "$cpu" --argjson pub "$pub" '
    ($pub[.params.mu | tostring] // error("no published value at mu = \(.params.mu)")) as $p
    | "\($S) \($x) \($n) \($cell) \($ke) \($cpu) \(.z) \(.z_err) \((.z - $p.z) | fabs) \(.phi) \(.phi_err) \((.phi - $p.phi) | fabs) \(.params.mu)"' "$m" >>"$dat"
  jq -r --arg S "$S" --arg n "$n" --arg cell "$cell" --arg ke "$ke" --argjson cpu "$cpu" --argjson pub "$pub" '
    def r($d): (pow(10; $d)) as $q | ((. * $q) | round) / $q;
    ($pub[.params.mu | tostring] // error("no published value at mu = \(.params.mu)")) as $p
    | "| \($S) | \($n) | \($cell) | \($ke) | \($cpu | round) | \(.z | r(3)) ± \(.z_err | r(3)) | \((.z - $p.z) | fabs | r(3)) | \(.phi | r(4)) ± \(.phi_err | r(4)) | \((.phi - $p.phi) | fabs | r(4)) |"' "$m" >>"$md"
done <"$PLAN/points.tsv"
if ! grep -q '^evr' "$dat"; then echo "error-vs-runtime: no measured evr point yet" >&2; exit 1; fi
for t in png pdf; do
  gnuplot -e "datafile='$dat'; outfile='$OUT/error_vs_runtime.$t.tmp.$$'; term='$t'" figures/error_vs_runtime.gp
done
for t in png pdf; do mv -f "$OUT/error_vs_runtime.$t.tmp.$$" "$OUT/error_vs_runtime.$t"; done
mv -f "$dat" "$final_dat"
mv -f "$md" "$final_md"
echo "error-vs-runtime: $final_dat, $final_md, $OUT/error_vs_runtime.png"
