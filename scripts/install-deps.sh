#!/usr/bin/env bash
# Installs every build and test dependency of glass from Debian 12's packages.
# Idempotent: packages already present are skipped by apt-get; safe to re-run.
set -euo pipefail

PKGS=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libsuitesparse-dev libceres-dev libopenmesh-dev libtorch-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  libcgal-demo nlohmann-json3-dev libspectra-dev libopenblas0-pthread
  # the command line (CLI11) and the Python module (pybind11, pytest, scipy), issue 17
  libcli11-dev pybind11-dev python3-dev python3-pytest python3-scipy
  # notebooks/ (issues 7, 17): Debian's Python 3 with the plotting and notebook packages, Jupyter
  python3-numpy python3-matplotlib python3-sklearn python3-nbformat python3-nbclient
  python3-ipykernel jupyter-notebook jupyter-nbconvert
  # mpirun glass augment / compare (issue 18): Open MPI
  libopenmpi-dev openmpi-bin
)

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if ((${#missing[@]})); then
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all packages present"
fi
