# Fig. 9: phi_f and z against the initial packing fraction phi_i (k_n = 2e5 mg/d, eps = 0.88, mu = 0.5),
# with the Eq. 9 fit phi_f = A + B exp(-C phi_i) of this work and the paper's curve (targets.json .curves.eq9).
wide = 1
load "figures/style.gp"
set multiplot layout 1,2
f = data."/phii_mu0.5_e0.88.dat"
ff = data."/phii_mu0.5_e0.88.phii_fit.dat"
fp = data."/paper_fig9.dat"
A = NaN; B = NaN; C = NaN
if (has(ff)) {
  stats ff u 1 nooutput; A = STATS_max
  stats ff u 3 nooutput; B = STATS_max
  stats ff u 5 nooutput; C = STATS_max
}
paper(x) = paper_eq9_A + paper_eq9_B * exp(-paper_eq9_C * x)
set xrange [0:0.32]
set xlabel "φ_i"
set ylabel "φ_f"
set key top right
set yrange [0.57:0.65]
fitlabel = (A == A) ? sprintf("Eq. 9 fit: %.4f + %.4f exp(−%.2f φ_i)", A, B, C) : "Eq. 9 fit: not available (see REPORT)"
plot (has(f) ? f : "/dev/null") u 1:4:5 w yerrorbars lt 1 t "this work", \
  A + B * exp(-C * x) w l lt 1 t fitlabel, \
  paper(x) w l ls 100 t sprintf("paper: %.4f + %.4f exp(−%.1f φ_i)", paper_eq9_A, paper_eq9_B, paper_eq9_C), \
  (has(fp) ? fp : "/dev/null") u 1:2 w p ls 100 notitle
set ylabel "z"
set yrange [*:*]
fz = data."/paper_fig9z.dat"
plot (has(f) ? f : "/dev/null") u 1:2:3 w yerrorlines lt 2 t "this work", \
  (has(fz) ? fz : "/dev/null") u 1:2 w p ls 100 t paper_label_fig9z
unset multiplot
