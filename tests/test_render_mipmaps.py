"""CPU-built mip levels: llvmpipe's own filter, and the same frames as the driver's mipmaps."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.mesh import textures
from toolkit.rendering import mipmaps

SHAPES = [(512, 512), (16, 256), (64, 8), (1, 64), (8, 1)]


def _driver_levels(ctx, image: np.ndarray) -> list[np.ndarray]:
    """Levels 1.. that glGenerateMipmap makes of `image` on this driver."""
    texture = ctx.texture((image.shape[1], image.shape[0]), 3, np.ascontiguousarray(image).tobytes())
    texture.build_mipmaps()
    levels, (w, h), level = [], texture.size, 0
    while w > 1 or h > 1:
        level, w, h = level + 1, max(w // 2, 1), max(h // 2, 1)
        levels.append(np.frombuffer(texture.read(level=level, alignment=1), np.uint8).reshape(h, w, 3))
    texture.release()
    return levels


def test_chain_halves_down_to_one_texel():
    chain = mipmaps.mip_chain(np.zeros((16, 256, 3), np.uint8))
    assert [level.shape[:2] for level in chain] == [(8, 128), (4, 64), (2, 32), (1, 16), (1, 8), (1, 4), (1, 2), (1, 1)]


def test_halve_rounds_pairs_half_up_along_x_then_y():
    level = np.array([[[0], [1]], [[1], [1]]], np.uint8)  # x pairs: 1, 1; then y: 1 (a plain box mean rounds 0.75 to 1 too)
    assert mipmaps.halve(level)[0, 0, 0] == 1
    level = np.array([[[0], [1]], [[0], [0]]], np.uint8)  # x pairs: 1, 0; then y: 1 (box mean 0.25 rounds to 0)
    assert mipmaps.halve(level)[0, 0, 0] == 1


def test_chain_equals_llvmpipes_generated_mipmaps(gl, is_llvmpipe):
    """Every level of every renderer texture and of random images, texel for texel (llvmpipe
    only: another driver's glGenerateMipmap filter is its own, which is why the levels are ours)."""
    if not is_llvmpipe:
        pytest.skip("the filter matched is llvmpipe's")
    rng = np.random.default_rng(3)
    images = [textures.built(name, 0)[::-1] for name in textures.RENDERER_TEXTURES]
    images += [rng.integers(0, 256, (*shape, 3), dtype=np.uint8) for shape in SHAPES]
    for image in images:
        ours = mipmaps.mip_chain(np.ascontiguousarray(image))
        driver = _driver_levels(gl, image)
        assert len(ours) == len(driver)
        for k, (a, b) in enumerate(zip(ours, driver), start=1):
            assert np.array_equal(a, b), f"{image.shape} level {k}: {np.mean(a != b):.3f} of texels differ"


def _render(ctx, monkeypatch, cpu_levels: bool, mesh: str, style) -> np.ndarray:
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.renderer import Renderer

    with monkeypatch.context() as patch:
        if not cpu_levels:
            patch.setattr(mipmaps, "_upload_levels", lambda texture, levels: False)
        renderer = Renderer(ctx, 320, 240)
        gpu = renderer.upload(get_mesh(mesh))
    image = renderer.render(gpu, style, Camera())
    gpu.release()
    renderer.release()
    return image


@pytest.mark.parametrize("mesh, preset, changes", [("bunny10k", "faithful", {}), ("bunny10k", "ink", {}),
                                                   ("sphere-482", "faithful", {"bleed": 3.0, "granulation": 1.0})])
def test_frames_equal_the_drivers_mipmaps(gl, monkeypatch, is_llvmpipe, mesh, preset, changes):
    """The renderer with CPU levels draws the frame glGenerateMipmap's levels give (on llvmpipe,
    whose filter they reproduce): brushes, tone, paper and the bunny10k's own texture."""
    from toolkit.rendering.presets import preset_style

    if not is_llvmpipe:
        pytest.skip("the filter matched is llvmpipe's")
    style = preset_style(preset, **changes)
    ours = _render(gl, monkeypatch, True, mesh, style)
    driver = _render(gl, monkeypatch, False, mesh, style)
    assert ours.std() > 0.01 * 255  # a drawn frame, not a blank one
    assert np.array_equal(ours, driver)


def test_odd_sized_texture_keeps_the_drivers_mipmaps(gl, monkeypatch):
    """A non-power-of-two image gets glGenerateMipmap's levels: its trilinear samples are the image's, not black."""
    monkeypatch.setattr(mipmaps, "_upload_levels", lambda texture, levels: pytest.fail("CPU levels for an odd size"))
    image = np.full((30, 50, 3), 200, np.uint8)
    texture = mipmaps.mipmapped_texture(gl, image)
    assert texture.read(level=1, alignment=1)[:3] == bytes([200, 200, 200])
    texture.release()


def test_levels_the_driver_refuses_are_built_by_the_driver(gl, monkeypatch):
    """A glTexImage2D that raises a GL error (here: internal format 0) leaves the texture to
    glGenerateMipmap, not incomplete (which samples black)."""
    entry = mipmaps._gl_entry_points()
    if entry is None:
        pytest.skip("no libGL entry points here: every texture takes the driver's mipmaps")
    tex_image, pixel_store = entry

    def refused(target, level, internal, *rest):
        tex_image(target, level, 0, *rest)

    monkeypatch.setattr(mipmaps, "_gl_entry_points", lambda: (refused, pixel_store))
    texture = mipmaps.mipmapped_texture(gl, np.full((8, 8, 3), 120, np.uint8))
    assert gl.error == "GL_NO_ERROR"  # consumed by the fallback's check
    assert texture.read(level=1, alignment=1)[:3] == bytes([120, 120, 120])  # moderngl reads levels it built
    texture.release()
