#!/usr/bin/env bash
# Runs the benchmarks and prints their tables with the machine they ran on.
# Usage: scripts/bench.sh BUILD_DIR [--full]   (--full adds the 1M-triangle atlas and 1024-sample AO)
set -euo pipefail
build=${1:-build}
full=${2:-}
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
echo; echo "== UV atlases (param_bench)"; "$build/bin/param_bench" ${full:+--big}
echo; echo "== rasterization (raster_bench)"; "$build/bin/raster_bench" 1
echo; echo "== golden bunny pair against Blender 3.4 (golden_compare)"
if [ -n "$full" ]; then "$build/bin/golden_compare" 1024 e0.01 --max-samples 1024; else "$build/bin/golden_compare" 1024 --no-ao; fi
echo; echo "== the baker against raw Embree on the same rays (embree_throughput)"; "$build/bin/embree_throughput" 1024 32
echo; echo "== AO error vs time (ao_curve)"; "$build/bin/ao_curve" ${full:---quick}
echo; echo "== 2M-triangle bake memory (memory_2m)"; "$build/bin/memory_2m"
