#!/bin/sh
# Installs the Debian packages the project needs, only those missing. Idempotent and quiet when all are present.
set -eu
PKGS="cmake g++ make pkg-config git libhdf5-dev hdf5-tools libgsl-dev libeigen3-dev libtoml11-dev libcli11-dev
nlohmann-json3-dev libgtest-dev googletest gnuplot-nox libssl-dev jq"
missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
echo "bootstrap: installing missing Debian packages:$missing"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -qq
# shellcheck disable=SC2086
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $missing
