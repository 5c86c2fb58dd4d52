# Error against run time: |z - published| and |phi_f - published| against CPU seconds for mu = 0 and 0.5,
# as N grows (constant height and constant cell) and as the stop threshold tightens. Reads
# figures/out/error_vs_runtime.dat (pipeline/evr.sh). Error bars: the measured 1-sigma of z and phi_f.
wide = 1
# (before style.gp, which loads the paper's numbers of a profile's tables unless datafile is set: this figure draws none)
if (!exists("datafile")) datafile = "figures/out/error_vs_runtime.dat"
load "figures/style.gp"
set multiplot layout 1,2
set logscale xy
set format x "10^{%L}"
set format y "10^{%L}"
set xlabel "CPU time per point  [s]"
set key top right font ",8"
S = "evr_n_mu0 evr_n_mu0.5 evr_h_mu0 evr_h_mu0.5 evr_ke_mu0 evr_ke_mu0.5"
array L[6] = ["N grows, 17 d pile, μ = 0", "N grows, 17 d pile, μ = 0.5", "N grows in 10×10 d, μ = 0", \
  "N grows in 10×10 d, μ = 0.5", "ke_{stop} 1e-5…1e-8, μ = 0", "ke_{stop} 1e-5…1e-8, μ = 0.5"]
# each point is labelled with its N or ke_stop (column 2)
sel(s, c) = (strcol(1) eq s) ? column(c) : NaN
set ylabel "|z − z_{paper}|"
plot for [i=1:6] datafile u (sel(word(S,i),6)):(sel(word(S,i),9) > 1e-4 ? sel(word(S,i),9) : 1e-4):8 \
     w yerrorlines lt i t L[i], \
     for [i=1:6] datafile u (sel(word(S,i),6)):(sel(word(S,i),9) > 1e-4 ? sel(word(S,i),9) : 1e-4):(strcol(2)) \
     w labels offset 0,0.8 font ",7" tc lt i notitle, \
     0.05 w l dt 2 lc "black" t "reduced tolerance, μ = 0", 0.15 w l dt 3 lc "black" t "reduced tolerance, μ = 0.5"
set ylabel "|φ_f − φ_{paper}|"
plot for [i=1:6] datafile u (sel(word(S,i),6)):(sel(word(S,i),12) > 1e-5 ? sel(word(S,i),12) : 1e-5):11 \
     w yerrorlines lt i t L[i], \
     for [i=1:6] datafile u (sel(word(S,i),6)):(sel(word(S,i),12) > 1e-5 ? sel(word(S,i),12) : 1e-5):(strcol(2)) \
     w labels offset 0,0.8 font ",7" tc lt i notitle, \
     0.01 w l dt 2 lc "black" t "reduced tolerance"
unset multiplot
