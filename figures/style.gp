# Shared style of figures/figN.gp. Every script is run by pipeline/draw.sh as
#   gnuplot -e "data='figures/out/<profile>/data'; outfile='...png'; term='png'" figures/figN.gp
# and reads only the tables in `data` (made by pipeline/tables.sh from measure/fit JSON and
# paper_targets/targets.json). This work: colours, filled symbols, 1-sigma error bars.
# The paper: black, open symbols, dashed lines.
if (!exists("data")) data = "figures/out/reduced/data"
if (!exists("term")) term = "png"
if (!exists("wide")) wide = 0
# The paper's numbers (paper_<id>, paper_label_<figure>, paper_eq9_A, ...), written by pipeline/tables.sh from
# paper_targets/targets.json (pipeline/paper_gp.jq): no figure script repeats a published number. The error-vs-
# runtime figure (pipeline/evr.sh, its table as `datafile`) draws none.
if (!exists("datafile")) load data."/paper.gp"
if (term eq "pdf") {
  if (wide) { set terminal pdfcairo enhanced color font "Helvetica,9" size 8in,3.4in } \
  else      { set terminal pdfcairo enhanced color font "Helvetica,10" size 5in,3.6in }
} else {
  if (wide) { set terminal pngcairo enhanced font "Helvetica,11" size 1400,600 } \
  else      { set terminal pngcairo enhanced font "Helvetica,12" size 900,650 }
}
if (exists("outfile")) set output outfile
set encoding utf8
set key top right box opaque samplen 2 spacing 1.1 font ",10"
set border lw 1.2
set grid lc rgb "#dddddd"
set mxtics; set mytics
# this work: one colour per series or per point of a sweep
set linetype 1 lc rgb "#1f77b4" lw 2 pt 7 ps 1.1
set linetype 2 lc rgb "#d62728" lw 2 pt 5 ps 1.0
set linetype 3 lc rgb "#2ca02c" lw 2 pt 9 ps 1.2
set linetype 4 lc rgb "#9467bd" lw 2 pt 13 ps 1.2
set linetype 5 lc rgb "#ff7f0e" lw 2 pt 11 ps 1.2
set linetype 6 lc rgb "#8c564b" lw 2 pt 15 ps 1.1
set linetype 7 lc rgb "#e377c2" lw 2 pt 3 ps 1.1
set linetype 8 lc rgb "#17becf" lw 2 pt 1 ps 1.1
set linetype cycle 8
# the paper
set style line 100 lc rgb "black" lw 1.6 dt 2 pt 6 ps 1.8
set style line 101 lc rgb "black" lw 1.2 dt 3
set style line 102 lc rgb "#555555" lw 1.0 dt 4
# has(f): the table exists and holds at least one data line
has(f) = int(system(sprintf("grep -qs '^[-0-9.]' '%s' && echo 1 || echo 0", f)))
# x position of mu on the log axis of Figs. 2, 3: mu = 0 is drawn at 0.003 and labelled 0, below the smallest
# mu > 0 of any profile (0.01, full profile)
mux(m) = (m > 0 ? m : 0.003)
# @nodata: an empty panel that says so (a profile without the series of a figure)
nodata = "set label 99 'no data in this profile' at graph 0.5, 0.5 center; set xrange [0:1]; set yrange [0:1]; unset logscale; plot -1 notitle"
