"""kiln.read_image / kiln.write_image, and the OpenImageIO module found beside the extension."""
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import kiln


def test_exr_float_round_trip(tmp_path):
    a = np.random.default_rng(1).normal(size=(7, 5, 3)).astype(np.float32) * 10
    kiln.write_image(tmp_path / "a.exr", a)
    b = kiln.read_image(tmp_path / "a.exr")
    assert b.dtype == np.float32 and b.shape == (7, 5, 3)
    np.testing.assert_array_equal(a, b)


def test_tiff_and_gray_float64(tmp_path):
    a = np.linspace(0, 1, 6 * 4).reshape(6, 4)
    kiln.write_image(tmp_path / "g.tif", a)
    b = kiln.read_image(tmp_path / "g.tif")
    assert b.shape == (6, 4, 1)
    np.testing.assert_allclose(b[..., 0], a, atol=1e-7)


def test_png_uint8_round_trip_linear_and_srgb(tmp_path):
    a = np.arange(256, dtype=np.uint8).reshape(16, 16)
    rgba = np.stack([a, a[::-1], a.T, a], axis=-1)
    kiln.write_image(tmp_path / "l.png", rgba)
    np.testing.assert_array_equal(np.round(kiln.read_image(tmp_path / "l.png") * 255), rgba)
    # sRGB: integers are file values; reading decodes colour to linear (alpha stays).
    kiln.write_image(tmp_path / "s.png", rgba, srgb=True)
    s = kiln.read_image(tmp_path / "s.png")
    lin = rgba[..., :3] / 255.0
    expected = np.where(lin <= 0.04045, lin / 12.92, ((lin + 0.055) / 1.055) ** 2.4)
    np.testing.assert_allclose(s[..., :3], expected, atol=1e-6)
    np.testing.assert_allclose(s[..., 3], rgba[..., 3] / 255.0, atol=1e-7)


def test_png_float_is_16_bit(tmp_path):
    a = np.random.default_rng(2).random((8, 8, 3)).astype(np.float32)
    kiln.write_image(tmp_path / "f.png", a)
    b = kiln.read_image(tmp_path / "f.png")
    np.testing.assert_allclose(b, np.round(a * 65535) / 65535, atol=1e-7)


def test_wrong_shapes_and_types(tmp_path):
    with pytest.raises(ValueError, match=r"image must be H×W or H×W×C, got shape \(2, 2, 2, 2\)"):
        kiln.write_image(tmp_path / "x.exr", np.zeros((2, 2, 2, 2), np.float32))
    with pytest.raises(ValueError, match=r"image must be H×W or H×W×C, got shape \(5,\)"):
        kiln.write_image(tmp_path / "x.exr", np.zeros(5, np.float32))
    with pytest.raises(ValueError, match=r"got shape \(0, 3, 3\)"):
        kiln.write_image(tmp_path / "x.exr", np.zeros((0, 3, 3), np.float32))
    with pytest.raises(ValueError, match="dtype complex128"):
        kiln.write_image(tmp_path / "x.exr", np.zeros((2, 2), np.complex128))
    assert not list(tmp_path.iterdir())


def test_write_errors_name_the_file(tmp_path):
    with pytest.raises(kiln.Error, match="nodir"):
        kiln.write_image(tmp_path / "nodir" / "x.png", np.zeros((2, 2), np.float32))


def test_image_module_is_loaded_from_beside_the_extension(tmp_path):
    """Without KILN_IMAGE_MODULE an EXR read loads the package's own libkiln_image_oiio.so."""
    package = pathlib.Path(kiln.__file__).parent
    assert (package / "libkiln_image_oiio.so").is_file()
    kiln.write_image(tmp_path / "m.exr", np.ones((2, 2, 3), np.float32))
    script = (
        "import sys, kiln\n"
        "assert kiln.read_image(sys.argv[1]).shape == (2, 2, 3)\n"
        "maps = open('/proc/self/maps').read().split('\\n')\n"
        "print([l.split()[-1] for l in maps if 'libkiln_image_oiio' in l][0])\n")
    env = {k: v for k, v in os.environ.items() if k != "KILN_IMAGE_MODULE"}
    r = subprocess.run([sys.executable, "-c", script, str(tmp_path / "m.exr")], env=env,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert pathlib.Path(r.stdout.strip()).resolve() == (package / "libkiln_image_oiio.so").resolve()
