#!/bin/bash
# pipeline/run_one.sh gives a multi-threaded settle a short OpenMP spin (GOMP_SPINCOUNT=1000) unless the user
# chose a wait policy, and leaves 1-thread runs alone. A stand-in settle records what it was given.
# Usage: run_one_env_test.sh SOURCE_DIR
set -euo pipefail
src=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/bin" "$tmp/runs/0123456789ab"
cat >"$tmp/bin/settle" <<'SH'
#!/bin/sh
# stand-in: $1 scene, -o OUT, --threads T
out=$3
printf 'threads=%s spin=%s policy=%s\n' "$5" "${GOMP_SPINCOUNT:-unset}" "${OMP_WAIT_POLICY:-unset}" >"$out"
SH
cat >"$tmp/bin/h5tool" <<'SH'
#!/bin/sh
[ "$1" = info ] && echo '{"scene_sha256": "0123456789ab", "stop_reason": "ke_stop", "steps": 1}' || :
SH
chmod +x "$tmp/bin/settle" "$tmp/bin/h5tool"
: >"$tmp/runs/0123456789ab/scene.toml"
fail=0
check() {  # check EXPECTED env-assignments...
  local want=$1
  shift
  rm -f "$tmp/runs/0123456789ab/out.h5"
  env -u GOMP_SPINCOUNT -u OMP_WAIT_POLICY "$@" BIN="$tmp/bin" NICE=0 \
    sh "$src/pipeline/run_one.sh" "$tmp/runs/0123456789ab" >/dev/null
  local got
  got=$(cat "$tmp/runs/0123456789ab/out.h5")
  if [ "$got" = "$want" ]; then echo "ok   $*: $got"; else echo "FAIL $*: got '$got', want '$want'"; fail=1; fi
}
check "threads=2 spin=1000 policy=unset" THREADS=2
check "threads=1 spin=unset policy=unset" THREADS=1
check "threads=2 spin=unset policy=passive" THREADS=2 OMP_WAIT_POLICY=passive
check "threads=2 spin=300000 policy=unset" THREADS=2 GOMP_SPINCOUNT=300000
exit $fail
