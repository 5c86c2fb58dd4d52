# Convergence during settling of the lowest-seed run of each point of one series (tables.sh picks mu_e0.88 when
# present), so a user sees when a run has stopped changing. Three panels against time:
#   z: bulk z of every stored frame (points + lines, `measure --series`, convergence_bulk.dat) and
#      z_global = 2 x (touching pairs) / N (thin lines, /observables, convergence.dat), same colour per point;
#   phi: bulk phi of every stored frame;
#   KE: mean KE per grain (/observables).
# Runs that store only their first and last frame (run.frame_every = 0) have no bulk points: the z panel then
# shows z_global alone and the phi panel says so.
wide = 1
load "figures/style.gp"
set datafile missing NaN
f = data."/convergence.dat"
fb = data."/convergence_bulk.dat"
hb = has(fb)
set multiplot layout 1,3
set xlabel "t  [√(d/g)]"
set ylabel "z"
set key bottom right font ",9"
if (has(f)) {
  if (hb) {
    plot for [i=0:*] f index i u 1:2 w l lw 1 t columnheader(1), \
         for [i=0:*] fb index i u 1:2:($6 + 1) w lp pt 7 ps 0.5 lc variable notitle, \
         NaN w l lw 1 lc rgb "black" t "2×contacts/N", NaN w lp pt 7 ps 0.5 lc rgb "black" t "bulk z (frames)"
  } else {
    set ylabel "2 × contacts / N"
    plot for [i=0:*] f index i u 1:2 w l t columnheader(1)
  }
} else { @nodata }
unset label 99
set ylabel "φ_{bulk}"
unset key
if (hb) {
  plot for [i=0:*] fb index i u 1:3:($6 + 1) w lp pt 7 ps 0.5 lc variable notitle
} else {
  set label 99 "no stored frames (run.frame_every = 0)" at graph 0.5, 0.5 center noenhanced
  set xrange [0:1]; set yrange [0:1]; plot -1 notitle
  set xrange [*:*]; set yrange [*:*]; unset label 99
}
set logscale y
set format y "10^{%L}"
set ylabel "KE per grain  [mgd]"
set key top right box opaque font ",9"
if (has(f)) { plot for [i=0:*] f index i u 1:($3 > 0 ? $3 : NaN) w l t columnheader(1) } else { @nodata }
unset multiplot
