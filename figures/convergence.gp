# Convergence during settling: z_global = 2 x (touching pairs) / N and the mean KE per grain against time
# for the first run of each point of one series (tables.sh picks mu_e0.88 when present), so a user sees
# when a run has stopped changing.
wide = 1
load "figures/style.gp"
f = data."/convergence.dat"
set multiplot layout 1,2
set xlabel "t  [√(d/g)]"
set ylabel "2 × contacts / N"
set key bottom right font ",9"
if (has(f)) { plot for [i=0:*] f index i u 1:2 w l t columnheader(1) } else { @nodata }
set logscale y
set format y "10^{%L}"
set ylabel "KE per grain  [mgd]"
set key top right font ",9"
if (has(f)) { plot for [i=0:*] f index i u 1:($3 > 0 ? $3 : NaN) w l t columnheader(1) } else { @nodata }
unset multiplot
