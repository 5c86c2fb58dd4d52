#!/bin/sh
# Installs the Debian packages the project needs, only those missing. Idempotent and quiet when all are present.
# Without dpkg-query (not Debian/Ubuntu), apt-get, or (as a non-root user) sudo it installs nothing and says
# which packages to install by hand (exit 1).
set -eu
PKGS="cmake g++ make pkg-config git libhdf5-dev hdf5-tools libgsl-dev libeigen3-dev libtoml11-dev libcli11-dev
nlohmann-json3-dev libgtest-dev googletest gnuplot-nox libssl-dev jq"
by_hand() {  # by_hand WHY PACKAGES
  # shellcheck disable=SC2086 # one line of package names (no tools beyond the shell needed)
  echo "bootstrap: $1: install these Debian packages by hand (or your system's equivalents):" $2 >&2
  exit 1
}
command -v dpkg-query >/dev/null 2>&1 || by_hand "no dpkg-query (not a Debian or Ubuntu system?)" "$PKGS"
missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
command -v apt-get >/dev/null 2>&1 || by_hand "no apt-get to install the missing ones" "$missing"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null 2>&1 ||
    by_hand "not root and no sudo (as root: apt-get install --no-install-recommends ...)" "$missing"
  SUDO="sudo"
fi
echo "bootstrap: installing missing Debian packages:$missing"
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -qq
# shellcheck disable=SC2086
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $missing
