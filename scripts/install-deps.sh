#!/usr/bin/env bash
# Installs the Debian 12 packages kiln builds against, only those missing.
# Idempotent and quiet when everything is present; apt-get update runs only when needed.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libopenmesh-dev libcgal-dev libeigen3-dev libembree-dev libopenimageio-dev openimageio-tools libpng-dev
  libtinygltf-dev libtbb-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  pybind11-dev python3-dev python3-numpy python3-pytest
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing packages: ${missing[*]} (run as root, or install them)" >&2
  exit 1
fi
echo "install-deps: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
