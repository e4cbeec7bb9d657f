#!/usr/bin/env bash
# kiln submit and kiln batch through a real one-node Slurm (started by slurm_up.sh as a ctest
# fixture). Each check compares what the cluster wrote with a local untiled bake byte for byte.
#   farm_test.sh KILN ENV_FILE WORK_DIR CHECK
# CHECK: tiles | batch | cancel | failure (one ctest each).
set -euo pipefail
kiln="$1" env_file="$2" work="$3" check="$4"
here="$(cd "$(dirname "$0")" && pwd)"
samples="$(cd "$here/../../samples" && pwd)"
data="$(cd "$here/../data" && pwd)"
[ -f "$env_file" ] || { echo "FAIL: no Slurm: $env_file missing (slurm_up.sh did not run or failed)"; exit 1; }
# shellcheck disable=SC1090
source "$env_file"
sinfo -h -o %t >/dev/null || { echo "FAIL: the test Slurm does not answer (SLURM_CONF=$SLURM_CONF)"; exit 1; }
work="$work/$check"
rm -rf "$work" && mkdir -p "$work" && cd "$work"

fail() { echo "FAIL: $*"; exit 1; }
# Every file of the local bake is in the cluster's, byte for byte.
same_maps() {
  local a="$1" b="$2" n=0
  for f in "$a"/*.png "$a"/*.exr; do
    [ -f "$f" ] || continue
    cmp -s "$f" "$b/$(basename "$f")" || fail "$b/$(basename "$f") differs from the local bake's $f"
    n=$((n + 1))
  done
  [ "$n" -gt 0 ] || fail "the local bake $a wrote no map"
  echo "ok: $n maps of $b byte-identical to the local bake"
}
job_field() { scontrol show job -o "$1" | head -n 1 | tr ' ' '\n' | sed -n "s/^$2=//p"; }
# Waits until job $1 is in state $2 (60 s at most).
wait_state() {
  for _ in $(seq 1 120); do
    [ "$(job_field "$1" JobState)" = "$2" ] && return 0
    sleep 0.5
  done
  fail "job $1 never reached $2 (now $(job_field "$1" JobState))"
}
submit_ids() { sed -n "s/^$1 \([0-9]*\).*/\1/p" "$2"; }

bake=(bake --low "$samples/bunny_low.obj" --high "$samples/bunny.obj" --maps normal,ao,coverage --size 96
      --samples 16 --extrusion 0.005 --max-distance 0.02)

case "$check" in
tiles)
  # A tiled normal + AO bake through Slurm equals the local untiled one, and so does a light bake.
  "$kiln" "${bake[@]}" --out local --quiet
  "$kiln" submit --tiles 3 --max-running 2 --wait -- "${bake[@]}" --out farm | tee submit.log
  same_maps local farm
  for i in 0 1 2; do
    grep -q '"exit_code": 0' "farm/slurm/tiles.jobs.status/$i.json" || fail "tile $i's status is not exit 0"
  done
  # The scripts name kiln by its absolute path and ask for kiln's own memory estimate.
  grep -q "^exec '$kiln' 'batch'" farm/slurm/array.sbatch || fail "array.sbatch does not run $kiln batch"
  grep -q '^#SBATCH --mem=[0-9]*M$' farm/slurm/array.sbatch || fail "array.sbatch has no --mem estimate"
  # A tiled light bake (per-object irradiance and light maps of Blender's crate scene) too.
  light=(bake --scene "$data/blender/crate_scene.glb" --maps irradiance,lightmap --size 48 --samples 16 --per-object)
  "$kiln" "${light[@]}" --out light_local --quiet
  "$kiln" submit --tiles 4 --max-running 2 --wait -- "${light[@]}" --out light_farm | tee light_submit.log
  same_maps light_local light_farm
  ;;
batch)
  # A batch of several assets (geometry and light bakes), two lines per element: every status
  # 0, the maps as local bakes write them; a resubmission skips every line.
  cat > assets.jobs <<JOBS
# several assets, one bake each
bake --low '$samples/spot.obj' --maps position,normal-object --size 64 --out spot
bake --low '$samples/bunny_low.obj' --maps ao --samples 8 --size 64 --out bunny

bake --scene '$data/blender/crate_scene.glb' --maps irradiance,lightmap --size 32 --samples 16 --out crate
bake --low '$data/blender/suzanne.glb' --maps position --size 64 --out suzanne
JOBS
  "$kiln" submit --batch assets.jobs --count 2 --max-running 2 --wait | tee submit.log
  for i in 0 1 2 3; do
    grep -q '"exit_code": 0' "assets.jobs.status/$i.json" || fail "line $i's status is not exit 0: $(cat "assets.jobs.status/$i.json")"
  done
  "$kiln" bake --scene "$data/blender/crate_scene.glb" --maps irradiance,lightmap --size 32 --samples 16 --out crate_local --quiet
  same_maps crate_local crate
  "$kiln" bake --low "$samples/spot.obj" --maps position,normal-object --size 64 --out spot_local --quiet
  same_maps spot_local spot
  "$kiln" submit --batch assets.jobs --count 2 --wait > resubmit.log
  for i in 0 1 2 3; do
    grep -q '"skipped": true' "assets.jobs.status/$i.json" || fail "line $i ran again on resubmission"
  done
  echo "ok: resubmitted, every line skipped"
  ;;
cancel)
  # One tile cancelled mid-run (each tile takes about 12 s on one core): the merge never runs; resubmitted, only that tile bakes again
  # and the merged maps equal the local bake.
  slow=(bake --low "$samples/bunny_low.obj" --high "$samples/bunny.obj" --maps normal,ao --size 256
        --samples 16384 --extrusion 0.005 --max-distance 0.02)
  "$kiln" submit --tiles 2 --max-running 2 -- "${slow[@]}" --out farm > submit.log
  array="$(submit_ids array submit.log)" merge="$(submit_ids merge submit.log)"
  wait_state "${array}_1" RUNNING
  sleep 1
  scancel "${array}_1"
  wait_state "${array}_1" CANCELLED
  wait_state "${array}_0" COMPLETED
  for _ in $(seq 1 40); do [ "$(job_field "$merge" Reason)" = DependencyNeverSatisfied ] && break; sleep 0.5; done
  [ "$(job_field "$merge" JobState)" = PENDING ] || fail "merge job $merge is $(job_field "$merge" JobState), not PENDING"
  [ "$(job_field "$merge" Reason)" = DependencyNeverSatisfied ] || fail "merge job $merge waits for $(job_field "$merge" Reason)"
  scancel "$merge"
  echo "ok: tile 1 cancelled, merge $merge never ran (DependencyNeverSatisfied)"
  [ ! -f farm/normal.png ] || fail "a merged map exists though a tile was cancelled"
  grep -q '"exit_code": null' farm/slurm/tiles.jobs.status/1.json || fail "the cancelled tile's status does not say it never finished"
  "$kiln" submit --tiles 2 --max-running 2 --wait -- "${slow[@]}" --out farm > resubmit.log
  grep -q '"skipped": true' farm/slurm/tiles.jobs.status/0.json || fail "tile 0 was baked again on resubmission"
  grep -q '"skipped": false' farm/slurm/tiles.jobs.status/1.json || fail "tile 1 was not baked again"
  "$kiln" "${slow[@]}" --out local --quiet
  same_maps local farm
  ;;
failure)
  # A tile whose input is missing fails its element with the message in its status file and
  # log; the merge never runs; kiln merge by hand refuses.
  missing=(bake --low "$work/missing.obj" --maps position --size 64)
  "$kiln" submit --tiles 2 -- "${missing[@]}" --out farm > submit.log
  array="$(submit_ids array submit.log)" merge="$(submit_ids merge submit.log)"
  wait_state "${array}_0" FAILED
  wait_state "${array}_1" FAILED
  for _ in $(seq 1 40); do [ "$(job_field "$merge" Reason)" = DependencyNeverSatisfied ] && break; sleep 0.5; done
  [ "$(job_field "$merge" Reason)" = DependencyNeverSatisfied ] || fail "merge job $merge waits for $(job_field "$merge" Reason)"
  [ "$(job_field "$merge" JobState)" = PENDING ] || fail "merge job $merge is $(job_field "$merge" JobState)"
  scancel "$merge"
  grep -q '"exit_code": 1' farm/slurm/tiles.jobs.status/0.json || fail "tile 0's status is not exit 1"
  grep -q 'missing.obj' farm/slurm/tiles.jobs.status/0.json || fail "tile 0's status does not name missing.obj: $(cat farm/slurm/tiles.jobs.status/0.json)"
  grep -q 'missing.obj' farm/slurm/tile-"${array}"_0.out || fail "tile 0's Slurm log does not name missing.obj"
  echo "ok: both elements FAILED naming missing.obj, merge $merge never ran"
  if "$kiln" merge farm > merge.log 2>&1; then fail "kiln merge accepted a bake without tiles"; fi
  echo "ok: kiln merge refuses: $(tail -n 1 merge.log)"
  ;;
*) fail "unknown check $check" ;;
esac
echo "PASS: $check"
