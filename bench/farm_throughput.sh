#!/usr/bin/env bash
# Asset throughput of `kiln batch` on this machine, the figure the README's farm projections
# start from: N assets (the bundled bunny pair: normal + AO at SIZE², SAMPLES rays) run
#   1. as one task with one thread (one array element on a 1-CPU slot),
#   2. as two concurrent tasks with one thread each (two elements packed on the machine),
#   3. as one task with every core (one element on a whole node).
# Prints seconds and assets per hour for each.
#   bench/farm_throughput.sh [KILN] [N=8] [SIZE=1024] [SAMPLES=64]
set -euo pipefail
kiln="${1:-build/bin/kiln}" n="${2:-8}" size="${3:-1024}" samples="${4:-64}"
kiln="$(cd "$(dirname "$kiln")" && pwd)/$(basename "$kiln")"
samples_dir="$(cd "$(dirname "$0")/../samples" && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

jobs="$work/assets.jobs"
for i in $(seq 0 $((n - 1))); do
  # --samples differs per line by one seed so no two lines are the same bake.
  echo "bake --low '$samples_dir/bunny_low.obj' --high '$samples_dir/bunny.obj' --maps normal,ao --size $size --samples $samples --extrusion 0.005 --max-distance 0.02 --out out$i --quiet"
done > "$jobs"

now() { date +%s.%N; }
report() { awk -v what="$1" -v s="$2" -v n="$n" 'BEGIN { printf "%-34s %7.1f s  %7.0f assets/hour\n", what, s, n * 3600 / s }'; }

run_case() {
  rm -rf "$work"/out* "$jobs.status"
  local t0 t1
  t0="$(now)"
  "$@"
  t1="$(now)"
  echo "$t1 - $t0" | bc
}

echo "kiln batch throughput: $n assets, bunny normal + AO at ${size}², $samples AO rays, $(nproc) cores"
s="$(run_case "$kiln" batch "$jobs" --index 0 --count "$n" --threads 1 --force --quiet)"
report "1 task x 1 thread" "$s"
half=$(((n + 1) / 2))
s="$(run_case bash -c "'$kiln' batch '$jobs' --index 0 --count $half --threads 1 --force --quiet &
                       '$kiln' batch '$jobs' --index 1 --count $half --threads 1 --force --quiet; wait")"
report "2 concurrent tasks x 1 thread" "$s"
s="$(run_case "$kiln" batch "$jobs" --index 0 --count "$n" --threads 0 --force --quiet)"
report "1 task x $(nproc) threads" "$s"
