"""kiln.param against `kiln param`."""
import json

import numpy as np
import pytest

import kiln


def test_param_writes_uvs_and_returns_the_report(test_data):
    model = kiln.load(test_data / "meshes" / "woody.obj")
    assert not model.objects[0].has_uvs(0)
    stages = []
    report = kiln.param(model, size=512, progress=lambda stage, f: stages.append((stage, f)))
    o = model.objects[0]
    uvs = o.uvs(0)
    assert uvs.shape == (3 * o.triangle_count, 2)
    assert np.all(np.isfinite(uvs)) and uvs.min() >= 0 and uvs.max() <= 1
    assert report["method"] == "lscm" and report["uv_set"] == 0
    assert report["width"] == 512 and report["height"] == 512
    assert report["charts"] >= 1
    assert 0.2 < report["utilization"] <= 1
    assert report["triangles"] == model.triangle_count
    assert stages and all(isinstance(s, str) and 0 <= f <= 1 for s, f in stages)


def test_param_matches_the_cli(tmp_path, test_data, run_kiln):
    mesh = test_data / "meshes" / "woody.obj"
    run_kiln("param", mesh, "-o", tmp_path / "cli.obj", "--size", "256x128", "--padding", "2",
             "--report", tmp_path / "cli.json")
    model = kiln.load(mesh)
    report = kiln.param(model, size="256x128", padding=2)
    model.save(tmp_path / "py.obj")
    assert (tmp_path / "py.obj").read_bytes() == (tmp_path / "cli.obj").read_bytes()
    cli = json.loads((tmp_path / "cli.json").read_text())
    for r in (cli, report):
        r.pop("seconds")
    assert report == cli


def test_param_pack_options(test_data):
    model = kiln.load(test_data / "meshes" / "suzanne.obj")
    report = kiln.param(model, size=256, reparam=True, pack_rotate="none", pack_effort=2)
    assert report["pack"] == {"rotate": "none", "effort": 2,
                              "utilization_by_effort": report["pack"]["utilization_by_effort"]}
    assert len(report["pack"]["utilization_by_effort"]) == 2
    assert report["seam_length"] > 0
    with pytest.raises(ValueError, match="pack_rotate"):
        kiln.param(model, pack_rotate="45")
    with pytest.raises(ValueError, match="pack_effort"):
        kiln.param(model, pack_effort=0)


def test_param_projection_and_size_forms(test_data):
    model = kiln.load(test_data / "meshes" / "woody.obj")
    report = kiln.param(model, method="spherical", size=(64, 32), axis="0,1,0")
    assert report["charts"] is None and (report["width"], report["height"]) == (64, 32)
    assert model.objects[0].has_uvs(0)


def test_param_keeps_existing_uvs_unless_reparam(test_data):
    model = kiln.load(test_data / "meshes" / "spot.obj")
    before = model.objects[0].uvs(0)
    with pytest.warns(RuntimeWarning, match="kept"):
        report = kiln.param(model, size=256)
    assert report["objects_kept"] == 1
    np.testing.assert_array_equal(model.objects[0].uvs(0), before)
    report = kiln.param(model, method="planar", size=256, reparam=True)
    assert report["objects_kept"] == 0
    assert not np.array_equal(model.objects[0].uvs(0), before)


def test_param_bad_arguments(test_data):
    model = kiln.load(test_data / "meshes" / "woody.obj")
    with pytest.raises(ValueError, match="method: unknown value 'magic'"):
        kiln.param(model, method="magic")
    with pytest.raises(ValueError, match="size"):
        kiln.param(model, size="12xx")
    with pytest.raises(ValueError, match="size: must be within 1..16384"):
        kiln.param(model, size=0)
    with pytest.raises(ValueError, match="lightmap needs an atlas method"):
        kiln.param(model, method="planar", lightmap=True)
    with pytest.raises(ValueError, match="axis: must not be the zero vector"):
        kiln.param(model, method="planar", axis=(0, 0, 0))
    assert not model.objects[0].has_uvs(0)


def test_cancelled_param_leaves_the_model_unchanged(test_data):
    model = kiln.load(test_data / "meshes" / "woody.obj")
    with pytest.raises(kiln.Cancelled):
        kiln.param(model, progress=lambda stage, f: False)
    assert not model.objects[0].has_uvs(0)
