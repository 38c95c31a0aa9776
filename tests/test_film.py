import os

import numpy as np
import OpenEXR
import pytest
from PIL import Image

from holorender.core.colors import linear_to_srgb, srgb_to_linear
from holorender.errors import InputError, OutputError
from holorender.renderer.film import (check_output_path, composite_background, read_exr,
                                      save_image, to_srgb8)


def random_image(h=5, w=7, seed=0):
    rng = np.random.default_rng(seed)
    return {
        "rgb": (rng.random((h, w, 3)) * 4).astype(np.float32),  # radiance above 1 must survive
        "alpha": rng.random((h, w)).astype(np.float32),
        "albedo": rng.random((h, w, 3)).astype(np.float32),
        "normal": (rng.random((h, w, 3)) * 2 - 1).astype(np.float32),
        "depth": (rng.random((h, w)) * 100).astype(np.float32),
    }


def test_exr_round_trip_is_exact_with_alpha_and_aovs(tmp_path):
    img = random_image()
    aovs = {k: img[k] for k in ("albedo", "normal", "depth")}
    path = save_image(tmp_path / "out.exr", img["rgb"], img["alpha"], aovs, exposure=3.0)
    back = read_exr(path)
    assert set(back) == {"rgb", "alpha", "albedo", "normal", "depth"}
    for key, value in img.items():
        assert back[key].dtype == np.float32
        np.testing.assert_array_equal(back[key], value)  # exposure not applied, FLOAT not HALF

    with OpenEXR.File(str(path), separate_channels=True) as exr:
        channels = exr.channels()
        assert set(channels) == {"R", "G", "B", "A", "albedo.R", "albedo.G", "albedo.B",
                                 "normal.X", "normal.Y", "normal.Z", "depth.Z"}
        assert all(ch.type() == OpenEXR.FLOAT for ch in channels.values())
        assert exr.header()["compression"] == OpenEXR.ZIP_COMPRESSION


def test_exr_without_alpha_or_aovs(tmp_path):
    rgb = random_image()["rgb"]
    back = read_exr(save_image(tmp_path / "plain.EXR", rgb))
    assert set(back) == {"rgb"}
    np.testing.assert_array_equal(back["rgb"], rgb)


def test_read_exr_errors_name_the_file(tmp_path):
    with pytest.raises(InputError, match="missing.exr: no such file"):
        read_exr(tmp_path / "missing.exr")
    bad = tmp_path / "bad.exr"
    bad.write_bytes(b"not an exr")
    with pytest.raises(InputError, match="bad.exr: not a readable EXR"):
        read_exr(bad)
    depth_only = tmp_path / "depth_only.exr"
    OpenEXR.File({}, {"Z": np.zeros((2, 2), np.float32)}).write(str(depth_only))
    with pytest.raises(InputError, match="depth_only.exr: EXR has no channel R, G, B"):
        read_exr(depth_only)


@pytest.mark.parametrize("linear, code", [
    (0.0, 0), (1.0, 255), (0.5, 188), (0.0031308, 10),
    (0.002, 7),        # linear segment: 12.92 * 0.002 * 255 = 6.59
    (0.2, 124),        # power segment: (1.055 * 0.2 ** (1 / 2.4) - 0.055) * 255 = 123.6
    (-1.0, 0), (7.0, 255), (np.nan, 0),
])
def test_srgb_encoding_of_known_values(linear, code):
    rgb = np.full((1, 1, 3), linear, np.float32)
    assert to_srgb8(rgb).tolist() == [[[code] * 3]]


def test_srgb_is_continuous_at_the_segment_boundary():
    below, above = np.float32(0.0031308) * np.float32([1 - 1e-6, 1 + 1e-6])
    assert abs(linear_to_srgb(below) - linear_to_srgb(above)) < 1e-6


def test_srgb_decoding_inverts_the_encoding():
    linear = np.linspace(0, 1, 1001)
    assert np.allclose(srgb_to_linear(linear_to_srgb(linear)), linear, atol=1e-6)


def test_exposure_plus_one_doubles_linear():
    rgb = np.array([[[0.1, 0.25, 0.4]]], np.float32)
    np.testing.assert_array_equal(to_srgb8(rgb, exposure=1.0), to_srgb8(2 * rgb))
    np.testing.assert_array_equal(to_srgb8(rgb, exposure=-2.0), to_srgb8(rgb / 4))


def test_png_rgb_with_exposure(tmp_path):
    rgb = np.full((2, 3, 3), 0.25, np.float32)
    path = save_image(tmp_path / "out.png", rgb, exposure=1.0)
    with Image.open(path) as im:
        assert im.mode == "RGB" and im.size == (3, 2)
        assert im.info.get("Software") == "holorender"
        assert np.asarray(im).tolist() == [[[188] * 3] * 3] * 2


def test_png_rgba_is_unpremultiplied(tmp_path):
    # premultiplied edge pixel: colour 0.5 at coverage 0.25 is stored as 0.125
    rgb = np.array([[[0.125, 0.125, 0.125], [1.0, 0.0, 0.5], [0.3, 0.3, 0.3]]], np.float32)
    alpha = np.array([[0.25, 1.0, 0.0]], np.float32)
    path = save_image(tmp_path / "out.png", rgb, alpha)
    with Image.open(path) as im:
        assert im.mode == "RGBA"
        pixels = np.asarray(im)
    assert pixels[0, 0].tolist() == [188, 188, 188, 64]   # 0.125 / 0.25 = 0.5 -> 188
    assert pixels[0, 1].tolist() == [255, 0, 188, 255]
    assert pixels[0, 2].tolist() == [0, 0, 0, 0]          # no coverage: no colour


def test_composite_background():
    rgb = np.array([[[0.125, 0.0, 0.0], [0.0, 0.0, 0.0]]], np.float32)
    alpha = np.array([[0.25, 0.0]], np.float32)
    out = composite_background(rgb, alpha, (0.0, 1.0, 0.5))
    np.testing.assert_allclose(out, [[[0.125, 0.75, 0.375], [0.0, 1.0, 0.5]]])


@pytest.mark.parametrize("name", ["out.jpg", "out.tiff", "out"])
def test_unknown_extension(tmp_path, name):
    path = tmp_path / name
    suffix = os.path.splitext(name)[1]
    message = f"{path}: unknown image type '{suffix}' (expected .png or .exr)"
    with pytest.raises(InputError) as e:
        check_output_path(path)
    assert str(e.value) == message
    with pytest.raises(InputError, match="unknown image type"):
        save_image(path, np.zeros((1, 1, 3), np.float32))
    assert not path.exists()


def test_check_output_path_accepts_good_paths(tmp_path):
    assert check_output_path(str(tmp_path / "a.png")) == tmp_path / "a.png"
    assert check_output_path(tmp_path / "a.Exr") == tmp_path / "a.Exr"


def test_missing_output_folder(tmp_path):
    path = tmp_path / "no" / "such" / "out.png"
    with pytest.raises(InputError, match="out.png: folder .* does not exist"):
        check_output_path(path)


def test_output_path_is_a_folder(tmp_path):
    (tmp_path / "x.png").mkdir()
    with pytest.raises(InputError, match="is a folder"):
        check_output_path(tmp_path / "x.png")


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root can write anywhere")
def test_unwritable_output_folder(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        with pytest.raises(InputError, match="is not writable"):
            check_output_path(folder / "out.png")
    finally:
        folder.chmod(0o755)


@pytest.mark.parametrize("name", ["out.png", "out.exr"])
def test_failed_write_leaves_existing_file_and_no_temp_files(tmp_path, monkeypatch, name):
    path = tmp_path / name
    path.write_bytes(b"previous image")

    def broken(*args, **kwargs):
        raise OSError("disk full")

    # fail in the middle of writing the image data, after the temp file was opened
    monkeypatch.setattr(Image.Image, "save", broken)
    monkeypatch.setattr(OpenEXR.File, "write", broken)
    with pytest.raises(OutputError, match=f"^{path}: cannot write: disk full$"):
        save_image(path, np.ones((2, 2, 3), np.float32))
    assert path.read_bytes() == b"previous image"
    assert os.listdir(tmp_path) == [name]


def test_successful_write_replaces_file_and_leaves_no_temp_files(tmp_path):
    path = tmp_path / "out.png"
    path.write_bytes(b"previous image")
    save_image(path, np.ones((2, 2, 3), np.float32))
    with Image.open(path) as im:
        assert np.asarray(im).min() == 255
    assert os.listdir(tmp_path) == ["out.png"]


def test_shape_mismatch_is_a_value_error(tmp_path):
    with pytest.raises(ValueError, match="alpha must have shape"):
        save_image(tmp_path / "a.exr", np.zeros((2, 2, 3), np.float32), np.zeros((3, 2), np.float32))
    with pytest.raises(ValueError, match="unknown AOV 'color'"):
        save_image(tmp_path / "a.exr", np.zeros((2, 2, 3), np.float32),
                   aovs={"color": np.zeros((2, 2, 3), np.float32)})
