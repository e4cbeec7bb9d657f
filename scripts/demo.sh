#!/usr/bin/env bash
# Bakes the bundled sample (Keenan Crane's Spot, with its artist UVs) into out/, and gives the
# UV-less Stanford bunny a spherical projection and bakes that too.
set -euo pipefail
kiln=${1:-build/bin/kiln}
out=${2:-out}
mkdir -p "$out"
"$kiln" info samples/spot.obj
"$kiln" bake --low samples/spot.obj --maps position,normal-object,coverage --size 1024 --supersample 4 --out "$out/spot"
"$kiln" param samples/bunny.obj -o "$out/bunny_spherical.obj" --method spherical
"$kiln" bake --low "$out/bunny_spherical.obj" --maps position,normal-object,coverage --size 1024 --out "$out/bunny"
echo "demo: maps written under $out/"
