#!/usr/bin/env bash
# Installs every Debian package Sky-Ear needs to build, test and benchmark.
# Idempotent: packages already present are skipped, so re-running is cheap.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libtorch-dev libopenblas0-openmp
  libgloo-dev  # headers that LibTorch's c10d ProcessGroupGloo.hpp includes (skyear train --distributed)
  libsndfile1-dev libsoxr-dev libeigen3-dev libhdf5-dev
  libspdlog-dev libfmt-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev libfftw3-dev
  gnuplot-nox
  libasound2-dev  # skyear-onboard --alsa: live capture from an ALSA device
  locales  # localedef: the comma-decimal locale the CSV tests read under
  python3-torch python3-torchaudio python3-h5py python3-numpy
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "install_deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# libtorch must use OpenBLAS: Debian's reference BLAS makes a training step ~9x slower.
blas=$(readlink -f /etc/alternatives/libblas.so.3-x86_64-linux-gnu 2>/dev/null || true)
case "$blas" in
  *openblas*) ;;
  *) echo "install_deps: warning: libblas.so.3 resolves to '${blas:-?}', not OpenBLAS" >&2 ;;
esac
