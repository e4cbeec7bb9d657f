"""The Python module's overhead over the kiln executable on one bake (default: a 2048² normal + AO
bake of samples/bunny_low.obj from samples/bunny.obj, 16 AO samples).

Both sides do the same work: load the two meshes from their files, bake, write the maps. The CLI
is timed as a whole process (`kiln bake ... --quiet`); Python in process, after `import kiln`
(the interpreter's and numpy's start-up are a constant, printed apart). Runs alternate CLI and
Python so that load from other work on the machine falls on both alike; the medians are
compared, and each run's files are checked to be byte-identical. CPU seconds (user + system, all
threads) are printed beside the wall times: on a machine shared with other work they vary less.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py --kiln build/bin/kiln [--runs 3]
"""
import argparse
import os
import resource
import pathlib
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--kiln", default=os.environ.get("KILN_BINARY", str(ROOT / "build" / "bin" / "kiln")))
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--size", type=int, default=2048)
    p.add_argument("--samples", type=int, default=16)
    p.add_argument("--maps", default="normal,ao")
    p.add_argument("--low", default=str(ROOT / "samples" / "bunny_low.obj"))
    p.add_argument("--high", default=str(ROOT / "samples" / "bunny.obj"))
    a = p.parse_args()

    start = time.perf_counter()
    import kiln  # noqa: E402  (timed: the module's import, numpy included)
    import_seconds = time.perf_counter() - start

    work = pathlib.Path(tempfile.mkdtemp(prefix="kiln-python-overhead-"))
    cli_times, py_times, cli_cpu, py_cpu = [], [], [], []

    def cpu(who):
        u = resource.getrusage(who)
        return u.ru_utime + u.ru_stime

    try:
        for run in range(a.runs):
            for side in ("cli", "python") if run % 2 == 0 else ("python", "cli"):
                out = work / f"{side}{run}"
                t0 = time.perf_counter()
                if side == "cli":
                    c0 = cpu(resource.RUSAGE_CHILDREN)
                    subprocess.run([a.kiln, "bake", "--low", a.low, "--high", a.high, "--maps", a.maps,
                                    "--size", str(a.size), "--samples", str(a.samples), "--out", str(out),
                                    "--quiet"], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                    cli_times.append(time.perf_counter() - t0)
                    cli_cpu.append(cpu(resource.RUSAGE_CHILDREN) - c0)
                else:
                    c0 = cpu(resource.RUSAGE_SELF)
                    r = kiln.bake(a.low, a.maps, high=a.high, size=a.size, samples=a.samples)
                    r.write(out)
                    del r
                    py_times.append(time.perf_counter() - t0)
                    py_cpu.append(cpu(resource.RUSAGE_SELF) - c0)
                wall, cpus = (cli_times, cli_cpu) if side == "cli" else (py_times, py_cpu)
                print(f"run {run + 1} {side:6s} {wall[-1]:8.3f} s  cpu {cpus[-1]:8.3f} s", flush=True)
            same = all((work / f"cli{run}" / f.name).read_bytes() == f.read_bytes()
                       for f in (work / f"python{run}").iterdir())
            if not same:
                print(f"run {run + 1}: the files differ between CLI and Python", file=sys.stderr)
                return 1
            shutil.rmtree(work / f"cli{run}")
            shutil.rmtree(work / f"python{run}")
    finally:
        shutil.rmtree(work, ignore_errors=True)

    med = statistics.median
    print(f"bake --maps {a.maps} --size {a.size} --samples {a.samples}, {a.runs} runs each, alternating")
    for name, wall, cpus in (("cli", cli_times, cli_cpu), ("python", py_times, py_cpu)):
        print(f"{name:7s} wall median {med(wall):8.3f} s (min {min(wall):.3f}, max {max(wall):.3f})"
              f"   cpu median {med(cpus):8.3f} s (min {min(cpus):.3f})")
    pct = lambda p, c: f"{100 * (p - c) / c:+.2f} %"
    print(f"overhead: wall {pct(med(py_times), med(cli_times))} (medians), {pct(min(py_times), min(cli_times))} (minima); "
          f"cpu {pct(med(py_cpu), med(cli_cpu))} (medians), {pct(min(py_cpu), min(cli_cpu))} (minima)")
    print(f"import kiln: {import_seconds:.3f} s once per process (not in the times above)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
