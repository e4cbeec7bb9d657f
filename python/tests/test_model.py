"""kiln.Model: loading, from_arrays, the numpy views, shape and value errors, saving."""
import re

import numpy as np
import pytest

import kiln


def quad():
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float64)
    triangles = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int32)
    uvs = positions[:, :2] * 0.5 + 0.25
    return positions, triangles, uvs


def test_version_is_the_project_version(source_dir):
    text = (source_dir / "CMakeLists.txt").read_text()
    expected = re.search(r"project\(kiln VERSION ([0-9.]+)", text).group(1)
    assert kiln.__version__ == expected


def test_error_hierarchy():
    assert issubclass(kiln.Error, RuntimeError)
    assert issubclass(kiln.Cancelled, kiln.Error)


def test_from_arrays_round_trip_per_vertex_uvs():
    positions, triangles, uvs = quad()
    m = kiln.Model.from_arrays(positions, triangles, uvs=uvs, name="quad")
    assert m.triangle_count == 2 and m.vertex_count == 4
    (o,) = m.objects
    assert o.name == "quad"
    np.testing.assert_array_equal(o.positions, positions)
    np.testing.assert_array_equal(o.triangles, triangles)
    assert o.triangles.dtype == np.uint32
    # Per corner: row 3t + c is corner c of triangle t.
    np.testing.assert_array_equal(o.uvs(0), uvs[triangles.reshape(-1)])
    assert o.uvs(1) is None and not o.has_uvs(1)
    # No normals given: angle-weighted vertex normals, +z for this quad.
    np.testing.assert_allclose(o.normals, np.tile([0.0, 0.0, 1.0], (6, 1)))


def test_from_arrays_per_corner_uvs_and_normals():
    positions, triangles, _ = quad()
    corner_uvs = np.arange(12, dtype=np.float32).reshape(6, 2) / 12
    normals = np.tile([0.0, 0.0, 2.0], (6, 1))
    o = kiln.Model.from_arrays(positions, triangles, uvs=corner_uvs, normals=normals).objects[0]
    np.testing.assert_allclose(o.uvs(), corner_uvs.astype(np.float64))
    np.testing.assert_allclose(o.normals, np.tile([0.0, 0.0, 1.0], (6, 1)))  # normalized


def test_views_are_read_only_and_outlive_the_model():
    positions, triangles, uvs = quad()
    m = kiln.Model.from_arrays(positions, triangles, uvs=uvs)
    p = m.objects[0].positions
    assert not p.flags.writeable
    with pytest.raises(ValueError):
        p[0, 0] = 5
    del m
    np.testing.assert_array_equal(p, positions)  # the view keeps its snapshot alive


def test_save_and_load_round_trip(tmp_path):
    positions, triangles, uvs = quad()
    kiln.Model.from_arrays(positions, triangles, uvs=uvs).save(tmp_path / "q.obj")
    back = kiln.load(tmp_path / "q.obj")
    assert back.source.endswith("q.obj")
    o = back.objects[0]
    np.testing.assert_allclose(o.positions, positions)
    np.testing.assert_array_equal(o.triangles, triangles)
    np.testing.assert_allclose(o.uvs(0), uvs[triangles.reshape(-1)], atol=1e-6)


@pytest.mark.parametrize("positions, message", [
    (np.zeros((4, 2)), r"positions must be N×3, got shape \(4, 2\)"),
    (np.zeros(12), r"positions must be N×3, got shape \(12,\)"),
    (np.array([["a", "b", "c"]] * 4), r"positions must be N×3 of numbers"),
])
def test_positions_of_the_wrong_shape_or_type(positions, message):
    _, triangles, _ = quad()
    with pytest.raises(ValueError, match=message):
        kiln.Model.from_arrays(positions, triangles)


def test_triangles_of_the_wrong_shape_type_or_range():
    positions, triangles, uvs = quad()
    with pytest.raises(ValueError, match=r"triangles must be M×3, got shape \(2, 4\)"):
        kiln.Model.from_arrays(positions, np.zeros((2, 4), dtype=int))
    with pytest.raises(ValueError, match=r"triangles must be M×3 of integers"):
        kiln.Model.from_arrays(positions, triangles.astype(np.float64))
    with pytest.raises(ValueError, match=r"triangles: index 4 of triangle 1 is out of range \(4 positions\)"):
        kiln.Model.from_arrays(positions, [[0, 1, 2], [0, 2, 4]])
    with pytest.raises(ValueError, match=r"triangles: index -1 of triangle 0"):
        kiln.Model.from_arrays(positions, [[-1, 1, 2]])


def test_uvs_and_normals_of_the_wrong_shape_and_nan():
    positions, triangles, uvs = quad()
    with pytest.raises(ValueError, match=r"uvs must be N×2, got shape \(4, 3\)"):
        kiln.Model.from_arrays(positions, triangles, uvs=np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"uvs must be N×2 with N = 4 \(per vertex\) or 3M = 6 \(per corner\) rows, got 5"):
        kiln.Model.from_arrays(positions, triangles, uvs=np.zeros((5, 2)))
    with pytest.raises(ValueError, match=r"normals must be N×3"):
        kiln.Model.from_arrays(positions, triangles, normals=np.zeros((4, 2)))
    bad = positions.copy()
    bad[2, 1] = np.nan
    with pytest.raises(ValueError, match=r"positions: vertex 2 is not finite"):
        kiln.Model.from_arrays(bad, triangles)
    bad_uvs = uvs.copy()
    bad_uvs[3, 0] = np.inf
    with pytest.raises(ValueError, match=r"uvs: row 3 is not finite"):
        kiln.Model.from_arrays(positions, triangles, uvs=bad_uvs)


def test_missing_file_names_it(tmp_path):
    missing = tmp_path / "no-such-mesh.obj"
    with pytest.raises(kiln.Error, match="no-such-mesh.obj"):
        kiln.load(missing)
    with pytest.raises(kiln.Error, match="no-such-image.exr"):
        kiln.read_image(tmp_path / "no-such-image.exr")


def test_malformed_file_is_a_kiln_error(tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(kiln.Error, match="bad.obj"):
        kiln.load(bad)
