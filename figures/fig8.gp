# Fig. 8: P(zeta), zeta = F_t/(mu F_n), normalised by its maximum, for several mu (eps = 0.88).
load "figures/style.gp"
set xlabel "ζ = F_t / μF_n"
set ylabel "P(ζ) / max P"
set xrange [0:1.02]
set yrange [0:1.1]
set key top right
f = data."/mu_e0.88.zeta.dat"
if (has(f)) { plot for [i=0:*] f index i u 1:2 w l t columnheader(1) } else { @nodata }
