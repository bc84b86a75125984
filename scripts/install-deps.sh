#!/usr/bin/env bash
# Installs everything agglo's build, tests, examples and plots need, from Debian's packages. Run as root (or with sudo).
set -euo pipefail
# OpenMPI is optional for the build (agglo-study under mpirun); the tests run the MPI path when it is there.
packages=(build-essential cmake libeigen3-dev libnanoflann-dev catch2 libfmt-dev libopenmpi-dev openmpi-bin)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
