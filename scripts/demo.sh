#!/usr/bin/env bash
# The demo: every stage once on the bundled samples (samples/README.md), into out/.
set -euo pipefail
kiln=${1:-build/bin/kiln}
out=${2:-out}
mkdir -p "$out"
step() { echo; echo "== $*"; }

step "Spot (artist UVs): geometry maps"
"$kiln" info samples/spot.obj
"$kiln" bake --low samples/spot.obj --maps position,normal-object,coverage --size 1024 --supersample 4 --out "$out/spot"

step "Stanford bunny (no UVs): an automatic atlas, then maps into it"
"$kiln" param samples/bunny.obj -o "$out/bunny_atlas.obj" --size 1024 --report "$out/bunny_atlas.json" --preview "$out/bunny_atlas.png"
"$kiln" bake --low "$out/bunny_atlas.obj" --maps position,normal-object,coverage --size 1024 --out "$out/bunny_atlas_maps"

step "High to low: the 69k bunny baked onto its 2k decimation (Blender-compatible ray settings)"
"$kiln" bake --low samples/bunny_low.obj --high samples/bunny.obj --maps normal,ao,coverage --size 1024 \
  --extrusion 0.005 --max-distance 0.01 --ao-distance 0.05 --samples 64 \
  --report "$out/bunny_low/report.json" --out-gltf "$out/bunny_low/bunny_low_baked.glb" --out "$out/bunny_low"

step "A solid texture: marble veins through Spot, continuous across every UV seam"
"$kiln" bake --low samples/spot.obj --maps solid --solid marble --solid-frequency 6 --solid-colors 0.8,0.75,0.7:0.15,0.1,0.1 \
  --size 1024 --supersample 4 --out "$out/spot_marble"

step "A Blender export: its embedded base colour transferred, a complete glb with packed ORM"
"$kiln" info tests/data/blender/rock_high.glb
"$kiln" bake --low tests/data/blender/rock_low.glb --high tests/data/blender/rock_high.glb \
  --maps base-color,normal,ao,roughness,metallic --size 512 --samples 32 --pack-orm \
  --out-gltf "$out/rock/rock.glb" --out "$out/rock"

step "Lighting: Spot under a uniform sky, direct and one bounce"
"$kiln" bake --low samples/spot.obj --env-color 1,0.9,0.8 --maps irradiance,lightmap --size 512 --samples 32 --bounces 1 --out "$out/spot_light"

echo; echo "demo: everything written under $out/"
