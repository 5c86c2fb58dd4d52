# Fig. 2: bulk coordination number z against mu, k_n = 2e5 mg/d, phi_i = 0.13, eps = 0.88 and 0.26.
load "figures/style.gp"
set xlabel "μ"
set ylabel "z"
set logscale x
set xrange [0.002:20]
set xtics ("0" 0.003, "0.01" 0.01, "0.1" 0.1, "1" 1, "10" 10)
set mxtics 10
set yrange [4.0:6.6]
set ytics 0.5
f1 = data."/mu_e0.88.dat"; f2 = data."/mu_e0.26.dat"; fp = data."/paper_fig2.dat"
zn = paper_isostatic_frictionless; zf = paper_isostatic_frictional
set arrow from 0.002,zn to 20,zn nohead ls 102
set arrow from 0.002,zf to 20,zf nohead ls 102
set label sprintf("isostatic z_n = %g", zn) at 2,zn+0.07 font ",9" tc rgb "#555555"
set label sprintf("z_f = %g", zf) at 2,zf+0.07 font ",9" tc rgb "#555555"
plot \
  (has(f1) ? f1 : "/dev/null") u (mux($1)):2:3 w yerrorlines lt 1 t "ε = 0.88", \
  (has(f2) ? f2 : "/dev/null") u (mux($1)):2:3 w yerrorlines lt 2 t "ε = 0.26", \
  (has(fp) ? fp : "/dev/null") u (mux($1)):2:3 w yerrorbars ls 100 t "paper (text values)"
