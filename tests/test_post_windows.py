"""The screen-space passes' pixel windows against their definitions, computed here on random
buffers (each pass reads its neighbours by texture gathers; a wrong component, texel corner or
border rule changes a pixel)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolkit.rendering.post import PostPasses
from toolkit.rendering.shaders import ProgramCache
from toolkit.rendering.texture_set import TextureSet

W, H = 37, 23  # odd sizes: windows run past both frame edges and gathers straddle them


@pytest.fixture
def post(gl):
    passes = PostPasses(gl, ProgramCache(gl), W, H, TextureSet(gl, None, 0))
    yield passes
    gl.detect_framebuffer(0).use()  # as Renderer.release: moderngl would rebind a deleted framebuffer
    passes.release()
    passes.textures.release()


def read(fbo, components: int) -> np.ndarray:
    return np.frombuffer(fbo.read(components=components, dtype="f4"), np.float32).reshape(H, W, components)


@pytest.mark.parametrize("radius", [1, 3, 5])
def test_dist_h_is_the_signed_offset_to_the_nearest_line_pixel_in_its_row_window(post, radius):
    # Per pixel: among line pixels at dx in [-radius, radius] of its row, inside the frame, the
    # smallest |dx| (the left one of two as near), 1e4 if none, and how many there are.
    mask = (np.random.default_rng(radius).random((H, W)) < 0.2).astype(np.uint8) * 255
    edge = post.target("edge")
    edge.color_attachments[0].write(mask.tobytes())
    post._pass("dist_h.frag", post.target("h"), [(0, 0, W, H)], {"radius": radius},
               {"edge_mask": edge.color_attachments[0]})
    out = read(post.target("h"), 2)
    best, count = np.full((H, W), 1e4, np.float32), np.zeros((H, W), np.float32)
    for dx in range(-radius, radius + 1):  # left to right: a tie keeps the first (the left)
        x = np.arange(W) + dx
        inside = (x >= 0) & (x < W)
        hit = np.zeros((H, W), bool)
        hit[:, inside] = mask[:, x[inside]] > 127
        count += hit
        best = np.where(hit & (abs(dx) < np.abs(best)), np.float32(dx), best)
    assert np.array_equal(out[..., 0], best) and np.array_equal(out[..., 1], count)
    assert (best == 1e4).any() and (best < 0).any() and (best > 0).any()  # every case is present


def test_edges_mark_off_object_far_and_creased_4_neighbours(post, gl):
    # edges.frag's rule on a random G-buffer whose depths and normals decide each test by a wide
    # margin: an object pixel is a line pixel when a 4-neighbour (clamped to the frame) is off the
    # object, farther than the surface's slope explains, or continuous but creased.
    rng = np.random.default_rng(7)
    choices = np.array([[0, 0, 1], [0.6, 0, 0.8], [0, 0.6, 0.8]], np.float32)
    normal = np.concatenate([choices[rng.integers(0, 3, (H, W))], (rng.random((H, W, 1)) > 0.15)], axis=2)
    depth = np.zeros((H, W, 4), np.float32)
    depth[..., 0] = np.where(rng.random((H, W)) < 0.25, 2.0, 1.0)
    g_normal = gl.texture((W, H), 4, normal.astype("f2").tobytes(), dtype="f2")
    g_depth = gl.texture((W, H), 4, depth.astype("f2").tobytes(), dtype="f2")
    for tex in (g_normal, g_depth):
        tex.repeat_x = tex.repeat_y = False  # as the renderer's scene G-buffer
    crease_cos, depth_jump, pixel_angle = math.cos(math.radians(30.0)), 0.02, 0.001
    try:
        post._pass("edges.frag", post.target("edge"), [(0, 0, W, H)],
                   {"crease_cos": crease_cos, "depth_jump": depth_jump, "pixel_angle": pixel_angle},
                   {"g_normal": g_normal, "g_depth": g_depth})
        out = np.frombuffer(post.target("edge").read(components=1), np.uint8).reshape(H, W) > 127
    finally:
        g_normal.release()
        g_depth.release()
    on, d, n = normal[..., 3] > 0.5, depth[..., 0], normal[..., :3]
    nz = np.clip(np.abs(n[..., 2]), 0.1, 1.0)
    slope = 2.0 * d * pixel_angle * np.sqrt(1.0 - nz * nz) / nz
    expected = np.zeros((H, W), bool)
    ys, xs = np.mgrid[0:H, 0:W]
    for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0)):
        qy, qx = np.clip(ys + dy, 0, H - 1), np.clip(xs + dx, 0, W - 1)
        q_on, dq, nq = on[qy, qx], d[qy, qx], n[qy, qx]
        far = dq > d * (1 + depth_jump) + slope
        crease = q_on & ~far & (np.abs(dq - d) <= d * depth_jump + slope) & ((n * nq).sum(axis=2) < crease_cos)
        expected |= on & (~q_on | far | crease)
    assert np.array_equal(out, expected)
    assert 0.1 < expected.mean() < 0.9 and (on & ~expected).any()  # both kinds of object pixel
