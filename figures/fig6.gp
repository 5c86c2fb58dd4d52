# Fig. 6: g(r) against (r - d)/d, log-log, for mu = 0 and mu = 0.5 (eps = 0.88, k_n = 2e5), with the Eq. 6 fit
# g = prefactor ((r-d)/d)^(-alpha) over its window and a straight line of slope -1/2 (the paper's guide).
load "figures/style.gp"
set logscale xy
set format x "10^{%L}"
set format y "10^{%L}"
set xlabel "(r - d)/d"
set ylabel "g(r)"
set xrange [1e-7:1]
set key bottom left
# Eq. 6 fits of mu = 0 and mu = 0.5 (one-row tables of the rdf fits of those points)
f0 = data."/mu_e0.88.rdf_fit_0.dat"; f5 = data."/mu_e0.88.rdf_fit_0.5.dat"
a0 = NaN; p0 = NaN; a5 = NaN; p5 = NaN; lo0 = 1e-4; hi0 = 1e-2; lo5 = 1e-4; hi5 = 1e-2
if (has(f0)) {
  stats f0 u 2 nooutput; a0 = STATS_max
  stats f0 u 4 nooutput; p0 = STATS_max
  stats f0 u 6 nooutput; lo0 = STATS_max
  stats f0 u 7 nooutput; hi0 = STATS_max
}
if (has(f5)) {
  stats f5 u 2 nooutput; a5 = STATS_max
  stats f5 u 4 nooutput; p5 = STATS_max
  stats f5 u 6 nooutput; lo5 = STATS_max
  stats f5 u 7 nooutput; hi5 = STATS_max
}
fit0(x) = (x >= lo0 && x <= hi0) ? p0 * x**(-a0) : NaN
fit5(x) = (x >= lo5 && x <= hi5) ? p5 * x**(-a5) : NaN
guide(x) = (x >= 1e-6 && x <= 1e-1) ? 0.35 * x**paper_fig6_guide_slope : NaN
set samples 400
g0 = data."/mu_e0.88.grlog_0.dat"; g5 = data."/mu_e0.88.grlog_0.5.dat"
if (has(g0) || has(g5)) {
  plot (has(g0) ? g0 : "/dev/null") u 1:2:3 w yerrorbars lt 1 t "μ = 0", \
    (has(g5) ? g5 : "/dev/null") u 1:2:3 w yerrorbars lt 2 t "μ = 0.5", \
    fit0(x) w l lt 1 lw 3 t sprintf("Eq. 6 fit, μ = 0: α = %.2f", a0), \
    fit5(x) w l lt 2 lw 3 t sprintf("Eq. 6 fit, μ = 0.5: α = %.2f", a5), \
    guide(x) w l ls 100 t sprintf("slope %g (paper: α = %.2f ± %.2f)", paper_fig6_guide_slope, paper_alpha_mu0, paper_alpha_mu0_err)
} else {
  plot guide(x) w l ls 100 t sprintf("slope %g (no data)", paper_fig6_guide_slope)
}
