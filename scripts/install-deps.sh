#!/usr/bin/env bash
# Installs everything grainflow needs to build, test and run, from Debian 12 packages.
# Run as root (or with sudo). Safe to run again: apt-get skips what is already there.
# Usage: install-deps.sh [--with-viewers]
set -euo pipefail
if [ "$(id -u)" -ne 0 ]; then
  SUDO=sudo
else
  SUDO=
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends \
  build-essential cmake ninja-build pkg-config \
  libopencv-dev \
  libeigen3-dev \
  libfftw3-dev \
  libhdf5-dev hdf5-tools \
  matio-tools libmatio-dev \
  zlib1g-dev \
  catch2 \
  libcli11-dev \
  libtomlplusplus-dev \
  pybind11-dev python3-dev python3-numpy python3-pytest \
  libcairo2-dev \
  libnlopt-dev \
  >/dev/null
echo "grainflow: build dependencies installed"
# --with-viewers: ParaView's Python readers, for the test that opens every XDMF sidecar
# in them (xdmf_readers_test skips without them). Best effort: a machine without them
# still builds and tests.
if [ "${1:-}" = "--with-viewers" ]; then
  if $SUDO apt-get install -y -qq --no-install-recommends python3-paraview >/dev/null; then
    echo "grainflow: ParaView's readers installed"
  else
    echo "grainflow: python3-paraview could not be installed; xdmf_readers_test will skip"
  fi
fi
