"""examples/python/bake_example.py runs (README's "Use as a library" shows it)."""
import subprocess
import sys

import kiln


def test_bake_example_runs(tmp_path, source_dir):
    example = source_dir / "examples" / "python" / "bake_example.py"
    r = subprocess.run([sys.executable, str(example), str(tmp_path / "out"), "--size", "64"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert names == ["ao.png", "bunny.glb", "normal.png", "report.json"], names
    assert "utilization" in r.stdout
    assert kiln.read_image(tmp_path / "out" / "ao.png").shape[:2] == (64, 64)
