"""Where on screen the objects of a frame lie: the pixels a post pass can change.

On llvmpipe a full-screen pass costs per pixel it is scissored to, so the passes are drawn
over bands of rows, each cut to the objects' projected convex hull grown by the pass's
reach (16 bands cover 25% fewer pixels than the hull's rectangle for the bunny). Every band
draws the same full-screen triangle, so a pixel inside gets the value the rectangle gave it,
and a background pixel outside the value a band would give it (post.vert's view ray is
skybox.vert's): the bands change no pixel (tested), only the work.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from toolkit.camera import Camera

Rect = tuple[int, int, int, int]  # x, y, w, h in pixels, GL's bottom-left origin
BANDS = 16
EDGE_ON = 0.02  # a hull triangle this near edge-on (x its extent) counts as on the silhouette
FINE_DIRECTIONS = 64  # the second filter's polygon: few points of a mesh's silhouette lie outside it
_ANGLES = np.arange(FINE_DIRECTIONS) * (2 * math.pi / FINE_DIRECTIONS)
_COS, _SIN = np.cos(_ANGLES)[:, None], np.sin(_ANGLES)[:, None]


@dataclass(frozen=True)
class Footprint:
    """Where a frame's objects lie on a width x height screen: their extreme points projected to
    pixels (N, 2), or None when one lies behind the near plane (then any pixel may be theirs)."""

    points: np.ndarray | None
    width: int
    height: int

    def rect(self, margin: int) -> Rect:
        """Pixel rectangle covering every point plus `margin` pixels, clipped to the screen.
        Not the bounding sphere: at the default view the bunny's sphere covered 97% of the frame."""
        if self.points is None:
            return 0, 0, self.width, self.height
        (x0, x1), (y0, y1) = self._extent
        lo_x, hi_x = (min(max(v, 0), self.width) for v in (math.floor(x0) - margin, math.ceil(x1) + margin))
        lo_y, hi_y = (min(max(v, 0), self.height) for v in (math.floor(y0) - margin, math.ceil(y1) + margin))
        return lo_x, lo_y, max(hi_x - lo_x, 0), max(hi_y - lo_y, 0)

    @cached_property
    def _extent(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """(min, max) of the points' x and of their y, per column: NumPy's min(axis=0) over an
        (N, 2) array runs its inner loop N times (2 ms for the bunny's 28k points, 0.05 ms so)."""
        xs, ys = self.points[:, 0], self.points[:, 1]
        return (float(xs.min()), float(xs.max())), (float(ys.min()), float(ys.max()))

    @cached_property
    def hull(self) -> np.ndarray | None:
        """The points' convex hull (K, 2) in order; None without points or with fewer than 3."""
        if self.points is None:
            return None
        hull = convex_hull(self.points)
        return hull if len(hull) >= 3 else None

    def bands(self, margin: int, count: int = BANDS) -> list[Rect]:
        """Scissor rectangles, one per band of rows of `rect(margin)`, that together hold every
        pixel within `margin` (in x and y) of the hull, hence of the objects."""
        rect = self.rect(margin)
        if self.hull is None or rect[2] == 0 or rect[3] == 0:
            return [rect]
        x, y, w, h = rect
        step = math.ceil(h / count)
        starts = list(range(y, y + h, step))
        ends = [min(y0 + step, y + h) for y0 in starts]
        lows, highs = _hull_extents(self.hull, np.array(starts, float) - margin, np.array(ends, float) + margin)
        out = []
        for y0, y1, lo, hi in zip(starts, ends, lows.tolist(), highs.tolist()):
            if lo > hi:  # no part of the hull this near the band
                continue
            x0, x1 = max(math.floor(lo) - margin, x), min(math.ceil(hi) + margin, x + w)
            if x1 > x0:
                out.append((x0, y0, x1 - x0, y1 - y0))
        return out or [rect]


def outside(bands: list[Rect], width: int, height: int) -> list[Rect]:
    """Rectangles that together hold every pixel of the width x height screen outside `bands`
    (bands of rows, as `Footprint.bands` gives: no two share a row), and no pixel inside."""
    out, row = [], 0
    for x, y, w, h in sorted((b for b in bands if b[2] > 0 and b[3] > 0), key=lambda b: b[1]):
        out += [(0, row, width, y - row)] * (y > row)
        out += [(0, y, x, h)] * (x > 0) + [(x + w, y, width - x - w, h)] * (x + w < width)
        row = y + h
    return out + [(0, row, width, height - row)] * (height > row)


def footprint(camera: Camera, extremes: list[np.ndarray], width: int, height: int) -> Footprint:
    """The footprint of objects whose extreme points (world space: each mesh's hull vertices,
    `GpuMesh.extremes`) are `extremes`, seen by `camera`."""
    view_proj = camera.projection(width / height) @ camera.view()
    # Coordinates as rows (4, N): each step a contiguous pass; (N, 4) rows cost 3x as much.
    clip = view_proj[:, :3] @ np.concatenate(extremes).T + view_proj[:, 3:]
    if np.any(clip[3] <= camera.near):
        return Footprint(None, width, height)
    pixels = (clip[:2] / clip[3] + 1) / 2 * np.array([[width], [height]])
    return Footprint(np.ascontiguousarray(pixels.T), width, height)


def _hull_extents(hull: np.ndarray, y_lo: np.ndarray, y_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x-extent (lows, highs) of a convex polygon (its vertices in order) within each slab of rows
    y_lo[i]..y_hi[i]: reached at a vertex inside the slab or where an edge crosses one of its two
    lines; (inf, -inf) for a slab it does not reach. All slabs in whole-array steps (a loop over
    them cost 1.9 ms a frame, the same values)."""
    hx, hy = hull[:, 0:1], hull[:, 1:2]                     # (K, 1): vertices against slabs as columns
    bx, by = _following(hull[:, 0])[:, None], _following(hull[:, 1])[:, None]
    inside = (hy >= y_lo) & (hy <= y_hi)
    lows = np.where(inside, hx, math.inf).min(axis=0)
    highs = np.where(inside, hx, -math.inf).max(axis=0)
    for line in (y_lo, y_hi):
        crosses = (hy - line) * (by - line) < 0
        with np.errstate(divide="ignore", invalid="ignore"):  # only crossing edges are kept
            xs = hx + (line - hy) / (by - hy) * (bx - hx)
        lows = np.minimum(lows, np.where(crosses, xs, math.inf).min(axis=0))
        highs = np.maximum(highs, np.where(crosses, xs, -math.inf).max(axis=0))
    return lows, highs


def hull_and_facets(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """(K, 3) points whose projection bounds that of `vertices` (N, 3) from any eye: their convex
    hull's vertices (a perspective division is quasi-linear, so its extremes over a mesh lie on
    them), with the hull's F triangles as `Silhouette` reads them, (10, F): rows 0-3 their outward
    planes (normal, offset: n.x + offset > 0 outside), 4-6 their corners (rows of the K points),
    7-9 their neighbouring triangles (indices as floats; one array for the cache, a contiguous row
    per quantity). One Qhull run (SciPy's) for both: a second over the hull's own points cost as
    much again where every vertex is on the hull (23 s more for a 2.5M-vertex sphere). A flat
    mesh (a degenerate hull): its bounding box's corners, and no triangles."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(vertices)
    except (QhullError, ValueError):
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        return np.array([[(lo, hi)[i >> k & 1][k] for k in range(3)] for i in range(8)]), None
    row = np.full(len(vertices), -1, np.intp)
    row[hull.vertices] = np.arange(len(hull.vertices))
    return vertices[hull.vertices], _facets(hull, row)


def hull_facets(points: np.ndarray) -> np.ndarray:
    """`hull_and_facets`' triangles of the hull of `points` (K, 3), corners as rows of `points`
    itself: for points not all on their hull (a small mesh's every vertex)."""
    from scipy.spatial import ConvexHull

    return _facets(ConvexHull(points), np.arange(len(points)))


def _facets(hull, row: np.ndarray) -> np.ndarray:
    """A SciPy hull's planes, corners (`row` of each input point) and neighbours, one row each."""
    return np.ascontiguousarray(np.hstack([hull.equations, row[hull.simplices], hull.neighbors]).T, np.float64)


class Silhouette:
    """A convex hull's triangles, to find the hull points on its silhouette from an eye.

    A projected hull vertex lies on the silhouette (a plane through the eye supports the hull
    there), so only those points need projecting: a 58,082-point sphere's hull has about 1,100
    on it, and its screen hull cost 12 ms a frame from all of them."""

    def __init__(self, facets: np.ndarray) -> None:
        # `hull_and_facets`' rows: each step below is one pass over contiguous values.
        self.normal, self.offset = facets[0:3], facets[3]
        self.corners = facets[4:7].T.astype(np.intp)  # (F, 3)
        self.neighbours = facets[7:10].astype(np.intp)

    def rows(self, eye: np.ndarray, scale: float) -> np.ndarray:
        """Hull points (rows of the points it was made from) of every triangle that faces `eye`
        (the points' space; `scale` their extent) while a neighbour does not, or the other way
        round, or that is nearly edge-on (the eye within EDGE_ON * scale of its plane): they hold
        every point whose projection can be a vertex of the projected hull; the rest project
        inside it. The margin keeps the points just inside the silhouette too, which the screen
        hull's float32 rounding can put on its edge (one 3e-6 px outside was seen without it)."""
        side = self.normal[0] * eye[0] + self.normal[1] * eye[1] + self.normal[2] * eye[2] + self.offset
        margin = EDGE_ON * scale
        kind = (side > margin).astype(np.int8) - (side < -margin)
        seam = kind == 0
        for neighbour in self.neighbours:
            seam |= np.take(kind, neighbour) != kind
        return np.unique(self.corners[seam])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Vertices (K, 2) of the convex hull of (N, 2) points, counter-clockwise (y up), without
    collinear ones; K < 3 for fewer than three points off one line. The points are rounded to
    float32 first, as OpenCV's hull (the one this replaces) takes them, so both give the same
    polygon (tested: the same vertices but where three lie on a line within rounding, and the
    same scissor bands on 16,200 footprints).

    By hand: OpenCV's or SciPy's hull costs its import (50 / 560 ms) at every ink render's
    start. Points strictly inside a polygon of extreme points cannot be vertices (Akl and
    Toussaint 1978): whole-array filters by an octagon, then a 64-gon, leave about a hundred of
    the bunny's 28k for Andrew's monotone chain (1979), 1.9 ms against OpenCV's 2.6."""
    x = points[:, 0].astype(np.float32).astype(np.float64)
    y = points[:, 1].astype(np.float32).astype(np.float64)
    if len(x) > 8:
        plus, minus = x + y, x - y
        corners = [x.argmax(), plus.argmax(), y.argmax(), minus.argmin(),
                   x.argmin(), plus.argmin(), y.argmin(), minus.argmax()]
        x, y = _outside(x, y, x[corners], y[corners])
    if len(x) > FINE_DIRECTIONS:
        corners = (_COS * x + _SIN * y).argmax(axis=1)
        x, y = _outside(x, y, x[corners], y[corners])
    order = np.lexsort((y, x))
    ordered = list(zip(x[order].tolist(), y[order].tolist()))
    lower, upper = _chain(ordered), _chain(ordered[::-1])
    return np.array(lower[:-1] + upper[:-1], np.float64).reshape(-1, 2)


def _outside(x: np.ndarray, y: np.ndarray, px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The points (x, y) not strictly inside the convex polygon (px, py), whose vertices run
    counter-clockwise (repeats allowed). A point on an edge is kept; one within rounding of it
    may go either way, which moves the hull by less than that rounding."""
    distinct = (px != _following(px)) | (py != _following(py))
    ax, ay = px[distinct], py[distinct]
    if len(ax) < 3:
        return x, y
    dx, dy = _following(ax) - ax, _following(ay) - ay
    inside = np.ones(len(x), bool)
    for k in range(len(ax)):
        inside &= dx[k] * (y - ay[k]) > dy[k] * (x - ax[k])
    return x[~inside], y[~inside]


def _following(values: np.ndarray) -> np.ndarray:
    """Each polygon vertex's successor (np.roll(values, -1), without its axis handling: 10x
    faster on the few dozen values of a hull, five calls a frame)."""
    return np.concatenate((values[1:], values[:1]))


def _chain(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """One half of Andrew's monotone chain: the hull's vertices from the first of the sorted
    points to the last, turning left only (a right turn or a straight line drops the middle)."""
    out: list[tuple[float, float]] = []
    for x, y in points:
        while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (y - out[-2][1])
                                 <= (out[-1][1] - out[-2][1]) * (x - out[-2][0])):
            out.pop()
        out.append((x, y))
    return out
