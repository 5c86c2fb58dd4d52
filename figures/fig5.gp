# Fig. 5: g(r) for several mu (k_n = 2e5 mg/d, eps = 0.88); inset: the split second peak at sqrt(3) d and 2 d.
load "figures/style.gp"
f = data."/mu_e0.88.gr.dat"
set multiplot
set xlabel "r/d"
set ylabel "g(r)"
set xrange [0.9:4.0]
set yrange [0:*]
set key top right
set arrow from sqrt(3), graph 0 to sqrt(3), graph 1 nohead ls 101
set arrow from 2, graph 0 to 2, graph 1 nohead ls 101
if (has(f)) { plot for [i=0:*] f index i u 1:2 w l t columnheader(1) } else { @nodata }
# inset
unset arrow
set origin 0.42, 0.38
set size 0.42, 0.45
set xrange [1.5:2.3]
set yrange [0:*]
set xlabel "r/d" font ",9"
set ylabel "g(r)" font ",9" offset 2
set xtics 0.2 font ",8"
set ytics font ",8"
unset key
set object 1 rect from graph 0, graph 0 to graph 1, graph 1 fc rgb "white" behind
set arrow from sqrt(3), graph 0 to sqrt(3), graph 1 nohead ls 101
set arrow from 2, graph 0 to 2, graph 1 nohead ls 101
set label "√3" at sqrt(3), graph 1.05 center font ",8"
set label "2" at 2, graph 1.05 center font ",8"
if (has(f)) { plot for [i=0:*] f index i u 1:2 w l }
unset multiplot
