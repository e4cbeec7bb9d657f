"""kiln.bake and kiln.bake_scene against `kiln bake`: the same flags give the same bytes."""
import json
import os
import threading
import time

import numpy as np
import pytest

import kiln
from conftest import assert_same_files, files_of

GEOMETRY_MAPS = "normal,ao,position"


@pytest.fixture(scope="module")
def bunny(samples):
    return kiln.load(samples / "bunny_low.obj"), kiln.load(samples / "bunny.obj")


def test_geometry_bake_is_byte_identical_to_the_cli(tmp_path, samples, run_kiln):
    low, high = samples / "bunny_low.obj", samples / "bunny.obj"
    run_kiln("bake", "--low", low, "--high", high, "--maps", GEOMETRY_MAPS, "--size", 64, "--samples", 16,
             "--out", tmp_path / "cli", "--out-gltf", tmp_path / "cli" / "baked.glb")
    # Paths, as the CLI takes them.
    r = kiln.bake(str(low), GEOMETRY_MAPS.split(","), high=str(high), size=64, samples=16)
    written = r.write(tmp_path / "py", gltf=tmp_path / "py" / "baked.glb")
    assert [os.path.basename(p) for p in written] == ["normal.png", "ao.png", "position.exr", "baked.glb"]
    assert_same_files(tmp_path / "cli", tmp_path / "py")
    # Loaded models, threads and a progress callback change nothing.
    r = kiln.bake(kiln.load(low), GEOMETRY_MAPS, high=kiln.load(high), size=64, samples=16, threads=1,
                  progress=lambda stage, f: True)
    r.write(tmp_path / "py2", gltf=tmp_path / "py2" / "baked.glb")
    assert_same_files(tmp_path / "cli", tmp_path / "py2")


def test_geometry_bake_flags_map_as_the_cli(tmp_path, samples, run_kiln):
    low, high = samples / "bunny_low.obj", samples / "bunny.obj"
    run_kiln("bake", "--low", low, "--high", high, "--maps", "normal,height,ao", "--size", 32,
             "--extrusion", 0.01, "--max-distance", 0.05, "--normal-y", "-", "--height-range", "-0.01,0.01",
             "--target-error", 0.05, "--max-samples", 64, "--padding", 2, "--padding-mode", "jump",
             "--supersample", 2, "--format", "exr", "--out", tmp_path / "cli")
    r = kiln.bake(low, ["normal", "height", "ao"], high=high, size=32, extrusion=0.01, max_distance=0.05,
                  normal_y="-", height_range=(-0.01, 0.01), target_error=0.05, max_samples=64, padding=2,
                  padding_mode="jump", supersample=2)
    r.write(tmp_path / "py", format="exr")
    assert_same_files(tmp_path / "cli", tmp_path / "py")


def test_solid_bake_flags_map_as_the_cli(tmp_path, samples, run_kiln):
    low = samples / "spot.obj"
    run_kiln("bake", "--low", low, "--maps", "solid", "--size", 64, "--solid", "wood", "--solid-frequency", 7,
             "--solid-octaves", 3, "--solid-lacunarity", 2.5, "--solid-gain", 0.6, "--solid-seed", 9,
             "--solid-colors", "0.6,0.4,0.2:0.2,0.1,0.05", "--solid-axis", "0,1,0", "--out", tmp_path / "cli")
    r = kiln.bake(low, ["solid"], size=64, solid="wood", solid_frequency=7, solid_octaves=3, solid_lacunarity=2.5,
                  solid_gain=0.6, solid_seed=9, solid_colors=((0.6, 0.4, 0.2), (0.2, 0.1, 0.05)), solid_axis=(0, 1, 0))
    r.write(tmp_path / "py")
    assert_same_files(tmp_path / "cli", tmp_path / "py")
    assert r.report["maps"][0]["octaves"]["requested"] == 3
    with pytest.raises(ValueError, match="solid"):
        kiln.bake(low, ["solid"], size=16, solid="plaid")


def test_ao_footprint_maps_as_the_cli(tmp_path, samples, run_kiln):
    low = samples / "spot.obj"
    run_kiln("bake", "--low", low, "--maps", "ao", "--size", 32, "--samples", 16, "--ao-footprint", 0.25,
             "--out", tmp_path / "cli")
    r = kiln.bake(low, ["ao"], size=32, samples=16, ao_footprint=0.25)
    r.write(tmp_path / "py")
    assert_same_files(tmp_path / "cli", tmp_path / "py")
    centre = kiln.bake(low, ["ao"], size=32, samples=16, ao_footprint=0)
    assert not np.array_equal(centre.maps["ao"], r.maps["ao"])
    with pytest.raises(ValueError, match="ao_footprint"):
        kiln.bake(low, ["ao"], size=16, ao_footprint=-1)


def write_normal_mapped_quad(d):
    """A unit quad (low.obj) and the same quad with an MTL normal map tilted 20 degrees (high.obj)."""
    import math
    import struct
    import zlib
    d.mkdir(parents=True, exist_ok=True)
    quad = ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
            "f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n")
    (d / "low.obj").write_text(quad)
    (d / "high.obj").write_text("mtllib high.mtl\nusemtl detail\n" + quad)
    (d / "high.mtl").write_text("newmtl detail\nnorm tilt.png\n")
    a = math.radians(20)
    texel = bytes([round(255 * (0.5 + 0.5 * math.sin(a))), 128, round(255 * (0.5 + 0.5 * math.cos(a)))])
    raw = b"".join(b"\x00" + texel * 4 for _ in range(4))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    (d / "tilt.png").write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 4, 4, 8, 2, 0, 0, 0))
                                 + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
    return d / "low.obj", d / "high.obj"


def test_high_normal_map_keyword_maps_as_the_cli(tmp_path, run_kiln):
    low, high = write_normal_mapped_quad(tmp_path / "in")
    for flag, keyword in (("on", "on"), ("off", "off"), ("off", False)):
        cli, py = tmp_path / f"cli_{flag}", tmp_path / f"py_{flag}_{keyword}"
        run_kiln("bake", "--low", low, "--high", high, "--maps", "normal,normal-object", "--size", 16,
                 "--high-normal-map", flag, "--out", cli)
        r = kiln.bake(low, ["normal", "normal-object"], high=high, size=16, high_normal_map=keyword)
        r.write(py)
        assert_same_files(cli, py)
        assert r.report["maps"][0]["high_normal_map"] == (flag == "on")
    assert r.report["maps"][0].get("high_normal_map_materials") is None
    on = kiln.bake(low, ["normal"], high=high, size=16)  # on by default
    assert on.report["maps"][0]["high_normal_map_materials"] == ["detail"]
    n = on.maps["normal"][8, 8] * 2 - 1
    assert abs(np.degrees(np.arctan2(n[0], n[2])) - 20) < 0.5
    with pytest.raises(ValueError, match="high_normal_map"):
        kiln.bake(low, ["normal"], high=high, size=16, high_normal_map="maybe")


def test_gltf_outputs_are_byte_identical_to_the_cli(tmp_path, test_data, run_kiln):
    """Blender-exported files: material transfer, --pack-orm and a light bake's MOZ_lightmap glb."""
    blender = test_data / "blender"
    low, high = blender / "rock_low.glb", blender / "rock_high.glb"
    maps = "normal,ao,base-color,roughness,metallic"
    run_kiln("bake", "--low", low, "--high", high, "--maps", maps, "--size", 32, "--samples", 8,
             "--out", tmp_path / "cli", "--out-gltf", tmp_path / "cli" / "rock.glb", "--pack-orm")
    r = kiln.bake(str(low), maps, high=str(high), size=32, samples=8)
    r.write(tmp_path / "py", gltf=tmp_path / "py" / "rock.glb", pack_orm=True)
    assert "orm.png" in files_of(tmp_path / "py")
    assert_same_files(tmp_path / "cli", tmp_path / "py")
    scene = blender / "crate_scene.glb"
    run_kiln("bake", "--scene", scene, "--maps", "irradiance", "--size", 16, "--samples", 4,
             "--out", tmp_path / "cli_light", "--out-gltf", tmp_path / "cli_light" / "lit.glb")
    lit = kiln.bake_scene(str(scene), "irradiance", size=16, samples=4)
    lit.write(tmp_path / "py_light", gltf=tmp_path / "py_light" / "lit.glb")
    assert "lit.glb" in files_of(tmp_path / "py_light")
    assert_same_files(tmp_path / "cli_light", tmp_path / "py_light")


def test_bake_result_maps_and_report(tmp_path, bunny):
    low, high = bunny
    r = kiln.bake(low, ["position", "ao"], high=high, size=64, samples=16)
    assert r.kind == "geometry" and list(r.maps) == ["position", "ao"]
    pos = r.maps["position"]
    assert pos.dtype == np.float32 and pos.shape == (64, 64, 3)
    assert pos.base is not None and not pos.flags.writeable  # a view of the result's pixels
    ao = r.maps["ao"]
    assert ao.ndim == 3 and ao.shape[:2] == (64, 64) and 0 <= ao.min() and ao.max() <= 1
    report = r.report
    assert [m["name"] for m in report["maps"]] == ["position", "ao"]
    json.dumps(report)
    # The in-memory values are the file's (position.exr is float).
    r.write(tmp_path)
    np.testing.assert_array_equal(kiln.read_image(tmp_path / "position.exr"), pos)
    del r
    assert np.isfinite(pos).all()  # the view keeps the result alive


def test_light_bake_is_byte_identical_to_the_cli(tmp_path, run_kiln):
    scene = write_scene(tmp_path)
    run_kiln("bake", "--scene", scene, "--maps", "irradiance,lightmap", "--size", 32, "--samples", 8,
             "--out", tmp_path / "cli")
    r = kiln.bake_scene(str(scene), ["irradiance", "lightmap"], size=32, samples=8)
    assert r.kind == "light" and sorted(r.maps) == ["irradiance", "lightmap"]
    assert r.maps["irradiance"].shape == (32, 32, 3) and r.maps["irradiance"].max() > 0
    assert "generated" in r.message
    r.write(tmp_path / "py")
    assert "lightmap-uvs.glb" in files_of(tmp_path / "py")
    assert_same_files(tmp_path / "cli", tmp_path / "py")
    # A loaded scene, and a few more flags.
    run_kiln("bake", "--scene", scene, "--maps", "irradiance", "--size", 16, "--samples", 4, "--per-light",
             "--bounces", 1, "--uv-set", 0, "--env-color", "0.1,0.2,0.3", "--out", tmp_path / "cli2")
    r = kiln.bake_scene(kiln.load_scene(scene, env_color=(0.1, 0.2, 0.3)), "irradiance", size=16, samples=4,
                        per_light=True, bounces=1, uv_set=0)
    assert "irradiance_bulb" in r.maps
    assert r.report["rays"] > 0 and "plan" in r.report
    r.write(tmp_path / "py2")
    assert_same_files(tmp_path / "cli2", tmp_path / "py2")


def test_light_denoise_and_seed_match_the_cli(tmp_path, run_kiln):
    scene = write_scene(tmp_path)
    run_kiln("bake", "--scene", scene, "--maps", "irradiance", "--size", 32, "--samples", 8, "--env-color",
             "0.2,0.2,0.2", "--seed", 5, "--denoise", "--out", tmp_path / "cli")
    r = kiln.bake_scene(kiln.load_scene(scene, env_color=(0.2, 0.2, 0.2)), "irradiance", size=32, samples=8,
                        seed=5, denoise=True)
    d = r.report["denoise"]
    assert d["samples"] == [4, 4] and d["seeds"][0] == 5
    assert 0 < d["normalized_rmse_after"] < d["normalized_rmse_before"]
    r.write(tmp_path / "py")
    assert_same_files(tmp_path / "cli", tmp_path / "py")
    other = kiln.bake_scene(kiln.load_scene(scene, env_color=(0.2, 0.2, 0.2)), "irradiance", size=32, samples=8,
                            seed=6, denoise=True)
    assert not np.array_equal(other.maps["irradiance"], r.maps["irradiance"])
    with pytest.raises(ValueError, match="denoise"):
        kiln.bake_scene(str(scene), "irradiance", size=16, samples=8, target_error=0.1, denoise=True)
    with pytest.raises(ValueError, match="seed"):
        kiln.bake_scene(str(scene), "irradiance", size=16, samples=8, seed=-1)


def test_light_target_rmse_matches_the_cli(tmp_path, run_kiln):
    scene = write_scene(tmp_path)
    for name, flags, kwargs in [("plain", [], {}), ("denoised", ["--denoise"], {"denoise": True})]:
        run_kiln("bake", "--scene", scene, "--maps", "irradiance", "--size", 32, "--env-color", "0.2,0.2,0.2",
                 "--target-rmse", 0.01, *flags, "--out", tmp_path / ("cli_" + name))
        r = kiln.bake_scene(kiln.load_scene(scene, env_color=(0.2, 0.2, 0.2)), "irradiance", size=32,
                            target_rmse=0.01, **kwargs)
        r.write(tmp_path / ("py_" + name))
        assert_same_files(tmp_path / ("cli_" + name), tmp_path / ("py_" + name))
        if kwargs:
            rounds = r.report["denoise"]["rounds"]
            assert rounds[-1][1] <= 0.01 and rounds[-1][1] == r.report["denoise"]["normalized_rmse_after"]
        else:
            assert r.report["target_passes"][-1][1] <= 0.01
            assert r.report["samples_per_texel"]["max"] > r.report["samples_per_texel"]["mean"]
    with pytest.raises(ValueError, match="target_rmse"):
        kiln.bake_scene(str(scene), "irradiance", size=16, target_rmse=-1)
    with pytest.raises(ValueError, match="two adaptive targets"):
        kiln.bake_scene(str(scene), "irradiance", size=16, target_rmse=0.01, target_error=0.1)


def test_light_footprint_matches_the_cli(tmp_path, run_kiln):
    scene = write_scene(tmp_path)
    run_kiln("bake", "--scene", scene, "--maps", "irradiance", "--size", 32, "--samples", 8, "--light-footprint", 0.5,
             "--out", tmp_path / "cli")
    r = kiln.bake_scene(str(scene), "irradiance", size=32, samples=8, footprint=0.5)
    r.write(tmp_path / "py")
    assert_same_files(tmp_path / "cli", tmp_path / "py")
    centre = kiln.bake_scene(str(scene), "irradiance", size=32, samples=8, footprint=0)
    assert not np.array_equal(centre.maps["irradiance"], r.maps["irradiance"])
    with pytest.raises(ValueError, match="footprint"):
        kiln.bake_scene(str(scene), "irradiance", size=16, samples=8, footprint=5)


def write_scene(d):
    """A floor (2×2, UVs) under a point light, with a box on it casting a shadow."""
    n = 8
    xs = np.linspace(-1, 1, n + 1)
    positions = np.array([[x, 0.0, z] for z in xs for x in xs])
    uvs = np.array([[(x + 1) / 2, (1 - z) / 2] for z in xs for x in xs])
    tris = []
    for j in range(n):
        for i in range(n):
            a, b, c, e = j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i
            tris += [[a, e, c], [a, c, b]]  # counter-clockwise seen from +y
    kiln.Model.from_arrays(positions, tris, uvs=uvs, name="floor").save(d / "floor.obj")
    box_p = np.array([[x, y, z] for x in (-0.2, 0.2) for y in (0.0, 0.4) for z in (-0.2, 0.2)])
    box_t = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
             [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    kiln.Model.from_arrays(box_p, box_t, name="box").save(d / "box.obj")
    scene = d / "scene.json"
    scene.write_text(json.dumps({
        "objects": [{"file": "floor.obj", "name": "floor"},
                    {"file": "box.obj", "name": "box", "receive": False}],
        "lights": [{"type": "point", "name": "bulb", "intensity": 20, "position": [0.3, 1.5, 0.2]}],
    }))
    return scene


def test_progress_false_cancels_and_writes_nothing(tmp_path, bunny):
    low, high = bunny
    calls = []

    def stop(stage, fraction):
        calls.append(stage)
        return False

    with pytest.raises(kiln.Cancelled):
        kiln.bake(low, ["ao"], high=high, size=64, samples=16, progress=stop)
    assert len(calls) == 1
    with pytest.raises(kiln.Cancelled):
        kiln.bake_scene(write_scene(tmp_path), size=16, samples=4, progress=stop)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["box.obj", "floor.obj", "scene.json"]


def test_exception_in_progress_propagates(bunny):
    low, high = bunny

    def boom(stage, fraction):
        raise ZeroDivisionError("from the callback")

    with pytest.raises(ZeroDivisionError, match="from the callback"):
        kiln.bake(low, ["ao"], high=high, size=32, samples=8, progress=boom)


def test_other_threads_run_during_a_bake(bunny):
    low, high = bunny
    count = 0
    stop = threading.Event()

    def counter():
        nonlocal count
        while not stop.is_set():
            count += 1

    t = threading.Thread(target=counter)
    t.start()
    time.sleep(0.05)
    before = count
    start = time.perf_counter()
    r = kiln.bake(low, ["ao"], high=high, size=256, samples=64)
    seconds = time.perf_counter() - start
    during = count - before
    stop.set()
    t.join()
    assert r.maps["ao"].shape[:2] == (256, 256)
    assert seconds > 0.05
    # With the GIL held for the bake the counter would stand still.
    assert during > 10000, f"counter advanced {during} times in a {seconds:.2f} s bake"


def test_unknown_and_misplaced_maps(bunny):
    low, high = bunny
    with pytest.raises(kiln.Error, match="unknown map 'shiny'"):
        kiln.bake(low, ["ao", "shiny"], high=high, size=16)
    with pytest.raises(ValueError, match="irradiance is a lighting map"):
        kiln.bake(low, ["irradiance"], size=16)
    with pytest.raises(ValueError, match="ao is a geometry map"):
        kiln.bake_scene(low, ["ao"], size=16)
    with pytest.raises(ValueError, match="normal needs high"):
        kiln.bake(low, ["normal"], size=16)
    with pytest.raises(ValueError, match="two ways to bound rays"):
        kiln.bake(low, ["normal"], high=high, size=16, extrusion=0.1, front=0.1)
    with pytest.raises(ValueError, match="target_error and target_rmse"):
        kiln.bake(low, ["ao"], size=16, target_error=0.1, target_rmse=0.1)
    with pytest.raises(ValueError, match="padding 40 is larger than size 16"):
        kiln.bake(low, ["ao"], size=16, padding=40)


def test_writing_into_a_file_fails_and_leaves_no_file(tmp_path, bunny):
    low, _ = bunny
    r = kiln.bake(low, ["ao"], size=16, samples=4)
    blocker = tmp_path / "out"
    blocker.write_text("not a directory")
    with pytest.raises(kiln.Error, match="out: exists and is not a directory"):
        r.write(blocker)
    assert blocker.read_text() == "not a directory"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
    # A report path inside a missing directory: the maps are written, the report fails atomically.
    with pytest.raises(kiln.Error, match="report.json"):
        r.write(tmp_path / "maps", report=tmp_path / "missing" / "report.json")
    assert not (tmp_path / "missing").exists()
    assert all(not p.name.startswith(".") and "tmp" not in p.name for p in (tmp_path / "maps").iterdir())


# Two quads: object "a" in UDIM tile 1001 (material "Dark Oak"), object "b" in tile 1002 ("metal").
UDIM_OBJ = """v 0 0 0
v 1 0 0.25
v 1 1 0
v 0 1 0.125
v 2 0 0
v 3 0 0.25
v 3 1 0
v 2 1 0.125
vt 0.125 0.125
vt 0.875 0.125
vt 0.875 0.875
vt 0.125 0.875
vt 1.125 0.125
vt 1.875 0.125
vt 1.875 0.875
vt 1.125 0.875
o a
usemtl Dark Oak
f 1/1 2/2 3/3
f 1/1 3/3 4/4
o b
usemtl metal
f 5/5 6/6 7/7
f 5/5 7/7 8/8
"""


def test_udim_and_split_by_map_as_the_cli(tmp_path, run_kiln):
    mesh = tmp_path / "two.obj"
    mesh.write_text(UDIM_OBJ)
    run_kiln("bake", "--low", mesh, "--maps", "position,coverage", "--size", 16, "--udim", "--split-by", "material",
             "--out", tmp_path / "cli", "--report", tmp_path / "cli" / "report.json")
    r = kiln.bake(mesh, "position,coverage", size=16, udim=True, split_by="material")
    assert sorted(r.maps) == ["Dark_Oak/coverage.1001", "Dark_Oak/position.1001", "metal/coverage.1002",
                              "metal/position.1002"]
    assert r.maps["metal/coverage.1002"].shape == (16, 16, 1)
    assert [p["tile"] for p in r.report["parts"]] == [1001, 1002]
    r.write(tmp_path / "py", report=tmp_path / "py" / "report.json")
    fa, fb = files_of(tmp_path / "cli"), files_of(tmp_path / "py")
    assert sorted(fa) == sorted(fb)
    assert all(fa[name] == fb[name] for name in fa if name != "report.json")  # the report has timings
    u = kiln.bake(mesh, "position", size=16, udim=True)
    assert sorted(u.maps) == ["position.1001", "position.1002"]
    with pytest.raises(ValueError, match="split_by"):
        kiln.bake(mesh, "position", size=16, split_by="object")
    with pytest.raises(kiln.Error, match="glTF has no UDIM tiles"):
        u.write(tmp_path / "x", gltf=tmp_path / "x" / "x.glb")


def test_write_html_writes_the_report_page_last(tmp_path, samples):
    r = kiln.bake(str(samples / "bunny_low.obj"), ["ao"], size=32, samples=8)
    written = r.write(tmp_path / "out", html=tmp_path / "report.html")
    assert [os.path.basename(p) for p in written] == ["ao.png", "report.html"]
    page = (tmp_path / "report.html").read_text()
    assert '<img class="map" alt="ao" width="32" height="32" src="data:image/png;base64,' in page
    assert str(r.report["maps"][0]["rays"]) in page
