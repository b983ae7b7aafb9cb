#!/usr/bin/env bash
# Install mrfluid's build and run dependencies on Debian 12 (bookworm). Run as root.
# Idempotent: when every package is already installed, apt is not touched at all.
set -euo pipefail

export DEBIAN_FRONTEND=noninteractive

PACKAGES=(
  build-essential cmake ninja-build git
  libtbb-dev libeigen3-dev libhdf5-dev libspdlog-dev doctest-dev
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libbenchmark-dev
  python3 python3-h5py python3-matplotlib python3-numpy
  paraview python3-paraview
)

missing=()
for pkg in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)
  if [[ "$status" != "install ok installed" ]]; then
    missing+=("$pkg")
  fi
done

if (( ${#missing[@]} == 0 )); then
  echo "setup.sh: all ${#PACKAGES[@]} packages are already installed; nothing to do."
  exit 0
fi

if [[ $(id -u) -ne 0 ]]; then
  echo "setup.sh: missing packages: ${missing[*]}" >&2
  echo "setup.sh: installing them needs root; re-run as root (e.g. sudo bash scripts/setup.sh)." >&2
  exit 1
fi

echo "setup.sh: missing packages: ${missing[*]}"
echo "setup.sh: running apt-get update"
apt-get update
echo "setup.sh: installing ${#PACKAGES[@]} packages (${#missing[@]} missing)"
apt-get install -y --no-install-recommends "${PACKAGES[@]}"
echo "setup.sh: done; all packages installed."
