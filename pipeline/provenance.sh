# provenance.sh -- sourced (bash) by check.sh and tables.sh: the run records they read, and who made the derived
# files. PIPE_DIR: this directory; BIN as for run_one.sh.
#   ensure_run_json DIR    make runs/<sha>/run.json (and observables.dat) through `run_one.sh --post`, the one
#                          writer of those files and the one place that decides when they are stale (~2 ms when
#                          they are current); a failure leaves them missing (the run then counts as not done) and
#                          is not an error here
#   checkout_id            this checkout's commit, "(uncommitted changes)" appended when tracked files differ from
#                          it (the reports being rewritten, paper_targets/REPORT*.md, do not count)
#   run_builds DIR...      "c62d8c4d93fa (70 runs), e6fd4e2212cb (4 runs)": the settle commits of the runs that have
#                          a run.json (dirty builds marked), empty when none has
PIPE_DIR=${PIPE_DIR:-$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)}

ensure_run_json() {
  local d=$1
  [ -f "$d/out.h5" ] || return 0
  # THREADS etc. are not this step's business: run_one.sh checks them only for runs
  THREADS= NICE= CHECKPOINT_EVERY= BIN="$BIN" sh "$PIPE_DIR/run_one.sh" --post "$d" >/dev/null 2>&1 || true
}

checkout_id() {
  local root here
  root=$(cd "$PIPE_DIR/.." && pwd)
  here=$(git -C "$root" rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
  git -C "$root" diff --quiet HEAD -- . ':!paper_targets/REPORT*.md' 2>/dev/null || here="$here (uncommitted changes)"
  echo "$here"
}

run_builds() {
  local d
  # (if, not &&: a run without run.json at the end must not make the loop, and so the pipeline, fail)
  for d in "$@"; do
    if [ -s "$d/run.json" ]; then jq -r '.git_commit[0:12] + (if .git_dirty == 1 then " (dirty)" else "" end)' "$d/run.json"; fi
  done | sort | uniq -c | awk '{c=$1; $1=""; printf "%s%s (%d runs)", (NR>1?", ":""), substr($0,2), c}'
}
