"""Image files: the PNG writer against two independent decoders, JPEG through OpenCV."""

from __future__ import annotations

import io

import cv2
import numpy as np
from PIL import Image
import pytest

from toolkit.images import encode_png, read_rgb, write_png

RNG = np.random.default_rng(7)
IMAGES = {
    "rgb": RNG.integers(0, 256, (37, 53, 3), dtype=np.uint8),
    "rgba": RNG.integers(0, 256, (9, 11, 4), dtype=np.uint8),
    "grey": RNG.integers(0, 256, (20, 30), dtype=np.uint8),
    "one pixel": np.array([[[255, 0, 7]]], np.uint8),
    "flat": np.full((64, 48, 3), 200, np.uint8),
    "two halves": RNG.integers(0, 256, (640, 600, 3), dtype=np.uint8),  # over PARALLEL_FROM: deflated on two threads
}


@pytest.mark.parametrize("name", IMAGES)
def test_png_decodes_to_the_same_pixels_in_pillow_and_opencv(name):
    image = IMAGES[name]
    data = encode_png(image)
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(data))), image)
    decoded = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if image.ndim == 3:  # OpenCV decodes BGR(A)
        decoded = cv2.cvtColor(decoded, cv2.COLOR_BGR2RGB if image.shape[2] == 3 else cv2.COLOR_BGRA2RGBA)
    assert np.array_equal(decoded, image)


def test_png_of_renders_is_no_larger_than_opencvs_by_more_than_5_percent(gl):
    # The deflate is ISA-L's (4-5x zlib's fastest level): on the toolkit's own frames, faithful and
    # ink, its files stay within 5% of OpenCV's zlib level-1 run-length PNGs (ink frames smaller).
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.presets import preset_style
    from toolkit.rendering.renderer import Renderer

    with Renderer(gl, 1024, 768) as renderer:
        for name in ("sphere-482", "bamboo"):
            gpu = renderer.upload(get_mesh(name))
            for preset in ("faithful", "ink"):
                image = renderer.render(gpu, preset_style(preset), Camera())
                ok, theirs = cv2.imencode(".png", image[..., ::-1])
                assert ok and len(encode_png(image)) <= 1.05 * len(theirs), (name, preset)
            gpu.release()


def test_png_rows_are_filtered_before_deflating():
    # A smooth gradient with noise, like paper: the Sub filter must actually predict, so the file
    # is well under the same deflate of the unfiltered rows (0.56x here; 1x if the filter did nothing).
    from isal import isal_zlib

    y, x = np.mgrid[0:192, 0:256]
    image = np.clip(np.stack([x, y, x + y], -1) * 0.5 + RNG.normal(0, 2, (192, 256, 3)), 0, 255).astype(np.uint8)
    unfiltered = np.c_[np.zeros((192, 1), np.uint8), image.reshape(192, -1)]  # filter type None per row
    deflate = isal_zlib.compressobj(1, isal_zlib.DEFLATED, 15)
    assert len(encode_png(image)) <= 0.7 * len(deflate.compress(unfiltered.tobytes()) + deflate.flush())


@pytest.mark.parametrize("bad", [np.zeros((4, 4, 3), np.float32), np.zeros((4, 4, 2), np.uint8), np.zeros(4, np.uint8)])
def test_png_refuses_what_it_cannot_encode(bad):
    with pytest.raises(ValueError, match="PNG needs uint8"):
        encode_png(bad)


def test_write_png_and_jpeg_keep_the_channel_order(tmp_path):
    image = np.zeros((16, 16, 3), np.uint8)
    image[..., 0] = 250  # red
    write_png(tmp_path / "red.png", image)
    write_png(tmp_path / "red.jpg", image)
    assert np.array_equal(read_rgb(tmp_path / "red.png"), image)
    assert np.abs(read_rgb(tmp_path / "red.jpg").astype(int) - image).max() <= 3


def _cut_out(mode: str) -> Image.Image:
    """A 32x32 stroke (grey 30) on transparency whose colour is stored black, as brush PNGs are."""
    rgba = np.zeros((32, 32, 4), np.uint8)
    rgba[8:24, 8:24] = (30, 30, 30, 255)
    rgba[8:24, 4:8] = (30, 30, 30, 128)  # half-covered: halfway to white
    return Image.fromarray(rgba).convert(mode)


@pytest.mark.parametrize("mode", ["RGBA", "LA"])
def test_transparent_pixels_read_as_white_paper(tmp_path, mode):
    # IMREAD_COLOR dropped the alpha and kept the stored black: a cut-out brush stroke became a solid black square.
    path = tmp_path / "brush.png"
    _cut_out(mode).save(path)
    image = read_rgb(path)
    assert image.shape == (32, 32, 3)
    assert (image[0, 0] == 255).all() and (image[16, 16] == 30).all()
    assert abs(int(image[16, 5, 0]) - round(30 * 128 / 255 + 255 * 127 / 255)) <= 1


def test_a_16_bit_cut_out_reads_as_its_8_bit_one(tmp_path):
    rgba = np.asarray(_cut_out("RGBA")).astype(np.uint16) * 257
    cv2.imwrite(str(tmp_path / "deep.png"), rgba[..., [2, 1, 0, 3]])
    _cut_out("RGBA").save(tmp_path / "flat.png")
    assert np.array_equal(read_rgb(tmp_path / "deep.png"), read_rgb(tmp_path / "flat.png"))


def test_a_palette_colour_key_is_transparent_too(tmp_path):
    grey = np.full((16, 16), 200, np.uint8)
    grey[4:12, 4:12] = 0  # index 0 is the colour key: transparent, not black
    image = Image.fromarray(grey, "L").convert("P")
    image.save(tmp_path / "keyed.png", transparency=0)
    out = read_rgb(tmp_path / "keyed.png")
    assert (out[8, 8] == 255).all() and (out[0, 0] == 200).all()


def test_an_image_past_pillows_pixel_limit_reads_as_any_other(tmp_path, monkeypatch, recwarn):
    # The header check for transparency raised Pillow's DecompressionBombError (a traceback) on a
    # 192-megapixel painting scan, and would have warned past half that. The limit shrunk to 100
    # pixels stands in for the scan.
    from PIL import Image as PILImage

    monkeypatch.setattr(PILImage, "MAX_IMAGE_PIXELS", 100)
    grey = RNG.integers(0, 256, (32, 48), dtype=np.uint8)
    cv2.imwrite(str(tmp_path / "grey.png"), grey)
    cv2.imwrite(str(tmp_path / "deep.png"), grey.astype(np.uint16) * 257)
    _cut_out("RGBA").save(tmp_path / "cut.png")
    assert np.array_equal(read_rgb(tmp_path / "grey.png"), np.dstack([grey] * 3))
    assert np.array_equal(read_rgb(tmp_path / "deep.png"), np.dstack([grey] * 3))
    assert (read_rgb(tmp_path / "cut.png")[0, 0] == 255).all()
    assert not recwarn.list
