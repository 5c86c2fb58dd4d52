# Fig. 7: z against k_n for phi_i = 0.13. (a) frictionless, with the Eq. 7 fit z = z_inf + a k_n^(-alpha_n)
# (free exponent) and the isostatic z = 6; (b) [mu, eps] = [0.5, 0.88], [0.5, 0.50], [0.5, 0.26], [10, 0.26]
# with Eq. 7 fits with the exponent held at 1/4 (the paper's frictional reading).
wide = 1
load "figures/style.gp"
# ---- (a)
fa = data."/kn_mu0_e0.88.dat"
ffa = data."/kn_mu0_e0.88.stiffness.dat"
fixed = 0
if (!has(ffa)) { ffa = data."/kn_mu0_e0.88.stiffness_fixed.dat"; fixed = 1 }
zi = NaN; aa = NaN; an = NaN
if (has(ffa)) {
  stats ffa u 1 nooutput; zi = STATS_max
  stats ffa u 3 nooutput; aa = STATS_max
  stats ffa u 5 nooutput; an = STATS_max
}
zpaper = paper_zinf_mu0
sets = "kn_mu0.5_e0.88 kn_mu0.5_e0.50 kn_mu0.5_e0.26 kn_mu10_e0.26"
labs = "[0.5,0.88] [0.5,0.50] [0.5,0.26] [10,0.26]"
# the paper's held exponent of each set (targets eq7_frictional_exponent_*), drawn when its fit reports none
tids = "mu0p5_e0p88 mu0p5_e0p50 mu0p5_e0p26 mu10_e0p26"
array Z[4]; array A[4]; array N[4]
do for [i=1:4] {
  Z[i] = NaN; A[i] = NaN; N[i] = value("paper_eq7_frictional_exponent_".word(tids,i))
  ff = data."/".word(sets,i).".stiffness_fixed.dat"
  if (has(ff)) {
    stats ff u 1 nooutput; Z[i] = STATS_max
    stats ff u 3 nooutput; A[i] = STATS_max
    stats ff u 5 nooutput; N[i] = STATS_max
  }
}
set multiplot layout 1,2
set logscale x
set format x "10^{%L}"
set xlabel "k_n  [mg/d]"
set ylabel "z"
set xrange [*:*]
set samples 300
set title "(a) μ = 0, ε = 0.88"
set key top right
if (has(fa)) {
  set xrange [*:*]; unset logscale x
  stats fa u 1 nooutput; xmin = STATS_min / 3; xmax = STATS_max * 30
  set logscale x
  set xrange [xmin:xmax]
  set yrange [5.95:*]
  plot fa u 1:2:3 w yerrorbars lt 1 t "this work", \
    zi + aa * x**(-an) w l lt 1 t sprintf("Eq. 7: z_∞ = %.3f, α_n = %.3f%s", zi, an, fixed ? " (held)" : ""), \
    paper_isostatic_frictionless w l ls 102 t sprintf("z = %g", paper_isostatic_frictionless), \
    zpaper w l ls 100 t sprintf("paper: z_∞ = %.2f ± %.2f, α_n = %.3f", zpaper, paper_zinf_mu0_err, paper_alphan_mu0)
} else {
  set xrange [1e5:1e10]
  plot paper_isostatic_frictionless w l ls 102 t sprintf("z = %g", paper_isostatic_frictionless), \
    zpaper w l ls 100 t "paper z_∞ (no data)"
}
# ---- (b)
set title "(b) frictional"
set key top right font ",9"
set yrange [*:*]
anyb = 0
do for [i=1:4] { if (has(data."/".word(sets,i).".dat")) { anyb = 1 } }
if (anyb) {
  plot for [i=1:4] (has(data."/".word(sets,i).".dat") ? data."/".word(sets,i).".dat" : "/dev/null") \
         u 1:2:3 w yerrorbars lt i t "[μ, ε] = ".word(labs,i), \
       for [i=1:4] Z[i] + A[i] * x**(-N[i]) w l lt i t sprintf("z_∞ = %.2f (k_n^{-%g})", Z[i], N[i]), \
       paper_isostatic_frictional w l ls 102 t sprintf("z = %g", paper_isostatic_frictional)
} else {
  plot paper_isostatic_frictional w l ls 102 t sprintf("z = %g (no data)", paper_isostatic_frictional)
}
unset multiplot
