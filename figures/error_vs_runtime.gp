# Error against run time: |z - published| and |phi_f - published| against CPU seconds for mu = 0 and 0.5,
# as N grows (constant height and constant cell) and as the stop threshold tightens. Reads
# figures/out/error_vs_runtime.dat (pipeline/evr.sh). Error bars: the measured 1-sigma of z and phi_f.
wide = 1
load "figures/style.gp"
if (!exists("datafile")) datafile = "figures/out/error_vs_runtime.dat"
set multiplot layout 1,2
set logscale xy
set format x "10^{%L}"
set xlabel "CPU time per point  [s]"
set key top right font ",8"
S = "evr_n_mu0 evr_n_mu0.5 evr_h_mu0 evr_h_mu0.5 evr_ke_mu0 evr_ke_mu0.5"
L = "N@17d,μ=0 N@17d,μ=0.5 N@10x10,μ=0 N@10x10,μ=0.5 KE_{stop},μ=0 KE_{stop},μ=0.5"
sel(s, c) = (strcol(1) eq s) ? column(c) : NaN
set ylabel "|z − z_{paper}|"
plot for [i=1:6] datafile u (sel(word(S,i),6)):(sel(word(S,i),9) > 1e-4 ? sel(word(S,i),9) : 1e-4):8 \
     w yerrorlines lt i t word(L,i)
set ylabel "|φ_f − φ_{paper}|"
plot for [i=1:6] datafile u (sel(word(S,i),6)):(sel(word(S,i),12) > 1e-5 ? sel(word(S,i),12) : 1e-5):11 \
     w yerrorlines lt i t word(L,i)
unset multiplot
