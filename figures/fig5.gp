# Fig. 5: g(r) for several mu (k_n = 2e5 mg/d, eps = 0.88); inset: the split second peak at sqrt(3) d and 2 d.
load "figures/style.gp"
f = data."/mu_e0.88.gr.dat"
set multiplot
set xlabel "r/d"
set ylabel "g(r)"
set xrange [0.9:4.0]
set yrange [0:*]
set key top right
# the split second peak's positions, from targets.json (gr_split_peak_mu0's overlay points)
p1 = paper_plot_fig5_x1; p2 = paper_plot_fig5_x2
set arrow from p1, graph 0 to p1, graph 1 nohead ls 101
set arrow from p2, graph 0 to p2, graph 1 nohead ls 101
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
set arrow from p1, graph 0 to p1, graph 1 nohead ls 101
set arrow from p2, graph 0 to p2, graph 1 nohead ls 101
set label (abs(p1 - sqrt(3)) < 1e-6 ? "√3" : sprintf("%g", p1)) at p1, graph 1.05 center font ",8"
set label sprintf("%g", p2) at p2, graph 1.05 center font ",8"
if (has(f)) { plot for [i=0:*] f index i u 1:2 w l }
unset multiplot
