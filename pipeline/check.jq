# check.jq -- compares a profile's measurements and fits with paper_targets/targets.json.
# Input: null. Arguments: --slurpfile T0 targets.json --slurpfile B0 bundle.json (made by check.sh) --arg P profile.
# Output: an array of {id, quantity, source, published, measured, err, tolerance, verdict, detail, runs}.
# Verdicts: PASS, FAIL, MISSING (a run, measurement or fit is absent or failed), INFO (reported, not tested).

$T0[0] as $T | $B0[0] as $B |

def num: if type == "number" then . elif type == "string" then (tonumber? // null) else null end;
def sq: . * .;
def fmt($d): if type != "number" then tostring
  else (pow(10; $d)) as $p | ((. * $p) | round) / $p | tostring end;
def sig3: if type != "number" then tostring
  elif . == 0 then "0"
  else (((fabs | log10) | floor) as $e | (2 - $e) as $d | if $d > 0 then fmt($d) else fmt(0) end) end;

def pts($s): [$B.points[] | select(.series == $s)] | sort_by(.x);
def pt($s; $x): first($B.points[] | select(.series == $s and (.x - ($x|num) | fabs) < 1e-12)) // null;
def fitof($s; $k; $o): first($B.fits[] | select(.series == $s and .kind == $k and .opts == $o)) // null;
def runs_of(pts): [pts[]? | .runs[]?] | unique_by(.sha);

# a chi2-profile interval of the Eq. 7 exponent as text ("[lo, hi]", "below hi", "[lo, hi or more")
def interval_text($iv):
  (if $iv.lo_at_grid_edge then "below " else "[\($iv.alpha_n_lo | sig3), " end) + "\($iv.alpha_n_hi | sig3)"
  + (if $iv.hi_at_grid_edge then " or more" else "" end) + (if $iv.lo_at_grid_edge then "" else "]" end);

def missing($why; $runs): {verdict: "MISSING", detail: $why, runs: $runs};

# moments of a P(z) histogram with linearly propagated errors
def moments: .z as $z | .p as $p | (.p_err // [range(0; $p|length) | 0]) as $e
  | ([$p[]] | add) as $n
  | ([range(0; $z|length) | $z[.] * $p[.]] | add / $n) as $m
  | ([range(0; $z|length) | (($z[.] - $m) | sq) * $p[.]] | add / $n) as $v
  | {mean: $m,
     mean_err: (([range(0; $z|length) | ((($z[.] - $m) | sq) * ($e[.] | sq))] | add | sqrt) / $n),
     width: ($v | sqrt),
     width_err: ((([range(0; $z|length) | (((($z[.] - $m) | sq) - $v) | sq) * ($e[.] | sq)] | add | sqrt) / $n) / (2 * ($v | sqrt) + 1e-300))};

# g(r) near a peak: the largest bin within dr of r0, with its error g_err from `measure` (Poisson on the bin's
# distinct pairs: a pair of two bulk grains is counted from both ends, so g / sqrt(count) would be too small).
# gbins($m; f): the linear g(r) bins whose r passes f, as {r, g, err}
def gbins($m; f): ($m.gr_linear) as $g
  | [range(0; $g.r | length) | select($g.r[.] | f) | {r: $g.r[.], g: $g.g[.], err: ($g.g_err[.] // 0)}];
def gpeak($m; $r0; $dr): gbins($m; (. - $r0 | fabs) <= $dr) | max_by(.g);
def gmin($m; $a; $b): gbins($m; . > $a and . < $b) | min_by(.g);

# steps along a series: the largest rise (in sigma) between neighbours
def worst_rise($vals; $errs):
  [range(0; ($vals|length) - 1) | (($vals[. + 1] - $vals[.]) / ((($errs[.] | sq) + ($errs[. + 1] | sq)) | sqrt | if . > 0 then . else 1e-300 end))]
  | max // null;

def cdf_at($x; $p): ([$p.x, $p.p] | transpose) as $xp | ([$xp[] | .[1]] | add) as $n
  | [ $xp[] | select(.[0] <= $x) | .[1]] | (add // 0) / $n;

def evaluate($t):
  ($t.test) as $s | ($t.tolerance[$P] // null) as $tol
  | ($tol | if type == "object" then .nsigma else null end) as $k
  | if $s.type == "info" then {verdict: "INFO", detail: $s.reason, runs: []}
  elif $s.type == "steps_info" then
    # Reported, not tested: steps the series' runs took (the paper's counts are for its own pile).
    [pts($s.series)[] | select(.x == ($s.x | num))] as $ps | [runs_of($ps)[] | select(.done) | .steps | num | select(. != null)] as $st
    | if ($st | length) == 0 then {verdict: "INFO", detail: "no finished run; \($s.reason)", runs: runs_of($ps)}
      else ($st | sort) as $o
        | {verdict: "INFO", measured: $o[(($o | length) / 2 | floor)],
           detail: "steps of the \($o | length) runs of \($s.series) x = \($s.x): \($o | map(tostring) | join(", ")); \($s.reason)",
           runs: runs_of($ps)}
      end
  elif $s.type == "rdf_window_info" then
    # Reported, not tested: the Eq. 6 exponent of every point of a series in the second window (fit_rdf_wide.json)
    # next to the default window's; measured = the second window's exponent at x.
    pts($s.series) as $ps | runs_of($ps) as $runs
    | def ok($f): $f != null and $f.error == null;
      def a($f): if ok($f) then "\($f.parameters.alpha | sig3) ± \($f.errors.alpha // 0 | sig3)" else "-" end;
      def win($f): if ok($f) and $f.range != null then "\($f.range.min) … \($f.range.max)" else "?" end;
      (first($ps[] | select(ok(.rdf_wide))) // null) as $any
    | if $any == null then missing("no second-window rdf fit in the \($P) plan"; $runs)
      else (pt($s.series; $s.x) // {} | .rdf_wide) as $w
        | {verdict: "INFO",
           measured: (if ok($w) then $w.parameters.alpha else null end),
           err: (if ok($w) then $w.errors.alpha else null end),
           detail: ("alpha in \(win($any.rdf_wide)) (default window \(win($any.rdf)) in brackets): "
             + ([$ps[] | "x = \(.x): \(a(.rdf_wide)) (\(a(.rdf)))"] | join(", ")) + "; \($s.reason)"),
           runs: $runs}
      end
  elif $tol == null then {verdict: "INFO", detail: "no tolerance for profile \($P)", runs: []}
  elif $s.type == "value" then
    (if ($s.from // "point") == "point" then pt($s.series; $s.x) else null end) as $p
    | (if $s.from == "rdf" then pt($s.series; $s.x)
       elif $s.from == "fit" then fitof($s.series; $s.kind; $s.opts) else $p end) as $src
    | (if $s.from == "fit" then runs_of(pts($s.series)) else runs_of([$src // empty]) end) as $runs
    | if $src == null then missing("series \($s.series) x=\($s.x // "-") not in the \($P) plan"; $runs)
      elif ($s.from // "point") == "point" and $src.measure == null then missing("no measurement yet"; $runs)
      elif $s.from == "rdf" and ($src.rdf == null or $src.rdf.error != null) then
        missing("rdf fit " + (if $src.rdf == null then "not made" else "failed: " + ($src.rdf.error | tostring | gsub("\\s+$"; "") | gsub("\n"; " ") | .[0:160]) end); $runs)
      elif $s.from == "fit" and ($src.fit == null or $src.fit.error != null) then
        missing("fit " + (if $src.fit == null then "not made" else "failed: " + ($src.fit.error | tostring | gsub("\\s+$"; "") | gsub("\n"; " ") | .[0:160]) end); $runs)
      else
        (if $s.from == "rdf" then [$src.rdf.parameters[$s.param], $src.rdf.errors[$s.param]]
         elif $s.from == "fit" then [$src.fit.parameters[$s.param], $src.fit.errors[$s.param]]
         else [$src.measure[$s.field], $src.measure[$s.err]] end) as [$m, $e]
        | ($t.tolerance_reference // $t.published) as $ref
        | if ($m|num) == null then missing("\($s.param // $s.field) absent"; $runs)
          else (($m - $ref) | fabs) as $d
          | (if $k != null then $k * ($e // 0) else $tol end) as $bar
          | {measured: $m, err: $e, deviation: $d, bar: $bar,
             verdict: (if $d <= $bar then "PASS" else "FAIL" end),
             detail: ("|measured - \($ref)| = \($d | sig3)" + (if $k != null then " vs \($k) sigma = \($bar | sig3)" else "" end)
               + (if $s.from == "fit" then ", chi2/dof \($src.fit.chi2_dof | sig3)" else "" end)),
             runs: $runs}
          end
      end
  elif $s.type == "eq9" then
    fitof($s.series; "phi-initial"; "") as $f | runs_of(pts($s.series)) as $runs
    | if $f == null or $f.fit == null then missing("Eq. 9 fit not made"; $runs)
      elif $f.fit.error != null then missing("Eq. 9 fit failed: " + ($f.fit.error | tostring | gsub("\\s+$"; "") | gsub("\n"; " ") | .[0:160]); $runs)
      else ($f.fit.parameters) as $q | ($f.fit.errors) as $qe | $s.at as $x
        | ($q.A + $q.B * ((-$q.C * $x) | exp)) as $m
        | [1, ((-$q.C * $x) | exp), (-$q.B * $x * ((-$q.C * $x) | exp))] as $g
        | (if ($f.fit.covariance | type) == "array" then
             [range(0;3) as $i | range(0;3) as $j | $g[$i] * $g[$j] * $f.fit.covariance[$i][$j]] | add | sqrt
           else [($g[0] * $qe.A | sq), ($g[1] * $qe.B | sq), ($g[2] * $qe.C | sq)] | add | sqrt end) as $e
        | (0.5778 + 0.0567 * ((-4.3 * $x) | exp)) as $pub
        | (($m - $pub) | fabs) as $d
        | {measured: $m, err: $e, deviation: $d, bar: $tol, verdict: (if $d <= $tol then "PASS" else "FAIL" end),
           detail: "fit A = \($q.A | sig3), B = \($q.B | sig3), C = \($q.C | sig3); |fit - paper| at phi_i = \($x) is \($d | sig3)",
           runs: $runs}
      end
  elif $s.type == "greater" then
    fitof($s.series; $s.kind; $s.opts) as $f | runs_of(pts($s.series)) as $runs
    | if $f == null or $f.fit == null then missing("fit not made"; $runs)
      elif $f.fit.error != null then missing("fit failed: " + ($f.fit.error | tostring | gsub("\\s+$"; "") | gsub("\n"; " ") | .[0:160]); $runs)
      else $f.fit.parameters[$s.param] as $m | ($f.fit.errors[$s.param] // 0) as $e
        | {measured: $m, err: $e, verdict: (if $m - $k * $e > $s.bound then "PASS" else "FAIL" end),
           detail: "\($s.param) - \($k) sigma = \(($m - $k * $e) | sig3) vs bound \($s.bound)", runs: $runs}
      end
  elif $s.type == "fits_differ" then
    # One parameter of the same fit over several series (e.g. z_inf with the exponent held): every pair differs by
    # more than k sigma (sigma of a difference: the two errors in quadrature). A missing or failed fit is MISSING.
    [$s.series[] as $ser | {s: $ser, f: fitof($ser; $s.kind; $s.opts)}] as $fs
    | runs_of([$s.series[] as $ser | pts($ser)[]]) as $runs
    | [$fs[] | select(.f == null or .f.fit == null or .f.fit.error != null) | .s] as $bad
    | if ($bad | length) > 0 then missing("fit not made or failed: " + ($bad | join(", ")); $runs)
      else [$fs[] | {s, v: .f.fit.parameters[$s.param], e: (.f.fit.errors[$s.param] // 0)}] as $vs
        | [range(0; $vs | length) as $i | range($i + 1; $vs | length) as $j | $vs[$i] as $a | $vs[$j] as $b
           | (($a.v - $b.v) | fabs) as $d | ((($a.e | sq) + ($b.e | sq)) | sqrt) as $e
           | {a: $a.s, b: $b.s, d: $d, e: $e, n: ($d / ($e + 1e-300))}]
        | min_by(.n) as $w
        | {measured: $w.d, err: $w.e, verdict: (if $w.n > $k then "PASS" else "FAIL" end),
           detail: "\($s.param): \([$vs[] | "\(.v | sig3) ± \(.e | sig3) (\(.s))"] | join(", ")); closest pair \($w.a) and \($w.b), \($w.n | sig3) sigma apart",
           runs: $runs}
      end
  elif $s.type == "profile" then
    # The published exponent must lie in the k-sigma chi2-profile interval (chi2 <= chi2_min + k^2); the free fit's
    # value +- sigma is shown when that fit converged. The profile has an answer when the free fit runs to the
    # edge (data nearly linear in log k_n), and is the better 2-sigma interval for a nonlinear parameter anyway.
    fitof($s.series; $s.kind; $s.opts) as $f | fitof($s.series; $s.kind; "") as $free | runs_of(pts($s.series)) as $runs
    | if $f == null or $f.fit == null then missing("profile fit not made"; $runs)
      elif $f.fit.error != null then missing("profile fit failed: " + ($f.fit.error | tostring | gsub("\\s+$"; "") | gsub("\n"; " ") | .[0:160]); $runs)
      elif $k == null or ($f.fit.interval.nsigma != $k) then missing("profile interval made at \($f.fit.interval.nsigma) sigma, tolerance asks \($k // "-")"; $runs)
      else $f.fit.interval as $iv | $t.published as $ref
        | {measured: $f.fit.parameters[$s.param], err: null,
           verdict: (if $ref >= $iv.alpha_n_lo and $ref <= $iv.alpha_n_hi then "PASS" else "FAIL" end),
           detail: ("\($k) sigma profile interval of \($s.param): " + interval_text($iv)
             + " (best \($f.fit.parameters[$s.param] | sig3), chi2/dof \($f.fit.chi2_dof | sig3)); free fit: "
             + (if $free == null or $free.fit == null then "not made"
                elif $free.fit.error != null then "did not converge"
                else "\($free.fit.parameters[$s.param] | sig3) ± \($free.fit.errors[$s.param] | sig3)" end)),
           runs: $runs}
      end
  elif $s.type == "eq8" then
    pt($s.rdf_series; $s.rdf_x) as $p | fitof($s.fit_series; "stiffness"; "") as $f
    | (runs_of([$p // empty]) + runs_of(pts($s.fit_series)) | unique_by(.sha)) as $runs
    | if $p == null or $p.rdf == null or $p.rdf.error != null then missing("rdf fit missing or failed"; $runs)
      elif $f == null or $f.fit == null or $f.fit.error != null then missing("stiffness fit missing or failed"; $runs)
      else $p.rdf.parameters.alpha as $a | ($p.rdf.errors.alpha // 0) as $ae
        | $f.fit.parameters.alpha_n as $an | ($f.fit.errors.alpha_n // 0) as $ane
        | ((($an - (1 - $a)) | fabs)) as $d | ((($ae | sq) + ($ane | sq)) | sqrt) as $e
        | {measured: $an, err: $ane, deviation: $d, bar: ($k * $e), verdict: (if $d <= $k * $e then "PASS" else "FAIL" end),
           detail: "alpha_n = \($an | sig3) ± \($ane | sig3), 1 - alpha = \((1 - $a) | sig3) ± \($ae | sig3)", runs: $runs}
      end
  elif $s.type == "rdf_all" then
    # The Eq. 6 exponent at every point x >= xmin of a series, each against the published value with the same
    # tolerance as the single-point target; measured = the largest deviation. A point without its rdf fit is
    # MISSING (a claim about every k_n is not tested on some of them).
    [pts($s.series)[] | select(.x >= $s.xmin)] as $ps | runs_of($ps) as $runs
    | ($t.tolerance_reference // $t.published) as $ref
    | if ($ps | length) < 2 then missing("fewer than 2 points with x >= \($s.xmin) in the \($P) plan"; $runs)
      elif any($ps[]; .rdf == null or .rdf.error != null) then
        missing("rdf fit missing or failed at x = \([$ps[] | select(.rdf == null or .rdf.error != null) | .x] | map(tostring) | join(", "))"; $runs)
      else [$ps[] | {x, a: .rdf.parameters.alpha, e: (.rdf.errors.alpha // 0)}
             | . + {d: ((.a - $ref) | fabs)}
             | . + {bar: (if $k != null then $k * .e else $tol end)}] as $q
        | ($q | max_by(.d - .bar)) as $w
        | {measured: $w.a, err: $w.e, deviation: $w.d, bar: $w.bar,
           verdict: (if ($q | all(.d <= .bar)) then "PASS" else "FAIL" end),
           detail: ("alpha at x = " + ([$q[] | "\(.x): \(.a | sig3) ± \(.e | sig3)"] | join(", "))
             + "; |alpha - \($ref)| largest beyond its bar at x = \($w.x): \($w.d | sig3) vs \($w.bar | sig3)"),
           runs: $runs}
      end
  elif $s.type == "plateau_differs" then
    # The levels of two series for x >= xmin (inverse-variance means of their points) differ by more than k sigma.
    def level($ser): [pts($ser)[] | select(.measure != null and .x >= $s.xmin)]
      | {n: length, pts: ., w: [.[] | 1 / (((.measure[$s.err] // 0) | sq) + 1e-300)]}
      | . + {mean: (([range(0; .n) as $i | .w[$i] * .pts[$i].measure[$s.field]] | add) / (.w | add)),
             err: (1 / (.w | add) | sqrt)};
    level($s.series_a) as $a | level($s.series_b) as $b | runs_of($a.pts + $b.pts) as $runs
    | if $a.n < 1 or $b.n < 1 then missing("no measured point with x >= \($s.xmin) in \($s.series_a) or \($s.series_b)"; $runs)
      else ($a.mean - $b.mean) as $d | ((($a.err | sq) + ($b.err | sq)) | sqrt) as $e
        | {measured: $d, err: $e, verdict: (if ($d | fabs) > $k * $e then "PASS" else "FAIL" end),
           detail: "\($s.field) for x >= \($s.xmin): \($a.mean | sig3) ± \($a.err | sig3) (\($s.series_a), \($a.n) points) vs \($b.mean | sig3) ± \($b.err | sig3) (\($s.series_b), \($b.n) points); difference \((($d | fabs) / ($e + 1e-300)) | sig3) sigma",
           runs: $runs}
      end
  elif $s.type == "eq8_fails" then
    # Eq. 8 does not hold: the k-sigma chi2-profile interval of alpha_n and 1 - alpha +- k sigma (Eq. 6 fit) do not
    # overlap (stricter than k sigma on the difference).
    pt($s.rdf_series; $s.rdf_x) as $p | fitof($s.fit_series; "stiffness"; "--profile-exponent") as $f
    | (runs_of([$p // empty]) + runs_of(pts($s.fit_series)) | unique_by(.sha)) as $runs
    | if $p == null or $p.rdf == null or $p.rdf.error != null then missing("rdf fit missing or failed"; $runs)
      elif $f == null or $f.fit == null or $f.fit.error != null then missing("profile fit missing or failed"; $runs)
      elif $f.fit.interval.nsigma != $k then missing("profile interval made at \($f.fit.interval.nsigma) sigma, tolerance asks \($k)"; $runs)
      else (1 - $p.rdf.parameters.alpha) as $c | ($p.rdf.errors.alpha // 0) as $ce | $f.fit.interval as $iv
        | ((if $iv.lo_at_grid_edge then -1e300 else $iv.alpha_n_lo end) <= $c + $k * $ce
           and (if $iv.hi_at_grid_edge then 1e300 else $iv.alpha_n_hi end) >= $c - $k * $ce) as $overlap
        | {measured: $f.fit.parameters.alpha_n, err: null, verdict: (if $overlap then "FAIL" else "PASS" end),
           detail: ("\($k) sigma profile interval of alpha_n: " + interval_text($iv)
             + " (best \($f.fit.parameters.alpha_n | sig3)); 1 - alpha = \($c | sig3) ± \($ce | sig3) (\($s.rdf_series) x = \($s.rdf_x)): "
             + (if $overlap then "inside or touching" else "outside" end)),
           runs: $runs}
      end
  elif $s.type == "z_phii_limit" then
    # z extrapolated to phi_i = phi_f: a weighted straight line z(phi_i) through the series' points, evaluated at the
    # fixed point phi* = A + B exp(-C phi*) of the series' Eq. 9 fit; passes if z(phi*) - k sigma > bound (sigma from
    # the line's covariance; the uncertainty of phi* is left out).
    [pts($s.series)[] | select(.measure != null)] as $ps | fitof($s.series; "phi-initial"; "") as $f | runs_of($ps) as $runs
    | if ($ps | length) < 3 then missing("fewer than 3 measured points"; $runs)
      elif $f == null or $f.fit == null or $f.fit.error != null then missing("Eq. 9 fit missing or failed"; $runs)
      else [$ps[] | {x, y: .measure.z, w: (1 / (((.measure.z_err // 0) | sq) + 1e-300))}] as $q
        | ([$q[].w] | add) as $S | ([$q[] | .w * .x] | add) as $Sx | ([$q[] | .w * .x * .x] | add) as $Sxx
        | ([$q[] | .w * .y] | add) as $Sy | ([$q[] | .w * .x * .y] | add) as $Sxy
        | ($S * $Sxx - $Sx * $Sx) as $D
        | (($Sxx * $Sy - $Sx * $Sxy) / $D) as $a | (($S * $Sxy - $Sx * $Sy) / $D) as $b
        | ($f.fit.parameters) as $e9
        | (reduce range(0; 200) as $_ (0.6; $e9.A + $e9.B * ((-$e9.C * .) | exp))) as $phi
        | ($a + $b * $phi) as $z | (($Sxx / $D + $phi * $phi * $S / $D - 2 * $phi * $Sx / $D) | sqrt) as $ze
        | {measured: $z, err: $ze, verdict: (if $z - $k * $ze > $s.bound then "PASS" else "FAIL" end),
           detail: "z = \($a | sig3) + \($b | sig3) phi_i through \($q | length) points (phi_i = \([$q[].x] | map(tostring) | join(", "))); phi_i = phi_f at \($phi | sig3) (Eq. 9 fit); z there \($z | sig3) ± \($ze | sig3); z - \($k) sigma = \(($z - $k * $ze) | sig3) vs bound \($s.bound)",
           runs: $runs}
      end
  elif $s.type == "monotonic" or $s.type == "plateau" then
    [pts($s.series)[] | select(.measure != null) | select($s.type == "monotonic" or .x >= $s.xmin)] as $ps
    | runs_of($ps) as $runs
    | if ($ps | length) < 2 then missing("fewer than 2 measured points"; $runs)
      else [$ps[] | .measure[$s.field]] as $v | [$ps[] | .measure[$s.err] // 0] as $e
        | if $s.type == "monotonic" then worst_rise($v; $e) as $w
            | {measured: $w, verdict: (if $w <= $k then "PASS" else "FAIL" end),
               detail: "\($s.field) at x = \([$ps[].x] | map(tostring) | join(", ")): \($v | map(sig3) | join(", ")); largest rise between neighbours \($w | sig3) sigma",
               runs: $runs}
          else [range(0; $v|length) as $i | range($i + 1; $v|length) as $j
                 | (($v[$i] - $v[$j]) | fabs) / (((($e[$i] | sq) + ($e[$j] | sq)) | sqrt) + 1e-300)] | max as $w
            | {measured: $w, verdict: (if $w <= $k then "PASS" else "FAIL" end),
               detail: "\($s.field) for x >= \($s.xmin): \($v | map(sig3) | join(", ")); largest pairwise difference \($w | sig3) sigma",
               runs: $runs}
          end
      end
  elif $s.type == "pz_shift" then
    [pts($s.series)[] | select(.measure != null)] as $ps | runs_of($ps) as $runs
    | if ($ps | length) < 2 then missing("fewer than 2 measured points"; $runs)
      else [$ps[] | .measure.pz | moments] as $mo
        | worst_rise([$mo[].mean]; [$mo[].mean_err]) as $w
        | ($mo[0]) as $a | ($mo[-1]) as $b
        | (($a.mean - $b.mean) | fabs) as $dm | (($a.width - $b.width) | fabs) as $dw
        | (((($a.mean_err|sq) + ($b.mean_err|sq) + ($a.width_err|sq) + ($b.width_err|sq)) | sqrt)) as $e
        | ((($a.mean_err|sq) + ($b.mean_err|sq)) | sqrt) as $em
        # A shift: the mean falls from the first point to the last by more than k sigma, never rises by more than
        # k sigma between neighbours, and moves more than the width changes (within k sigma).
        | {measured: ($dm - $dw), err: $e,
           verdict: (if $w <= $k and ($a.mean - $b.mean) > $k * $em and ($dm - $dw) >= -$k * $e then "PASS" else "FAIL" end),
           detail: "mean z_i: \([$mo[].mean] | map(sig3) | join(", ")) (largest rise \($w | sig3) sigma; first to last fall \((($a.mean - $b.mean) / ($em | if . > 0 then . else 1e-300 end)) | sig3) sigma); width: \([$mo[].width] | map(sig3) | join(", ")); |shift| - |width change| = \(($dm - $dw) | sig3) ± \($e | sig3)",
           runs: $runs}
      end
  elif $s.type == "pz_tail_fall" then
    [pts($s.series)[] | select(.measure != null)] as $ps | runs_of($ps) as $runs
    | if ($ps | length) < 2 then missing("fewer than 2 measured points"; $runs)
      else [$ps[] | .measure.pz as $h | [range(0; $h.z|length) | select($h.z[.] >= $s.zmin)] as $ix
             | {v: ([$ix[] | $h.p[.]] | add // 0), e: ([$ix[] | ($h.p_err[.] // 0) | sq] | add // 0 | sqrt)}] as $q
        | worst_rise([$q[].v]; [$q[].e]) as $w
        | {measured: $w, verdict: (if $w <= $k then "PASS" else "FAIL" end),
           detail: "P(z_i >= \($s.zmin)) at x = \([$ps[].x] | map(tostring) | join(", ")): \([$q[].v] | map(sig3) | join(", ")); largest rise \($w | sig3) sigma",
           runs: $runs}
      end
  elif $s.type == "pz_low_appear" then
    pt($s.series; $s.x0) as $a | pt($s.series; $s.x1) as $b | runs_of([$a // empty, $b // empty]) as $runs
    | if $a == null or $b == null or $a.measure == null or $b.measure == null then missing("points x = \($s.x0), \($s.x1) not both measured"; $runs)
      else def at($h): [range(0; $h.z|length) | select($h.z[.] == $s.zval) | {v: $h.p[.], e: ($h.p_err[.] // 0)}] | first // {v: 0, e: 0};
        ($a.measure.pz | at(.)) as $pa | ($b.measure.pz | at(.)) as $pb
        | ($pb.v - $pa.v) as $d | ((($pa.e|sq) + ($pb.e|sq)) | sqrt) as $e
        | {measured: $d, err: $e, verdict: (if $d > $k * $e and $pb.v > 0 then "PASS" else "FAIL" end),
           detail: "P(z_i = \($s.zval)): \($pa.v | sig3) at x = \($s.x0), \($pb.v | sig3) at x = \($s.x1)", runs: $runs}
      end
  elif $s.type == "zeta_below" then
    [pts($s.series)[] | select(.measure != null and .x > 0)] as $ps | runs_of($ps) as $runs
    | if ($ps | length) < 1 then missing("no measured point with mu > 0"; $runs)
      else [$ps[] | .measure.zeta_fraction_ge_099] as $f
        | if any($f[]; . == null) then missing("zeta_fraction_ge_099 absent"; $runs)
          else ($f | max) as $w
          | {measured: $w, verdict: (if $w <= $s.max_fraction then "PASS" else "FAIL" end),
             detail: "fraction of contacts with zeta >= 0.99 at mu = \([$ps[].x] | map(tostring) | join(", ")): \($f | map(sig3) | join(", ")) (bar \($s.max_fraction))",
             runs: $runs}
          end
      end
  elif $s.type == "ftfn_collapse" then
    [pts($s.series)[] | select(.measure != null and .x >= $s.xmin and .measure.ft_over_fn != null)] as $ps | runs_of($ps) as $runs
    | if ($ps | length) < 2 then missing("fewer than 2 measured points with mu >= \($s.xmin)"; $runs)
      else [range(0; $ps|length) as $i | range($i + 1; $ps|length) as $j
             | ($ps[$i].measure) as $a | ($ps[$j].measure) as $b
             | ([$a.ft_over_fn.x[], $b.ft_over_fn.x[]] | unique) as $xs
             | ([$xs[] | (cdf_at(.; $a.ft_over_fn) - cdf_at(.; $b.ft_over_fn)) | fabs] | max) as $D
             | ($a.z * $a.n_bulk / 2) as $na | ($b.z * $b.n_bulk / 2) as $nb
             | (1.36 * ((($na + $nb) / ($na * $nb)) | sqrt)) as $Dc
             | {pair: "\($ps[$i].x)/\($ps[$j].x)", D: $D, Dc: $Dc, r: ($D / $Dc)}] as $pairs
        | ($pairs | max_by(.r)) as $w
        | {measured: $w.D, verdict: (if ($pairs | all(.D <= .Dc)) then "PASS" else "FAIL" end),
           detail: "largest KS distance \($w.D | sig3) (mu = \($w.pair)) vs 5% critical \($w.Dc | sig3)", runs: $runs}
      end
  elif $s.type == "gr_split_peak" then
    pt($s.series; $s.x) as $p | runs_of([$p // empty]) as $runs
    | if $p == null or $p.measure == null then missing("no measurement"; $runs)
      else
        # Each peak is the largest bin within 3 dr of its published position, on its own side of the midpoint, so
        # that the position test below (within dr) can fail: a peak found only within dr would always pass it.
        (($s.peaks[0] + $s.peaks[1]) / 2) as $mid
        | (gbins($p.measure; . >= $s.peaks[0] - 3 * $s.dr and . < $mid) | max_by(.g)) as $a
        | (gbins($p.measure; . >= $mid and . <= $s.peaks[1] + 3 * $s.dr) | max_by(.g)) as $b
        | gmin($p.measure; $a.r; $b.r) as $c
        | ((($a.r - $s.peaks[0]) | fabs) <= $s.dr and (($b.r - $s.peaks[1]) | fabs) <= $s.dr) as $pos
        | ([$a.g, $b.g] | min) as $lo | ($c.g // $lo) as $dip
        | (((($c.err // 0) | sq) + ((if $a.g < $b.g then $a.err else $b.err end) | sq)) | sqrt) as $e
        | {measured: ($lo - $dip), err: $e, verdict: (if $pos and ($lo - $dip) > $k * $e then "PASS" else "FAIL" end),
           detail: "peaks at r = \($a.r | sig3) (g = \($a.g | sig3)) and \($b.r | sig3) (g = \($b.g | sig3)), dip g = \($dip | sig3) at \($c.r // "-" | sig3)",
           runs: $runs}
      end
  elif $s.type == "gr_peaks_weaken" then
    [pts($s.series)[] | select(.measure != null)] as $ps | runs_of($ps) as $runs
    | if ($ps | length) < 2 then missing("fewer than 2 measured points"; $runs)
      else [$s.peaks[] as $r0 | [$ps[] | gpeak(.measure; $r0; $s.dr)]] as $pk
        | ([$pk[] | worst_rise([.[].g]; [.[].err])] | max) as $w
        | {measured: $w, verdict: (if $w <= $k then "PASS" else "FAIL" end),
           detail: "g at the sqrt(3) peak: \([$pk[0][].g] | map(sig3) | join(", ")); at the 2 d peak: \([$pk[1][].g] | map(sig3) | join(", ")); largest rise \($w | sig3) sigma",
           runs: $runs}
      end
  else {verdict: "INFO", detail: "unknown test type \($s.type)", runs: []}
  end;

# A claim over a series, or a number from a fit over one, graded while some of the points it reads have no
# measurement yet -- a sweep in progress (LOCAL_RUNS=no), a point whose measurement failed -- would be a verdict on
# a subset: it is MISSING instead, and the detail gives the subset's verdict.
def series_types: ["monotonic", "plateau", "pz_shift", "pz_tail_fall", "zeta_below", "ftfn_collapse", "gr_peaks_weaken",
  "plateau_differs", "eq9", "z_phii_limit", "greater", "profile", "eq8", "eq8_fails", "fits_differ"];
# the points of a series a test reads: x >= xmin for the tests that take it (not monotonic, which reads them all),
# mu > 0 for zeta_below
def used($t): if $t.test.type == "zeta_below" then .x > 0
  elif $t.test.xmin != null and $t.test.type != "monotonic" then .x >= ($t.test.xmin | num)
  else true end;
def gaps($t): [($t.test | .series, .series_a, .series_b, .fit_series) | if type == "array" then .[] else . end
    | select(type == "string")] | unique
  | map(. as $s | [pts($s)[] | select(used($t))] as $u
        | {s: $s, n: ($u | length), missing: ([$u[] | select(.measure == null)] | length)})
  | map(select(.missing > 0));
def complete($t; $r):
  if ($r.verdict == "PASS" or $r.verdict == "FAIL")
     and ((series_types | index($t.test.type)) != null or ($t.test.type == "value" and $t.test.from == "fit"))
  then gaps($t) as $gaps
    | if ($gaps | length) == 0 then $r
      else $r + {verdict: "MISSING",
                 detail: ("not every point measured (" + ($gaps | map("\(.s): \(.missing) of \(.n) missing") | join(", "))
                   + "); on the measured ones \($r.verdict): \($r.detail)")} end
  else $r end;

[$T.targets[] as $t
 | (try complete($t; evaluate($t)) catch {verdict: "MISSING", detail: ("check error: " + tostring), runs: []}) as $r
 | {id: $t.id, quantity: $t.quantity, condition: $t.condition, source: $t.source, kind: $t.kind,
    published: $t.published, published_err: ($t.published_err // null), anchor: ($t.anchor // false),
    tolerance: ($t.tolerance[$P] // null)}
   + $r
   + {cpu_s: ([$r.runs[]? | .cpu // 0] | add // 0), n_runs: ($r.runs | length)}
 | del(.runs)]
