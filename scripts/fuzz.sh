#!/usr/bin/env bash
# Runs every fuzz target for N seconds on a copy of its seed corpus; exits 1 if any crashed.
set -uo pipefail
build=${1:-build-fuzz}
seconds=${2:-60}
status=0
for fmt in obj ply off stl gltf glb scene png; do
  corpus="$build/corpus/$fmt"
  crashes="$build/crashes/$fmt"
  mkdir -p "$corpus" "$crashes"
  cp -n tests/fuzz/corpus/$fmt/* "$corpus/" 2>/dev/null || true
  echo "fuzz $fmt: ${seconds}s"
  if ! "$build/bin/fuzz_$fmt" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 \
       -artifact_prefix="$crashes/" "$corpus" > "$build/fuzz_$fmt.log" 2>&1; then
    echo "fuzz $fmt: FAILED, see $build/fuzz_$fmt.log and $crashes/" >&2
    status=1
  fi
  tail -n 2 "$build/fuzz_$fmt.log"
done
exit $status
