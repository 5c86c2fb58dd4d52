#!/bin/sh
# options_guard.sh RUNS MAKE_PID -- the option stamps of one cache, and the guard that keeps two makes with
# different option values off it at the same time (pipeline/stage2.mk calls it once, while it reads its makefile).
#
# The options that change a cached measurement or fit without changing its inputs come in the environment:
# RDF_WINDOW, RDF_WIDE_WINDOW, MEASURE_OPTS, SERIES_OPTS. Each has a stamp, RUNS/.options/NAME, that holds its value
# and is rewritten only when the value changes, so that it is newer than every result made under the old value.
# The cache holds one value's results at a time, so a second make that asked for another value while the first
# runs would mix them: results made under one value would stand, newer than the stamp, for the other.
#
# So every make that uses the cache leaves a record, RUNS/.options/users/PID: its pid, the start time of that
# process (so that a reused pid is not taken for it), and its four values. Under a lock on RUNS/.options/.lock this
# script
#   1. drops the records of makes that have ended (and stray files: a record is named by a pid, digits only);
#   2. refuses (one message on stdout, naming the option, both values and the other make; exit 2) when a make that
#      is still running uses another value of some option;
#   3. writes this make's record and the stamps, and prints nothing on stdout.
# Makes with the same values share the cache as before (each run has its own lock: run_one.sh). Without flock, or on
# a file system where it fails, or with SWEEP_LOCK=no (as for run_one.sh), the guard runs unlocked and says so on
# stderr: two makes starting at the same instant could then both pass it. A record is checked against this host's
# processes, so makes on other hosts over a shared cache are not seen.
set -u
runs=${1:?usage: options_guard.sh RUNS MAKE_PID}
pid=${2:?usage: options_guard.sh RUNS MAKE_PID}
dir=$runs/.options
mkdir -p "$dir/users" 2>/dev/null || { echo "cannot write the option stamps in $dir/ (is $runs writable?)"; exit 2; }

# The start time of process $1 (field 22 of /proc/PID/stat, counted after the command name, which may hold spaces),
# or nothing when there is no such process (or no /proc: every record then counts as ended).
start_of() {
  [ -r "/proc/$1/stat" ] || return 0
  sed 's/^.*) //' "/proc/$1/stat" 2>/dev/null | cut -d' ' -f20
}

# The options, by name; each one's stamp is RUNS/.options/<name in lower case>.
OPTIONS="RDF_WINDOW RDF_WIDE_WINDOW MEASURE_OPTS SERIES_OPTS"
value_of() { eval "printf '%s' \"\${$1:-}\""; }  # value_of NAME (one of OPTIONS): the value this make asks for

guarded() {
  me_start=$(start_of "$pid")
  for rec in "$dir"/users/*; do
    [ -f "$rec" ] || continue
    other=$(basename "$rec")
    case $other in
      *[!0-9]*) rm -f "$rec"; continue ;;  # not a record: a temporary file left by an interrupted guard
    esac
    [ "$other" = "$pid" ] && continue
    other_start=$(start_of "$other")
    if [ -z "$other_start" ] || [ "$other_start" != "$(sed -n 's/^start\t//p' "$rec")" ]; then
      rm -f "$rec"  # that make has ended (or its pid now belongs to another process)
      continue
    fi
    for name in $OPTIONS; do
      mine=$(value_of "$name")
      theirs=$(sed -n "s/^$name\t//p" "$rec")
      if [ "$mine" != "$theirs" ]; then
        printf "%s='%s': another make (pid %s) is using the cache %s with %s='%s', and the cache holds one value's\
 results at a time. Wait for it to end, or give this make a cache of its own (RUNS=DIR).\n" \
          "$name" "$mine" "$other" "$runs" "$name" "$theirs"
        exit 2
      fi
    done
  done
  tmp=$dir/users/$pid.tmp
  {
    printf 'start\t%s\n' "$me_start"
    for name in $OPTIONS; do printf '%s\t%s\n' "$name" "$(value_of "$name")"; done
  } >"$tmp" && mv -f "$tmp" "$dir/users/$pid" || { echo "cannot write $dir/users/$pid"; exit 2; }
  for name in $OPTIONS; do
    f=$dir/$(printf '%s' "$name" | tr '[:upper:]' '[:lower:]')
    v=$(value_of "$name")
    if [ ! -f "$f" ] || [ "$(cat "$f")" != "$v" ]; then
      printf '%s' "$v" >"$f.tmp.$$" && mv -f "$f.tmp.$$" "$f" || { echo "cannot write $f"; exit 2; }
    fi
  done
}

if [ "${SWEEP_LOCK:-yes}" = no ]; then
  :
elif ! command -v flock >/dev/null 2>&1; then
  echo "options_guard: no flock here: the option guard runs unlocked" >&2
else
  exec 9>>"$dir/.lock"
  flock 9 || echo "options_guard: flock on $dir/.lock failed (no locking on this file system?): the option guard runs unlocked" >&2
fi
guarded
