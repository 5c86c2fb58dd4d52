# Fig. 3: final packing fraction phi_f against mu, same parameters as Fig. 2.
load "figures/style.gp"
set xlabel "μ"
set ylabel "φ_f"
set logscale x
set xrange [0.002:20]
set xtics ("0" 0.003, "0.01" 0.01, "0.1" 0.1, "1" 1, "10" 10)
set mxtics 10
set yrange [0.56:0.66]
f1 = data."/mu_e0.88.dat"; f2 = data."/mu_e0.26.dat"; fp = data."/paper_fig3.dat"
plot \
  (has(f1) ? f1 : "/dev/null") u (mux($1)):4:5 w yerrorlines lt 1 t "ε = 0.88", \
  (has(f2) ? f2 : "/dev/null") u (mux($1)):4:5 w yerrorlines lt 2 t "ε = 0.26", \
  (has(fp) ? fp : "/dev/null") u (mux($1)):2 w p ls 100 t paper_label_fig3
