"""Brush strokes along line chains: chains projected to pixels, parameterised by arc length,
broken into strokes where a painter lifts the brush, given a width profile (pressure from light,
taper at both ends, a little jitter, thinner with distance) and turned into triangles for
shaders/path.vert. Width is in pixels at 768 rows and scales with the output height.

Breaks and jitter come from a hash of the mesh position ids, not of the chain order, so they
stay on the same place of the object as it turns (strokes do not swim).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.rendering.contours import CURVE_SAMPLES, EdgeGraph, chains, curved_chain, line_edges
from toolkit.rendering.thinparts import ThinParts

REFERENCE_ROWS = 768     # widths and lengths are given at this height
VERTEX_FLOATS = 10       # pos_px 2, centre_px 2, depth, across, u, t, width, ink


@dataclass(frozen=True)
class StrokeStyle:
    """What shapes the strokes (from the Style): pixels at REFERENCE_ROWS."""

    width: float
    taper: float
    pressure: float
    jitter: float
    length: float
    gaps: float
    atmosphere: float
    crease_angle: float
    seed: int = 0


def position_hash(ids: np.ndarray, seed: int) -> np.ndarray:
    """A uniform number in [0, 1) per position id, fixed for the id and seed (Knuth's multiplicative hash)."""
    x = (ids.astype(np.uint64) * np.uint64(2654435761) + np.uint64(seed * 97 + 13)) & np.uint64(0xFFFFFFFF)
    x ^= x >> np.uint64(15)
    x = (x * np.uint64(2246822519)) & np.uint64(0xFFFFFFFF)
    x ^= x >> np.uint64(13)
    return x.astype(np.float64) / 2.0 ** 32


def _smooth(points: np.ndarray, closed: bool, passes: int = 2) -> np.ndarray:
    """Points averaged with their neighbours along the chain (ends kept): takes the stair-steps
    of face-based contours out of the stroke, not out of where it lies (< 1 edge)."""
    for _ in range(passes):
        if closed:
            points = (np.roll(points, 1, 0) + 2 * points + np.roll(points, -1, 0)) / 4
        elif len(points) > 2:
            points = np.concatenate([points[:1], (points[:-2] + 2 * points[1:-1] + points[2:]) / 4, points[-1:]])
    return points


def _profile(t: np.ndarray, taper: float) -> np.ndarray:
    """Width along a stroke, t in [0, 1]: a quick press at the start, a long body, a thinning
    tail (the brush lifting), mixed with a blunt line by 1 - taper."""
    shape = 0.2 + 0.8 * np.clip(t / 0.12, 0, 1) ** 0.5 * (1 - 0.75 * np.clip((t - 0.55) / 0.45, 0, 1) ** 1.5)
    return 1 - taper + taper * shape


def stroke_vertices(graph: EdgeGraph, model: np.ndarray, view: np.ndarray, proj: np.ndarray,
                    size: tuple[int, int], light_dir: np.ndarray, style: StrokeStyle,
                    thin: ThinParts | None = None) -> np.ndarray:
    """(V, VERTEX_FLOATS) float32 triangle vertices of every stroke of one object this frame;
    with `thin`, its thin parts are one stroke each and their own edges draw no lines."""
    width, height = size
    scale = height / REFERENCE_ROWS
    eye_model = np.linalg.inv(model) @ np.linalg.inv(view) @ [0, 0, 0, 1.0]
    edges = line_edges(graph, eye_model[:3] / eye_model[3], crease_angle=style.crease_angle)
    if thin is not None and thin.faces.any():
        f0, f1 = graph.faces[edges, 0], graph.faces[edges, 1]
        edges = edges[~(thin.faces[f0] & ((f1 < 0) | thin.faces[np.maximum(f1, 0)]))]
    paths = chains(graph.ends[edges])
    to_eye, to_clip = view @ model, proj @ view @ model
    depths = -(graph.positions @ to_eye[2, :3] + to_eye[2, 3])
    near, far = float(depths.min()), float(depths.max())
    pieces = [] if thin is None else _thin_strips(thin, to_eye, to_clip, size, style, (near, far))
    jitter = position_hash(np.arange(len(graph.positions)), style.seed + 1) * 2 - 1
    breaks = position_hash(np.arange(len(graph.positions)), style.seed)
    for ids in paths:
        points, normals = curved_chain(graph, ids, crease_angle=style.crease_angle)
        homogeneous = np.c_[points, np.ones(len(points))]
        clip = homogeneous @ to_clip.T
        if np.any(clip[:, 3] <= 0):  # behind the camera
            continue
        pixels = np.c_[(clip[:, 0] / clip[:, 3] + 1) * width / 2, (clip[:, 1] / clip[:, 3] + 1) * height / 2]
        depth = -(homogeneous @ to_eye[2])
        lit = np.clip((normals @ model[:3, :3].T) @ light_dir, 0.0, 1.0)
        fog = np.clip((depth - near) / max(far - near, 1e-9), 0, 1) * style.atmosphere
        owner = ids[np.minimum(np.arange(len(points)) // CURVE_SAMPLES, len(ids) - 1)]  # the vertex at or before
        closed = len(ids) > 3 and ids[0] == ids[-1]
        p = _smooth(pixels, closed)
        seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
        if seg.sum() < 0.5 * scale:
            continue
        wobble = _smooth(jitter[owner], False, 3)
        for a, b in _stroke_ranges(owner, seg, breaks, style, scale):
            w = (style.width * scale * (1 - style.pressure * lit[a:b + 1]) * (1 + style.jitter * wobble[a:b + 1])
                 * (1 - 0.5 * fog[a:b + 1]))
            pieces.append(_strip(p[a:b + 1], pixels[a:b + 1], depth[a:b + 1], w, 1 - 0.5 * fog[a:b + 1],
                                 style.taper, scale))
    return np.concatenate(pieces).astype(np.float32) if pieces else np.zeros((0, VERTEX_FLOATS), np.float32)


def _stroke_ranges(ids: np.ndarray, seg: np.ndarray, breaks: np.ndarray, style: StrokeStyle,
                   scale: float) -> list[tuple[int, int]]:
    """Point ranges [a, b] of the strokes of one chain (`ids`: each point's mesh position):
    broken at mesh positions whose hash falls below (mean edge on screen / stroke length), so
    about one break per stroke length; a break is a
    gap (the next stroke starts a stroke width further on) with probability `gaps`, else an
    overlap (it starts two widths back, so the strokes' tapered ends lie over each other)."""
    n = len(ids)
    mean = float(seg.mean()) if len(seg) else 0.0
    chance = min(mean / max(style.length * scale, 1e-6), 1.0)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    cuts = [i for i in range(2, n - 2) if i % CURVE_SAMPLES == 0 and breaks[ids[i]] < chance * CURVE_SAMPLES]
    ranges, a = [], 0
    for c in cuts:
        if c - a < 3:
            continue
        ranges.append((a, c))
        gap = position_hash(ids[c:c + 1], style.seed + 2)[0] < style.gaps
        reach = style.width * scale * (1.0 if gap else -2.0)  # a lift of a width, or two widths of overlap
        a = max(int(np.searchsorted(s, s[c] + reach)), a + 1)
    ranges.append((a, n - 1))
    return [(a, b) for a, b in ranges if b > a]


def _strip(p: np.ndarray, on_mesh: np.ndarray, depth: np.ndarray, width: np.ndarray, ink: np.ndarray,
           taper: float, scale: float) -> np.ndarray:
    """Two triangles per segment of one stroke (`p` smoothed pixels, `width` px before the
    taper), each vertex with the mesh point it came from (`on_mesh`: the visibility test's),
    depth, side (-1, 1), arc length in brush repeats, position along the stroke, width, ink."""
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = s / max(s[-1], 1e-9)
    tangent = np.gradient(p, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-9)
    normal = np.c_[-tangent[:, 1], tangent[:, 0]]
    w = width * _profile(t, taper)
    half = 0.5 * w[:, None] + 0.75  # + the antialiasing ramp of path.frag
    left, right = p + normal * half, p - normal * half
    u = s / (48.0 * scale)

    def vertex(pos, side, i):
        return np.c_[pos[i], on_mesh[i], depth[i], np.full(len(i), side), u[i], t[i], w[i], ink[i]]

    i = np.arange(len(p) - 1)
    quads = [vertex(left, 1.0, i), vertex(right, -1.0, i), vertex(left, 1.0, i + 1),
             vertex(right, -1.0, i), vertex(right, -1.0, i + 1), vertex(left, 1.0, i + 1)]
    return np.stack(quads, axis=1).reshape(-1, VERTEX_FLOATS)


def _thin_strips(thin: ThinParts, to_eye: np.ndarray, to_clip: np.ndarray, size: tuple[int, int],
                 style: StrokeStyle, depth_range: tuple[float, float]) -> list[np.ndarray]:
    """One stroke per thin part along its spine, as wide as the part looks from here (an
    edge-on leaf is a line), its ink paler with depth (back leaves pale, front ones dark)."""
    width, height = size
    scale = height / REFERENCE_ROWS
    near, far = depth_range

    def project(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        clip = np.c_[points, np.ones(len(points))] @ to_clip.T
        w = np.maximum(clip[:, 3], 1e-9)
        return (np.c_[(clip[:, 0] / w + 1) * width / 2, (clip[:, 1] / w + 1) * height / 2],
                -(np.c_[points, np.ones(len(points))] @ to_eye[2]), clip[:, 3])

    out = []
    for spine, side in zip(thin.spines, thin.sides):
        centre, depth, w = project(spine)
        if np.any(w <= 0):
            continue
        a, _, _ = project(spine + side)
        b, _, _ = project(spine - side)
        across = np.maximum(np.linalg.norm(a - b, axis=1), 1.0 * scale)
        fade = np.clip((depth - near) / max(far - near, 1e-9), 0, 1)
        ink = 1 - np.clip(2.0 * style.atmosphere * fade, 0, 0.8)
        out.append(_strip(centre, centre, depth, across, ink, 0.3 * style.taper, scale))
    return out
