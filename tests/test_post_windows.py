"""The screen-space passes' pixel windows against their definitions, computed here on random
buffers (each pass reads its neighbours by texture gathers; a wrong component, texel corner or
border rule changes a pixel)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolkit.rendering.post import PATH_DEPTH_TOLERANCE, UNCLASSED, PostPasses, line_tile
from toolkit.rendering.shaders import ProgramCache
from toolkit.rendering.style import Style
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


def read_class(post, name: str) -> np.ndarray:
    """The class depth `name` as (H, W) bools: True for the first class (0.25), False for the second."""
    depth = np.frombuffer(post._depth(name).depth_attachment.read(), np.float32).reshape(H, W)
    assert np.all(np.isclose(depth, 0.25, atol=1e-6) | np.isclose(depth, 0.75, atol=1e-6))
    return depth < 0.5


def line_passes(post, mask: np.ndarray, radius: int):
    """line_tiles.frag then dist_h.frag over the whole frame on the line mask `mask` (H, W bools),
    as post.run draws them; returns line_tiles' target and its tile size."""
    edge = post.target("edge")
    edge.color_attachments[0].write((mask * 255).astype(np.uint8).tobytes())
    tile = line_tile(radius)
    tiles = post._line_tiles(tile)
    post._pass("line_tiles.frag", tiles, [None], {"tile": tile}, {"edge_mask": edge.color_attachments[0]})
    post.clear_classes(("lines",))
    post._pass("dist_h.frag", post.classed(post.target("h"), "lines"), [(0, 0, W, H)],
               {"radius": radius, "tile_shift": tile.bit_length() - 1},
               {"edge_mask": edge.color_attachments[0], "line_tiles": tiles.color_attachments[0]},
               draws=[(None, "write")])
    return tiles, tile


@pytest.mark.parametrize("radius,density", [(1, 0.2), (3, 0.2), (5, 0.2), (1, 0.01), (3, 0.006)])
def test_dist_h_is_the_signed_offset_to_the_nearest_line_pixel_in_its_row_window(post, radius, density):
    # Per pixel: among line pixels at dx in [-radius, radius] of its row, inside the frame, the
    # smallest |dx| (the left one of two as near), 1e4 if none, and how many there are. The sparse
    # masks leave tiles without a line, whose pixels skip the row search (dist_h.frag's loop bound).
    mask = np.random.default_rng(radius).random((H, W)) < density
    line_passes(post, mask, radius)
    out = read(post.target("h"), 2)
    best, count = np.full((H, W), 1e4, np.float32), np.zeros((H, W), np.float32)
    for dx in range(-radius, radius + 1):  # left to right: a tie keeps the first (the left)
        x = np.arange(W) + dx
        inside = (x >= 0) & (x < W)
        hit = np.zeros((H, W), bool)
        hit[:, inside] = mask[:, x[inside]]
        count += hit
        best = np.where(hit & (abs(dx) < np.abs(best)), np.float32(dx), best)
    assert np.array_equal(out[..., 0], best) and np.array_equal(out[..., 1], count)
    assert (best == 1e4).any() and (best < 0).any() and (best > 0).any()  # every case is present
    if density < 0.1:  # some pixels' windows meet no marked tile: the skipped search is tested
        assert (~read_class(post, "lines")).any() and read_class(post, "lines").any()


@pytest.mark.parametrize("radius,density", [(1, 0.004), (3, 0.01), (5, 0.01)])
def test_line_tiles_and_the_lines_class_hold_every_pixel_a_line_can_reach(post, radius, density):
    # line_tiles.frag: a tile is marked when it holds a line pixel; dist_h.frag's class: a pixel is
    # near when a marked tile meets the (2 radius + 1)^2 window about it, so that every pixel with a
    # line pixel in that window (all strokes.frag's brush can ink) gets strokes.frag's brush draw.
    mask = np.random.default_rng(radius).random((H, W)) < density
    tiles, tile = line_passes(post, mask, radius)
    rows, cols = tiles.size[1], tiles.size[0]
    padded = np.zeros((rows * tile, cols * tile), bool)
    padded[:H, :W] = mask
    marked = padded.reshape(rows, tile, cols, tile).any(axis=(1, 3))
    got = np.frombuffer(tiles.read(components=1), np.uint8).reshape(rows, cols) > 127
    assert np.array_equal(got, marked)
    ys, xs = np.mgrid[0:H, 0:W]
    near = np.zeros((H, W), bool)
    reach = np.zeros((H, W), bool)
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            qy, qx = ys + dy, xs + dx
            inside = (qy >= 0) & (qy < H) & (qx >= 0) & (qx < W)
            qy, qx = np.clip(qy, 0, H - 1), np.clip(qx, 0, W - 1)
            near |= inside & marked[qy // tile, qx // tile]
            reach |= inside & mask[qy, qx]
    lines = read_class(post, "lines")
    assert np.array_equal(lines, near)
    assert not (reach & ~lines).any() and reach.any() and (~near).any()  # all reach; not everything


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
        post.clear_classes(("objects",))
        post._pass("edges.frag", post.classed(post.target("edge"), "objects"), [(0, 0, W - 3, H)],
                   {"crease_cos": crease_cos, "depth_jump": depth_jump, "pixel_angle": pixel_angle},
                   {"g_normal": g_normal, "g_depth": g_depth}, draws=[(None, "write")])
        out = np.frombuffer(post.target("edge").read(components=1), np.uint8).reshape(H, W) > 127
    finally:
        g_normal.release()
        g_depth.release()
    on, d, n = normal[..., 3] > 0.5, depth[..., 0], normal[..., :3]
    # The object class, for ink.frag's two draws: the object mask where the pass drew (the last
    # 3 columns were left out), the cleared second class (UNCLASSED) elsewhere.
    assert UNCLASSED == 0.75 and np.array_equal(read_class(post, "objects")[:, :W - 3], on[:, :W - 3])
    assert not read_class(post, "objects")[:, W - 3:].any()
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
    assert np.array_equal(out[:, :W - 3], expected[:, :W - 3])
    assert 0.1 < expected.mean() < 0.9 and (on & ~expected).any()  # both kinds of object pixel


def test_a_stroke_shows_where_its_centreline_is_no_farther_than_the_clamped_3x3_depth_window(post, gl):
    # path.frag's visibility test against its definition computed here: a stroke pixel shows when
    # its centreline depth <= max(3x3 window of the G-buffer depth around the centreline's pixel,
    # coordinates clamped to the frame, off-object texels as infinitely far) * (1 + tol) + 1e-4.
    rng = np.random.default_rng(5)
    depth = rng.integers(8, 64, (H, W)) / 8.0  # exact in half floats
    depth[rng.random((H, W)) < 0.05] = 0.0      # off the object (cleared)
    g_depth = gl.texture((W, H), 4, np.repeat(depth[..., None], 4, axis=2).astype("f2").tobytes(), dtype="f2")
    g_depth.repeat_x = g_depth.repeat_y = False  # as the renderer's G-buffer
    # Each pixel's one-fragment quad carries a centreline pixel anywhere from 3 px outside the
    # frame to 3 px past it, and a depth just nearer or just farther than the window allows.
    cx, cy = rng.integers(-3, W + 3, (H, W)), rng.integers(-3, H + 3, (H, W))
    far = np.where(depth > 0, depth, np.inf)
    window = np.max([far[np.clip(cy + dy, 0, H - 1), np.clip(cx + dx, 0, W - 1)]
                     for dy in (-1, 0, 1) for dx in (-1, 0, 1)], axis=0)
    nearer = rng.random((H, W)) < 0.5
    limit = np.where(np.isfinite(window), window * (1 + PATH_DEPTH_TOLERANCE) + 1e-4, 1e6)
    v_depth = np.where(nearer, limit * 0.99, limit * 1.01)
    visible = nearer | ~np.isfinite(window)  # nothing drawn in the window: nothing hides the stroke
    vertices, indices = [], []
    for y in range(H):
        for x in range(W):
            base = len(vertices)
            for ox, oy in ((0.25, 0.25), (0.75, 0.25), (0.75, 0.75), (0.25, 0.75)):
                vertices.append((x + ox, y + oy, cx[y, x] + 0.5, cy[y, x] + 0.5, v_depth[y, x], 0.0, 0.0, 0.0, 4.0, 1.0))
            indices += [base, base + 1, base + 2, base, base + 2, base + 3]
    try:
        post._paths((np.array(vertices, np.float32), np.array(indices, np.int32)), Style(), g_depth,
                    post.textures.flat("brush-0"))
        ink = read(post.target("path"), 1)[..., 0]
    finally:
        g_depth.release()
    assert np.array_equal(ink > 0.5, visible)
    assert (~visible).sum() > 80 and (nearer & np.isfinite(window)).sum() > 80 and (~np.isfinite(window)).sum() > 20
