# Fig. 4: distribution P(z_i) of per-grain contact numbers in the bulk for several mu (eps = 0.88).
load "figures/style.gp"
set xlabel "z_i"
set ylabel "P(z_i)"
set xrange [-0.5:12.5]
set xtics 1
set yrange [0:*]
set key top left
f = data."/mu_e0.88.pz.dat"
if (has(f)) {
  plot for [i=0:*] f index i u 1:2:3 w yerrorlines t columnheader(1)
} else {
  @nodata
}
