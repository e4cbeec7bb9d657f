"""Give the low bunny a fresh UV atlas, bake its normal and AO maps from the high bunny, write them.

    PYTHONPATH=build/python python3 examples/python/bake_example.py out [--size 1024]
"""
import argparse
import pathlib

import kiln

samples = pathlib.Path(__file__).resolve().parents[2] / "samples"
parser = argparse.ArgumentParser()
parser.add_argument("out")
parser.add_argument("--size", type=int, default=1024)
args = parser.parse_args()

low = kiln.load(samples / "bunny_low.obj")
atlas = kiln.param(low, size=args.size, reparam=True)  # replace its UVs with an LSCM atlas
print(f"{atlas['charts']} charts, utilization {atlas['utilization']:.3f}")

result = kiln.bake(low, ["normal", "ao"], high=samples / "bunny.obj", size=args.size, samples=64,
                   progress=lambda stage, fraction: print(f"\r{stage} {fraction:4.0%}", end="") or True)
print()
ao = result.maps["ao"]  # float32 H×W×1 numpy array, row 0 at the top
print(f"mean AO {ao.mean():.3f}")
out = pathlib.Path(args.out)
for path in result.write(out, report=out / "report.json", gltf=out / "bunny.glb"):
    print("wrote", path)
