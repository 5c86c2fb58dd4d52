#!/bin/sh
# draw.sh NAME OUTDIR -- runs figures/NAME.gp twice (pngcairo, pdfcairo) on the tables in OUTDIR/data.
set -eu
name=$1 out=$2
# A figure drawn from no table at all would be blank and look like a result.
ls "$out/data"/*.dat >/dev/null 2>&1 || { echo "[draw] $name FAILED: no tables in $out/data (run pipeline/tables.sh first)" >&2; exit 1; }
for t in png pdf; do
  gnuplot -e "data='$out/data'; outfile='$out/$name.$t.tmp'; term='$t'" "figures/$name.gp" 2>"$out/$name.$t.log" || {
    echo "[draw] $name.$t FAILED:" >&2; cat "$out/$name.$t.log" >&2; rm -f "$out/$name.$t.tmp"; exit 1; }
  mv -f "$out/$name.$t.tmp" "$out/$name.$t"
  grep -v -e 'bad data on line' -e 'Skipping data file with no valid points' -e '^ *$' "$out/$name.$t.log" | grep -q . || rm -f "$out/$name.$t.log"
done
echo "[draw] $out/$name.png $out/$name.pdf"
