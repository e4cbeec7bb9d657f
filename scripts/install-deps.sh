#!/usr/bin/env bash
# Installs the Debian 12 packages kiln builds against, only those missing.
# Idempotent and quiet when everything is present; apt-get update runs only when needed.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libopenmesh-dev libcgal-dev libeigen3-dev libembree-dev libopenimageio-dev openimageio-tools libpng-dev
  libtinygltf-dev libtbb-dev libcli11-dev nlohmann-json3-dev libnanoflann-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  pybind11-dev python3-dev python3-numpy python3-pytest
  # three.js (r111), embedded in the glTF viewer pages (kiln view); chromium renders them in the tests.
  libjs-three chromium
  # xxHash: the content hashes of kiln batch's stamps.
  libxxhash-dev
  # ISA-L's igzip: the PNG writer's deflate (raster/src/image_png.cpp).
  libisal-dev
  # libdeflate: bench/deflate_bench only (zlib, libdeflate and igzip on the PNG writer's bytes).
  libdeflate-dev
  # A one-node Slurm that the farm tests (ctest -L slurm) start on this machine: kiln submit
  # submits job arrays to it (tests/slurm/).
  slurm-wlm munge
)

# node and npm run the Khronos glTF validator in the tests (a node from elsewhere, e.g.
# NodeSource, which bundles npm, is used as it is).
command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "install-deps: missing packages: ${missing[*]} (run as root, or install them)" >&2
    exit 1
  fi
  echo "install-deps: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# The Khronos glTF validator (npm package gltf-validator, pinned) in /opt/kiln-tools, where
# tests/pipeline/test_gltf_outputs.cpp looks for it (or in $KILN_GLTF_VALIDATOR). Without it,
# or without network, that test is skipped with a message; the rest of the suite runs.
validator_dir=/opt/kiln-tools
validator_version=2.0.0-dev.3.10
if [ ! -f "$validator_dir/node_modules/gltf-validator/package.json" ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "install-deps: the glTF validator is not in $validator_dir (run as root to install it; its test is skipped)" >&2
  else
    echo "install-deps: installing gltf-validator $validator_version into $validator_dir" >&2
    mkdir -p "$validator_dir"
    npm install --prefix "$validator_dir" --no-audit --no-fund --loglevel=error "gltf-validator@$validator_version" >/dev/null ||
      echo "install-deps: npm could not install gltf-validator (offline?); its test is skipped" >&2
  fi
fi
