#!/bin/sh
# Install the Debian packages rebsim needs to build, test and draw, when missing.
# Used by every top-level make target; safe to run again (it does nothing when all are present).
# python3-*: the Python package and its tests (numpy, pytest, scipy as an oracle, h5py and pandas for
# datasets, matplotlib for examples/python, pip + setuptools + venv for `pip install ./python`).
set -eu
# Usage: sh scripts/install-deps.sh [--fuzz]   (--fuzz: also clang and its libFuzzer runtime, for make fuzz)
PKGS="cmake make gcc pkg-config libfftw3-dev libsndfile1-dev libgsl-dev libmatio-dev \
libplplot-dev plplot-driver-cairo libjansson-dev libcmocka-dev libsamplerate0-dev \
libmp3lame-dev libhdf5-dev zlib1g-dev hdf5-tools python3 python3-h5py python3-numpy python3-scipy libopenmpi-dev openmpi-bin \
python3-pytest python3-pandas python3-matplotlib python3-pip python3-setuptools python3-venv"
[ "${1:-}" = "--fuzz" ] && PKGS="$PKGS clang-14 libclang-rt-14-dev"
missing=""
for p in $PKGS; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done
[ -z "$missing" ] && exit 0
echo "rebsim: installing missing Debian packages:$missing"
if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# shellcheck disable=SC2086
$SUDO apt-get install -y -qq --no-install-recommends $missing
