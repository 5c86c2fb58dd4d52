# paper_gp.jq -- the paper's numbers as gnuplot variables, for the figure scripts (pipeline/tables.sh writes
# figures/out/<profile>/data/paper.gp with `jq -r -f pipeline/paper_gp.jq paper_targets/targets.json`).
# One source for every number a figure draws or names: paper_targets/targets.json.
#   paper_<id>, paper_<id>_err   a numeric target's published value and error (NaN when none); "." in ids -> "p"
#   paper_label_<figure>         the first non-empty overlay label of that figure (fig2, fig3, fig7a, fig9z, ...)
#   paper_plot_<figure>_x<k>     the x of that figure's k-th overlay point (k from 1, in file order; fig5: √3, 2)
#   paper_<curve>_<key>          the numbers of .curves (e.g. paper_eq9_A, paper_fig6_guide_slope)
def gpname: gsub("[^A-Za-z0-9_]"; "p");
def gpnum: if type == "number" then tostring else "NaN" end;
def gpstr: "\"" + (gsub("\\\\"; "\\\\") | gsub("\""; "\\\"")) + "\"";
"# the paper's numbers from paper_targets/targets.json (pipeline/paper_gp.jq); do not edit",
(.targets[] | select(.published | type == "number")
  | "paper_\(.id | gpname) = \(.published | gpnum)", "paper_\(.id | gpname)_err = \(.published_err | gpnum)"),
([.targets[] | .plot[]? | select((.label // "") != "")] | group_by(.figure)[] | .[0]
  | "paper_label_\(.figure | gpname) = \(.label | gpstr)"),
([.targets[] | .plot[]?] | group_by(.figure)[] | to_entries[]
  | "paper_plot_\(.value.figure | gpname)_x\(.key + 1) = \(.value.x | gpnum)"),
(.curves // {} | to_entries[] | .key as $c | .value | to_entries[] | select(.value | type == "number")
  | "paper_\($c | gpname)_\(.key | gpname) = \(.value | gpnum)")
