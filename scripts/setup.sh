#!/usr/bin/env bash
# Installs everything libafm needs from Debian 12 packages (run as root).
#   scripts/setup.sh          build + run dependencies (with pybind11 and numpy for the
#                             Python package)
#   scripts/setup.sh --test   also the test-only tools (clang for fuzzing, python3 for the
#                             independent generator and table checks, gnuplot,
#                             LAMMPS for the DEM cross-check, Chromium for the report test,
#                             python3-h5py for the .h5 baseline of bench_h5,
#                             python3-pytest for the Python package's tests)
# Safe to run again: apt-get skips what is already installed.
set -euo pipefail
want_test=0
for a in "$@"; do
  case "$a" in
    --test) want_test=1 ;;
    -h|--help) sed -n 2,9p "$0"; exit 0 ;;
    *) echo "setup.sh: unknown option '$a' (expected --test)" >&2; exit 1 ;;
  esac
done
pkgs=(build-essential cmake pkg-config
      libeigen3-dev libgsl-dev libceres-dev libcli11-dev libfmt-dev
      libgtest-dev libgmock-dev libbenchmark-dev
      zlib1g-dev libzip-dev libdeflate-dev libfast-float-dev libhdf5-dev
      nlohmann-json3-dev libtomlplusplus-dev libssl-dev gnuplot-nox
      pybind11-dev python3-dev python3-numpy)
if [ "$want_test" = 1 ]; then
  pkgs+=(clang libclang-rt-14-dev lammps chromium python3 python3-h5py python3-pytest)
fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup.sh: all ${#pkgs[@]} packages already installed"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
