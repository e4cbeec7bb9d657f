"""Shared fixtures: the kiln executable (KILN_BINARY), the test data (KILN_TEST_DATA), the samples."""
import os
import pathlib
import subprocess

import pytest

HERE = pathlib.Path(__file__).resolve().parent
SOURCE = pathlib.Path(os.environ.get("KILN_SOURCE_DIR", HERE.parent.parent))


@pytest.fixture(scope="session")
def source_dir():
    return SOURCE


@pytest.fixture(scope="session")
def test_data():
    return pathlib.Path(os.environ.get("KILN_TEST_DATA", SOURCE / "tests" / "data"))


@pytest.fixture(scope="session")
def samples():
    return SOURCE / "samples"


@pytest.fixture(scope="session")
def kiln_binary():
    path = os.environ.get("KILN_BINARY")
    if not path or not os.access(path, os.X_OK):
        pytest.fail("KILN_BINARY must name the kiln executable (ctest sets it)")
    return path


@pytest.fixture(scope="session")
def run_kiln(kiln_binary):
    """Runs `kiln ARGS... --quiet`; fails the test unless it exits 0."""

    def run(*args):
        r = subprocess.run([kiln_binary, *map(str, args), "--quiet"], capture_output=True, text=True)
        assert r.returncode == 0, f"kiln {' '.join(map(str, args))} failed:\n{r.stderr}"
        return r

    return run


def files_of(directory):
    """{relative name: bytes} of every file under `directory`."""
    d = pathlib.Path(directory)
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def assert_same_files(a, b):
    fa, fb = files_of(a), files_of(b)
    assert sorted(fa) == sorted(fb), f"different files: {sorted(fa)} vs {sorted(fb)}"
    differ = [name for name in fa if fa[name] != fb[name]]
    assert not differ, f"files differ between {a} and {b}: {differ}"
