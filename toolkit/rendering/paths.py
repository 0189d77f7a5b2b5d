"""Brush strokes along line chains: chains projected to pixels, parameterised by arc length,
broken into strokes where a painter lifts the brush, given a width profile (pressure from light,
taper at both ends, a little jitter, thinner with distance) and turned into triangles for
shaders/path.vert. Width is in pixels at 768 rows and scales with the output height.

Breaks and jitter come from a hash of the mesh position ids, not of the chain order, so they
stay on the same place of the object as it turns (strokes do not swim). Every step works on all
chains at once (flat arrays with a chain id per point): a Python loop per chain cost 68 ms a
bunny frame, this ~10.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.mesh.core import rows, unit_vectors, vector_lengths
from toolkit.rendering.contours import CURVE_SAMPLES, EdgeGraph, chains, curved_edges, line_edges
from toolkit.rendering.style import REFERENCE_ROWS
from toolkit.rendering.thinparts import ThinParts

VERTEX_FLOATS = 10       # pos_px 2, centre_px 2, depth, across, u, t, width, ink
STEP_PX = 2.0            # a stroke's tessellated points this far apart along it at REFERENCE_ROWS,
MIN_STEP_PX = 0.5        # and at least this far in any frame (tessellation_step)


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


@dataclass(frozen=True)
class Polylines:
    """Many polylines in flat arrays: points (N, 2) pixels, on_mesh (N, 2) the unsmoothed
    pixels (the visibility test's), depth (N,), width (N,) px before the taper, ink (N,),
    line (N,) which polyline each point belongs to, points of a polyline contiguous."""

    points: np.ndarray
    on_mesh: np.ndarray
    depth: np.ndarray
    width: np.ndarray
    ink: np.ndarray
    line: np.ndarray

    def take(self, index: np.ndarray, line: np.ndarray) -> Polylines:
        """The points at `index`, renumbered into polylines `line`."""
        return Polylines(rows(self.points, index), rows(self.on_mesh, index), self.depth[index], self.width[index],
                         self.ink[index], line)


def _starts(line: np.ndarray) -> np.ndarray:
    """(N,) bool: the first point of each polyline."""
    first = np.ones(len(line), bool)
    first[1:] = line[1:] != line[:-1]
    return first


def _smooth(points: np.ndarray, line: np.ndarray, passes: int = 2) -> np.ndarray:
    """Points averaged with their neighbours along their polyline (ends kept): takes the
    stair-steps of face-based contours out of a stroke, not out of where it lies (< 1 edge)."""
    first = _starts(line)
    last = np.roll(first, -1)
    inner = ~(first | last)[1:-1]  # the array's first and last points end polylines
    for _ in range(passes):
        smoothed = points.copy()
        # Every point's average with its array neighbours, as slices (5x faster than gathering
        # the inner points' neighbours), kept for the inner points: the same values.
        average = (points[:-2] + 2 * points[1:-1] + points[2:]) / 4
        np.copyto(smoothed[1:-1], average, where=inner[:, None])
        points = smoothed
    return points


def _profile(t: np.ndarray, taper: float) -> np.ndarray:
    """Width along a stroke, t in [0, 1]: a quick press at the start, a long body, a thinning
    tail (the brush lifting), mixed with a blunt line by 1 - taper."""
    shape = 0.2 + 0.8 * np.clip(t / 0.12, 0, 1) ** 0.5 * (1 - 0.75 * np.clip((t - 0.55) / 0.45, 0, 1) ** 1.5)
    return 1 - taper + taper * shape


def _arc_length(points: np.ndarray, line: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arc length of each point from its polyline's start, and each polyline's total (per point)."""
    first = _starts(line)
    step = np.r_[0.0, vector_lengths(np.diff(points, axis=0))]
    step[first] = 0.0
    total = np.cumsum(step)
    s = total - total[np.flatnonzero(first)][np.cumsum(first) - 1]
    length = np.bincount(line, step)[line]
    return s, length


def stroke_vertices(graph: EdgeGraph, model: np.ndarray, view: np.ndarray, proj: np.ndarray,
                    size: tuple[int, int], light_dir: np.ndarray, style: StrokeStyle,
                    thin: ThinParts | None = None) -> np.ndarray:
    """Every stroke of one object this frame as triangles: (V, VERTEX_FLOATS) float32 vertices
    and (T * 3,) int32 indices into them; with `thin`, its thin parts are one stroke each and
    their own edges draw no lines."""
    scale = size[1] / REFERENCE_ROWS
    eye_model = np.linalg.inv(model) @ np.linalg.inv(view) @ [0, 0, 0, 1.0]
    edges = line_edges(graph, eye_model[:3] / eye_model[3], crease_angle=style.crease_angle)
    if thin is not None and thin.faces.any():
        f0, f1 = graph.faces[edges, 0], graph.faces[edges, 1]
        edges = edges[~(thin.faces[f0] & ((f1 < 0) | thin.faces[np.maximum(f1, 0)]))]
    to_eye, to_clip = view @ model, proj @ view @ model
    depths = -(graph.positions @ to_eye[2, :3] + to_eye[2, 3])
    depth_range = float(depths.min()), float(depths.max())
    strokes = [(_contour_strokes(graph, chains(graph.ends[edges]), to_eye, to_clip, model, size, light_dir, style,
                                 depth_range), style.taper)]
    if thin is not None and len(thin.spines):  # a leaf's own outline tapers it: little taper on top
        strokes.append((_thin_strokes(thin, to_eye, to_clip, size, style, depth_range), 0.3 * style.taper))
    return join_triangles([_triangles(lines, taper, scale) for lines, taper in strokes if len(lines.line)])


def join_triangles(pieces: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Indexed triangle sets as one: vertices stacked, each set's indices moved past the ones before."""
    if not pieces:
        return np.zeros((0, VERTEX_FLOATS), np.float32), np.zeros(0, np.int32)
    offsets = np.r_[0, np.cumsum([len(v) for v, _ in pieces])[:-1]]
    return (np.concatenate([v for v, _ in pieces]).astype(np.float32, copy=False),
            np.concatenate([i + o for (_, i), o in zip(pieces, offsets)]).astype(np.int32))


def _project(points: np.ndarray, to_eye: np.ndarray, to_clip: np.ndarray,
             size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pixels (bottom-left origin), linear view depth and clip w of model-space points."""
    h = np.c_[points, np.ones(len(points))]
    clip = h @ to_clip.T
    w = np.where(np.abs(clip[:, 3]) < 1e-9, 1e-9, clip[:, 3])
    return (np.c_[(clip[:, 0] / w + 1) * size[0] / 2, (clip[:, 1] / w + 1) * size[1] / 2], -(h @ to_eye[2]),
            clip[:, 3])


def _contour_strokes(graph: EdgeGraph, linked: tuple[np.ndarray, np.ndarray], to_eye: np.ndarray,
                     to_clip: np.ndarray, model: np.ndarray, size: tuple[int, int], light_dir: np.ndarray,
                     style: StrokeStyle, depth_range: tuple[float, float]) -> Polylines:
    """The chains (`contours.chains`: ids and chain numbers) as curved, projected, smoothed
    polylines cut into strokes, with widths."""
    ids, chain = linked
    if not len(ids):
        return Polylines(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, int))
    scale = size[1] / REFERENCE_ROWS
    n_chains = int(chain[-1]) + 1
    pair = np.flatnonzero(chain[1:] == chain[:-1])  # edges within chains
    curve, normal = curved_edges(graph, ids[pair], ids[pair + 1], crease_angle=style.crease_angle)
    ends = np.flatnonzero(np.r_[chain[1:] != chain[:-1], True])  # each chain's last vertex
    # Chain vertex j becomes its edge's CURVE_SAMPLES points (j starts an edge) or itself (j
    # ends its chain), in chain order: where each lands, then one gather of every point.
    count = np.ones(len(ids), np.int64)
    count[pair] = CURVE_SAMPLES
    start = np.cumsum(count) - count
    samples = CURVE_SAMPLES * len(pair)
    source = np.empty(int(start[-1] + count[-1]), np.int64)  # index into the samples, then the ends
    source[(start[pair] + np.arange(CURVE_SAMPLES)[:, None]).reshape(-1)] = np.arange(samples)
    source[start[ends]] = samples + np.arange(len(ends))
    points = rows(np.concatenate([curve.reshape(-1, 3), rows(graph.positions, ids[ends])]), source)
    normals = rows(np.concatenate([normal.reshape(-1, 3), rows(graph.normals, ids[ends])]), source)
    owner = np.repeat(ids, count)   # the chain vertex at or before
    at_vertex = np.zeros(len(source), bool)
    at_vertex[start] = True
    line = np.repeat(chain, count)
    pixels, depth, w = _project(points, to_eye, to_clip, size)
    keep = np.bincount(line, w <= 0, minlength=n_chains)[line] == 0   # chains reaching behind the camera go
    near, far = depth_range
    fog = np.clip((depth - near) / max(far - near, 1e-9), 0, 1) * style.atmosphere
    lit = np.clip((normals @ model[:3, :3].T) @ light_dir, 0.0, 1.0)
    jitter = _smooth((position_hash(owner, style.seed + 1) * 2 - 1)[:, None], line, 3)[:, 0]
    width = (style.width * scale * (1 - style.pressure * lit) * (1 + style.jitter * jitter) * (1 - 0.5 * fog))
    lines = Polylines(_smooth(pixels, line), pixels, depth, width, 1 - 0.5 * fog, line)
    keep &= _arc_length(lines.points, line)[1] >= 0.5 * scale
    index = np.flatnonzero(keep)
    lines = lines.take(index, np.unique(line[index], return_inverse=True)[1].reshape(-1))
    return _cut(lines, owner[index], at_vertex[index], style, scale)


def _cut(lines: Polylines, owner: np.ndarray, at_vertex: np.ndarray, style: StrokeStyle, scale: float) -> Polylines:
    """Chains cut into strokes: at mesh positions whose hash falls below (mean edge on screen /
    stroke length), about one lift per stroke length; a lift is a gap (the next stroke starts a
    stroke width on) with probability `gaps`, else an overlap (it starts two widths back, so the
    strokes' tapered ends lie over each other). Overlapping points are repeated."""
    s, length = _arc_length(lines.points, lines.line)
    starts = np.flatnonzero(_starts(lines.line))
    count = np.diff(np.r_[starts, len(lines.line)])
    position = np.arange(len(lines.line)) - np.repeat(starts, count)   # index within the chain
    edges_on_screen = np.bincount(lines.line, at_vertex)[lines.line]
    chance = np.minimum(length / np.maximum(edges_on_screen, 1) / max(style.length * scale, 1e-6), 1.0)
    cut = (at_vertex & (position >= 2) & (position < np.repeat(count, count) - 2)
           & (position_hash(owner, style.seed) < chance))
    cand = np.flatnonzero(cut)
    same_chain = np.r_[False, lines.line[cand[1:]] == lines.line[cand[:-1]]][:len(cand)]
    cand = cand[~same_chain | np.r_[True, np.diff(cand) >= 3][:len(cand)]]   # lifts at least 3 points apart
    lift = position_hash(owner[cand], style.seed + 2) < style.gaps
    reach = style.width * scale * np.where(lift, 1.0, -2.0)
    laid_out = s + lines.line * 1e7  # chains end to end, far apart: one searchsorted serves them all
    ends = starts + count - 1
    # Stroke k of a chain runs from its start (or just past lift k-1) to lift k (or its end).
    begin = np.r_[starts, np.searchsorted(laid_out, laid_out[cand] + reach)][np.argsort(np.r_[starts, cand + 0.5],
                                                                                            kind="stable")]
    end = np.sort(np.r_[cand, ends])
    k = np.arange(len(begin))
    begin = np.maximum.accumulate(begin - k) + k  # each stroke starts after the one before
    keep = end > begin
    begin, end = begin[keep], end[keep]
    sizes = end - begin + 1
    index = np.arange(sizes.sum()) - np.repeat(np.cumsum(sizes) - sizes, sizes) + np.repeat(begin, sizes)
    return lines.take(index, np.repeat(np.arange(len(sizes)), sizes))


def _thin_strokes(thin: ThinParts, to_eye: np.ndarray, to_clip: np.ndarray, size: tuple[int, int],
                  style: StrokeStyle, depth_range: tuple[float, float]) -> Polylines:
    """One stroke per thin part along its spine, as wide as the part looks from here (an
    edge-on leaf is a line), its ink paler with depth (back leaves pale, front ones dark)."""
    scale = size[1] / REFERENCE_ROWS
    spines, sides = thin.spines.reshape(-1, 3), thin.sides.reshape(-1, 3)
    centre, depth, w = _project(spines, to_eye, to_clip, size)
    a = _project(spines + sides, to_eye, to_clip, size)[0]
    b = _project(spines - sides, to_eye, to_clip, size)[0]
    line = np.repeat(np.arange(len(thin.spines)), thin.spines.shape[1])
    near, far = depth_range
    fade = np.clip((depth - near) / max(far - near, 1e-9), 0, 1)
    lines = Polylines(centre, centre, depth, np.maximum(vector_lengths(a - b), scale),
                      1 - np.clip(2.0 * style.atmosphere * fade, 0, 0.8), line)
    index = np.flatnonzero(np.bincount(line, w <= 0)[line] == 0)
    return lines.take(index, np.unique(line[index], return_inverse=True)[1].reshape(-1))


def tessellation_step(scale: float) -> float:
    """The arc length in px between a stroke's tessellated points in a frame of `scale` x
    REFERENCE_ROWS: STEP_PX at REFERENCE_ROWS, the same share of the drawing in a smaller frame,
    down to MIN_STEP_PX (a 128 x 96 frame's bamboo leaves curve within a few pixels), and no
    more than STEP_PX in a larger one (measured at 1024 x 768 only)."""
    return min(STEP_PX, max(MIN_STEP_PX, STEP_PX * scale))


def _spaced(s: np.ndarray, first: np.ndarray, step: float) -> np.ndarray:
    """Indices of the points to tessellate: each polyline's ends and the first point in each
    further `step` px of arc length `s`. A dense mesh's contour has points 0.05 px apart (the
    855k airplane: 92% of its segments under half a pixel), whose sliver triangles cost the
    rasteriser more than their pixels (half-pixel steps: path.frag 42 -> 13 ms a frame; 2 px
    steps: the ink frame 0.93x on the bunny, 0.89x on bamboo) and draw the same outline: a 2 px chord
    strays from a curve of radius 10 px by 0.05 px. Only the brush's bristles land elsewhere:
    against half-pixel steps, 0.3-0.7% of a 1024x768 ink frame's pixels move by more than 8
    levels (scripts/probe_stroke_step.py)."""
    last = np.r_[first[1:], True]
    bucket = np.floor(s / step)
    new = np.r_[True, bucket[1:] != bucket[:-1]]
    return np.flatnonzero(first | last | new)


def _triangles(lines: Polylines, taper: float, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """Two triangles per segment of every stroke, indexed: a left and a right vertex per point,
    each with its centreline point on the mesh, depth, side (-1, 1), arc length in brush
    repeats, position along the stroke, width and ink (VERTEX_FLOATS). Indexed, not six copies
    a segment: a third of the floats to build and upload."""
    s, length = _arc_length(lines.points, lines.line)
    kept = _spaced(s, _starts(lines.line), tessellation_step(scale))
    lines, s, length = lines.take(kept, lines.line[kept]), s[kept], length[kept]
    p, line = lines.points, lines.line
    t = s / np.maximum(length, 1e-9)
    first = _starts(line)
    last = np.roll(first, -1)
    last[-1] = True
    ahead = np.where(last, np.arange(len(p)), np.arange(len(p)) + 1)
    behind = np.where(first, np.arange(len(p)), np.arange(len(p)) - 1)
    tangent = rows(p, ahead) - rows(p, behind)
    tangent = unit_vectors(tangent, 1e-9)
    w = lines.width * _profile(t, taper)
    half = 0.5 * w + 0.75  # + the antialiasing ramp of path.frag
    # Across the stroke: the tangent turned a quarter (-ty, tx), half a width each side.
    across = (-tangent[:, 1] * half, tangent[:, 0] * half)
    u = s / (48.0 * scale)
    vertices = np.empty((len(p), 2, VERTEX_FLOATS), np.float32)  # point k: left 2k, right 2k + 1
    left, right = vertices[:, 0], vertices[:, 1]
    for axis in (0, 1):  # column by column: each a pass over whole arrays ((N, 2) rows loop row by row)
        left[:, axis], right[:, axis] = p[:, axis] + across[axis], p[:, axis] - across[axis]
    shared = ((2, lines.on_mesh[:, 0]), (3, lines.on_mesh[:, 1]), (4, lines.depth), (6, u), (7, t), (8, w),
              (9, lines.ink))
    for side, sign in ((left, 1.0), (right, -1.0)):
        side[:, 5] = sign
        for column, value in shared:
            side[:, column] = value
    i = 2 * np.flatnonzero(~last)  # a segment from each point but a stroke's last
    quads = np.stack([i, i + 1, i + 2, i + 1, i + 3, i + 2], axis=1)  # left k, right k, left k+1, ...
    return vertices.reshape(-1, VERTEX_FLOATS), quads.reshape(-1).astype(np.int32)
