"""The surface paper's one RG tile (texture_set.surface_paper_levels): the values sumie.frag got
from the paper and stains textures sampled apart, at every scale, in half the fetches."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.mesh import textures
from toolkit.rendering.mipmaps import mip_chain
from toolkit.rendering.texture_set import TextureSet, surface_paper_levels, upload_texture

LUMA = np.array([0.2126, 0.7152, 0.0722])


def _bilinear_wrap(image: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """A repeating bilinear texture of the (h, w) `image` at texel-centre coordinates (rows, cols)
    in [0, 1): the reference the stretched stains levels are checked against."""
    h, w = image.shape
    y, x = rows * h - 0.5, cols * w - 0.5
    y0, x0 = np.floor(y).astype(int), np.floor(x).astype(int)
    fy, fx = y - y0, x - x0
    at = lambda dy, dx: image[(y0 + dy) % h, (x0 + dx) % w].astype(float)
    return (1 - fy) * ((1 - fx) * at(0, 0) + fx * at(0, 1)) + fy * ((1 - fx) * at(1, 0) + fx * at(1, 1))


def test_levels_hold_the_paper_luminance_tiled_and_the_stains_at_each_scale():
    paper, stains = textures.built("paper", 0), textures.built("stains", 0)
    levels = surface_paper_levels(paper, stains)
    assert [level.shape for level in levels] == [(1024 >> k, 1024 >> k, 2) for k in range(11)]
    assert all(level.dtype == np.uint16 for level in levels)
    # r: the luminance of the paper's own levels (what a fetch of the paper, dotted, gives), tiled
    for level, own in zip(levels, [paper, *mip_chain(paper)]):  # within one 16-bit unit (float32 rounding)
        assert np.abs(level[..., 0] - np.tile(own.astype(float) @ LUMA * 257, (2, 2))).max() <= 1
    # g: where the stains have a level of the tile level's size, that level itself ...
    own_stains = [stains[..., :1], *mip_chain(np.ascontiguousarray(stains[..., :1]))]
    for level, own in zip(levels[2:], own_stains):
        assert np.array_equal(level[..., 1:], own.astype(np.uint16) * 257)
    # ... where the tile is larger, the stains as a repeating bilinear texture magnifies them
    for level in levels[:2]:
        n = level.shape[0]
        centres = (np.arange(n) + 0.5) / n
        expected = _bilinear_wrap(stains[..., 0], centres[:, None], centres[None, :]) * 257
        assert np.abs(level[..., 1].astype(float) - expected).max() <= 0.5 + 1e-6  # rounding to 16 bits only


def test_levels_of_a_wide_paper_follow_the_tiles_own_halvings():
    # A 64 x 16 paper: past its shorter side the tile's levels (2 x 8, 1 x 4, ...) halve the last.
    rng = np.random.default_rng(5)
    paper, stains = rng.integers(0, 256, (16, 64, 3), dtype=np.uint8), rng.integers(0, 256, (32, 32, 3), dtype=np.uint8)
    levels = surface_paper_levels(paper, stains)
    assert [level.shape[:2] for level in levels] == [(32, 128), (16, 64), (8, 32), (4, 16), (2, 8), (1, 4), (1, 2), (1, 1)]
    for level, own in zip(levels[:5], [paper, *mip_chain(paper)]):  # while the paper's level tiles to it
        assert np.abs(level[..., 0] - np.tile(own.astype(float) @ LUMA * 257, (2, 2))).max() <= 1
    for finer, level in zip(levels[4:], levels[5:]):  # then the mean of each 2 x 2 (or 1 x 2) block
        h, w = level.shape[:2]
        means = finer[..., 0].astype(float).reshape(h, finer.shape[0] // h, w, finer.shape[1] // w).mean(axis=(1, 3))
        assert np.abs(level[..., 0] - means).max() <= 0.5


SAMPLER = """
#version 330
uniform sampler2D paper;
uniform sampler2D stains;
uniform sampler2D tile;
uniform vec2 scale;
out vec4 colour;
void main() {
    // sumie.frag before: the paper at q, the stains at q / 2; now the tile at q / 2 (q = 2 uv).
    vec2 uv = gl_FragCoord.xy / 256.0 * scale + vec2(0.37, 0.11);
    float lum = dot(texture(paper, 2.0 * uv).rgb, vec3(0.2126, 0.7152, 0.0722));
    vec2 both = texture(tile, uv).rg;
    colour = vec4(lum, texture(stains, uv).r, both);
}
"""
QUAD = "#version 330\nvoid main() { gl_Position = vec4(vec2(gl_VertexID & 1, gl_VertexID >> 1) * 4.0 - 1.0, 0.0, 1.0); }"


def _bound(stains: np.ndarray, stretch: float) -> float:
    """The most a stain may move: the stretched copy re-interpolates a bilinear surface between
    texel centres 1 / `stretch` apart, off by at most (slope change) x spacing / 4 along each axis,
    the slope changing by at most twice the largest step between neighbouring texels; plus the
    copy's rounding and the sampler's weights (1/255 each)."""
    red = stains[..., 0].astype(float) / 255
    step = max(np.abs(np.roll(red, 1, axis) - red).max() for axis in (0, 1))
    return step / stretch + 2 / 255


@pytest.fixture(scope="module")
def target(ctx):
    """A 256 x 256 float target, kept: moderngl binds the last bound framebuffer again after
    making one, so a released one would leave a GL error behind."""
    from toolkit.rendering.gl import make_current

    make_current(ctx)
    return ctx.framebuffer(color_attachments=[ctx.texture((256, 256), 4, dtype="f4")])


def _sampled(gl, fbo, textures_: TextureSet, paper: np.ndarray, stains: np.ndarray, scale: float) -> np.ndarray:
    """(256, 256, 4): the old pair of fetches (paper luminance, stain) and the tile's, over a
    256 x 256 grid spanning `scale` stains tiles (one texel per pixel at 1, minified above)."""
    program = gl.program(vertex_shader=QUAD, fragment_shader=SAMPLER)
    pair = [upload_texture(gl, paper), upload_texture(gl, stains), textures_.surface_paper()]
    for unit, (name, texture) in enumerate(zip(("paper", "stains", "tile"), pair)):
        texture.use(unit)
        program[name].value = unit
    program["scale"].value = (scale, scale)
    fbo.use()
    vao = gl.vertex_array(program, [])
    vao.render(vertices=3)
    out = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32).reshape(256, 256, 4)
    for resource in (*pair[:2], vao, program):
        resource.release()
    return out


@pytest.mark.parametrize("scale", [0.05, 0.3, 1.0, 3.0, 12.0])
def test_one_fetch_of_the_tile_gives_the_two_textures_values(gl, target, scale):
    """At every level of detail, from stains magnified 20x (0.05) to paper minified 48x: the
    luminance as the paper's (within the old fetch's 8-bit filtering, 1/255), the stain within
    a bilinear copy's error of the stains texture's own (stretched 4x; on frames of four meshes
    the stains moved by 0.004 on average, 0.03 at the 99th percentile, 0.09 at most)."""
    paper, stains = textures.built("paper", 0), textures.built("stains", 0)
    out = _sampled(gl, target, TextureSet(gl, None, 0), paper, stains, scale)
    lum, stain = np.abs(out[..., 2] - out[..., 0]), np.abs(out[..., 3] - out[..., 1])
    assert lum.max() <= 1.5 / 255  # the old fetch filtered 8-bit texels with 8-bit weights on llvmpipe
    assert stain.mean() <= 0.006 and np.percentile(stain, 99) <= 0.04 and stain.max() <= _bound(stains, 4)


def test_overridden_paper_and_stains_of_any_size_are_tiled_too(gl, target):
    # Sides that are not powers of two: the tile at level 0, the driver's levels; magnified
    # (one stains texel over several pixels) the two samplings agree within the same bound, here
    # for white-noise stains (the largest steps) stretched 3.84 x 4.57.
    rng = np.random.default_rng(4)
    paper = rng.integers(150, 256, (96, 160, 3), dtype=np.uint8)
    stains = np.repeat(rng.integers(0, 256, (50, 70, 1), dtype=np.uint8), 3, axis=2)
    levels = surface_paper_levels(paper, stains)
    assert len(levels) == 1 and levels[0].shape == (192, 320, 2)
    out = _sampled(gl, target, TextureSet(gl, {"paper": paper, "stains": stains}, 0), paper, stains, 0.05)
    assert np.abs(out[..., 2] - out[..., 0]).max() <= 1.5 / 255
    assert np.abs(out[..., 3] - out[..., 1]).max() <= _bound(stains, 192 / 50)


def test_the_tile_is_cached_by_what_made_it(gl, tmp_path, monkeypatch):
    # A second set reads the cached levels: the same texels; another seed or an override is another tile.
    monkeypatch.setenv("SUMIE_CACHE", str(tmp_path))
    read = lambda ts: np.frombuffer(ts.surface_paper().read(alignment=1), np.uint16).reshape(1024, 1024, 2)
    first = read(TextureSet(gl, None, 0))
    assert len(list((tmp_path / "textures").glob("surface-paper-*"))) == 1
    assert np.array_equal(read(TextureSet(gl, None, 0)), first)
    assert np.array_equal(first[::-1], surface_paper_levels(textures.built("paper", 0), textures.built("stains", 0))[0])
    assert not np.array_equal(read(TextureSet(gl, None, 3)), first)
    plain = np.full((512, 512, 3), 200, np.uint8)
    assert np.all(read(TextureSet(gl, {"paper": plain}, 0))[..., 0] == round(200 * LUMA.sum() * 257))
    assert len(list((tmp_path / "textures").glob("surface-paper-*"))) == 3


def test_a_paper_whose_tile_would_pass_the_gl_limit_is_scaled_first(gl, tmp_path, monkeypatch):
    # The tile is twice the paper's size: a paper over half the limit is scaled down (with the
    # warning any oversized texture gives) before the levels are built, never built whole and
    # refused. Here with the limit lowered to 256: a 200 x 300 paper becomes 85 x 128.
    monkeypatch.setenv("SUMIE_CACHE", str(tmp_path))
    monkeypatch.setitem(gl.info, "GL_MAX_TEXTURE_SIZE", 256)
    paper = np.random.default_rng(6).integers(100, 256, (200, 300, 3), dtype=np.uint8)
    with pytest.warns(UserWarning, match="exceeds the GL limit of 128"):
        texture = TextureSet(gl, {"paper": paper}, 0).surface_paper()
    assert texture.size == (256, 170) and texture.components == 2
