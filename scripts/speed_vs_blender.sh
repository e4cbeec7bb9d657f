#!/usr/bin/env bash
# Issue 5's speed targets, measured side by side on this machine: kiln and Blender 3.4 bake the
# golden bunny pair (tests/data/golden) with the same ray settings.
#   1. 2048² tangent-space normal map: the whole `kiln bake` process against Blender's bake call
#      (and its whole process), median of 3 runs each.
#   2. 1024² AO: kiln with each of AO_FLAGS (';'-separated flag sets; whole process, median of 3, RMSE
#      against Blender's 1024-sample reference printed) against Blender's 256-sample bake call,
#      whose RMSE against the same reference is 0.0054 (tests/data/golden/README.md).
# Usage: scripts/speed_vs_blender.sh [BUILD_DIR=build] [AO_FLAGS="--target-rmse 0.0045;--target-error 0.02"]
#        (needs `blender`)
set -euo pipefail
build=${1:-build}
ao_flags=${2:---target-rmse 0.0045;--target-error 0.02}
kiln=$build/bin/kiln
g=tests/data/golden
high=tests/data/meshes/stanford-bunny.obj
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
command -v blender >/dev/null || { echo "speed_vs_blender: blender is not installed (apt-get install blender)" >&2; exit 1; }

wall() { local t0 t1; t0=$(date +%s.%N); "$@" >"$tmp/log" 2>&1; t1=$(date +%s.%N); awk "BEGIN{printf \"%.3f\", $t1 - $t0}"; }
ratio() { awk "BEGIN{printf \"%.2f\", $1 / $2}"; }
median3() { printf '%s\n' "$@" | sort -g | sed -n 2p; }
blender_run() {
  blender -b --factory-startup -P scripts/blender/bake_golden.py -- --low $g/bunny_low.obj --high $high "$@"
}

echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
k=(); b=(); bp=()
for i in 1 2 3; do
  k+=("$(wall "$kiln" bake --quiet --low $g/bunny_low.obj --high $high --maps normal --size 2048 \
         --extrusion 0.005 --max-distance 0.01 --out "$tmp/kiln_normal")")
  t=$(wall blender_run --type NORMAL --size 2048 --samples 1 --out "$tmp/blender_normal.png")
  bp+=("$t")
  b+=("$(grep -o 'bake_seconds [0-9.]*' "$tmp/log" | cut -d' ' -f2)")
done
kn=$(median3 "${k[@]}"); bn=$(median3 "${b[@]}"); bpn=$(median3 "${bp[@]}")
echo "normal 2048²: kiln whole process ${kn} s; Blender bake call ${bn} s, whole process ${bpn} s;" \
     "kiln is $(ratio "$bn" "$kn")x faster than the bake call"

blender_run --type AO --size 1024 --samples 256 --out "$tmp/blender_ao.png" >"$tmp/log" 2>&1
ba=$(grep -o 'bake_seconds [0-9.]*' "$tmp/log" | cut -d' ' -f2)
IFS=';' read -ra flag_sets <<<"$ao_flags"
for flags in "${flag_sets[@]}"; do
  # shellcheck disable=SC2086  # a flag set is several words
  # Median of three: one run moves by 10-20 % with the machine's drift.
  kr=()
  for i in 1 2 3; do
    kr+=("$(wall "$kiln" bake --quiet --low $g/bunny_low.obj --high $high --maps ao --size 1024 --extrusion 0.005 \
            --max-distance 0.01 --ao-distance 0.05 $flags --out "$tmp/kiln_ao")")
  done
  ka=$(median3 "${kr[@]}")
  rmse=$("$build/bin/golden_compare" --ao-image "$tmp/kiln_ao/ao.png" | grep -o 'RMSE [0-9.]*' | cut -d' ' -f2)
  echo "ao 1024²: kiln $flags, whole process ${ka} s, RMSE $rmse; Blender 256 samples bake call ${ba} s" \
       "(RMSE 0.0054); kiln takes $(ratio "$ka" "$ba") of Blender's time"
done
