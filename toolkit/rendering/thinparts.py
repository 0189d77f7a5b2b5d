"""Thin open parts of a mesh (leaves, blades, ribbons) found from its geometry, each reduced to
a spine with a width, so the ink look paints it as one tapered stroke instead of outlining its
polygons. A part is thin when it is open, its boundary is long for its area (a strip's
perimeter squared over its area is ~4 x length / width; a tube's rim gives ~4 pi d / L, a
closed body none) and its spine is long for its width (a square sheet's ratio is 16, but it is
no blade).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.rendering.contours import EdgeGraph

STATIONS = 9            # points along each spine
THIN_RATIO = 15.0       # boundary length squared / area above which an open part may be thin
ELONGATION = 3.0        # and its spine at least this many times its widest width (a square sheet is not)
MIN_POSITIONS = 2 * STATIONS  # fewer points give no spine to speak of (a lone triangle is no leaf)


@dataclass(frozen=True)
class ThinParts:
    """faces (M,) bool: the faces of thin parts; spines (L, STATIONS, 3) points along each
    part; sides (L, STATIONS, 3) half-width vectors across it at those points."""

    faces: np.ndarray
    spines: np.ndarray
    sides: np.ndarray


def find_thin_parts(graph: EdgeGraph) -> ThinParts:
    """The thin parts of a mesh's edge graph (scipy.sparse.csgraph: components, distances).
    A closed mesh has none, found without importing SciPy (0.17 s of a render's start-up)."""
    n_faces = len(graph.face_normals)
    two = graph.faces[:, 1] >= 0
    if two.all():
        return ThinParts(np.zeros(n_faces, bool), np.zeros((0, STATIONS, 3)), np.zeros((0, STATIONS, 3)))
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components, dijkstra

    f0, f1 = graph.faces[two, 0], graph.faces[two, 1]
    neighbours = coo_matrix((np.ones(len(f0)), (f0, f1)), shape=(n_faces, n_faces))
    _, label = connected_components(neighbours, directed=False)
    corner = graph.positions[graph.ends]
    edge_length = np.linalg.norm(corner[:, 1] - corner[:, 0], axis=1)
    boundary = np.bincount(label[graph.faces[~two, 0]], edge_length[~two], minlength=label.max() + 1)
    p = graph.positions[graph.corners]
    face_area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    area = np.bincount(label, face_area, minlength=label.max() + 1)
    thin = (boundary ** 2 > THIN_RATIO * np.maximum(area, 1e-12)) & (boundary > 0)
    spines, sides = [], []
    n = len(graph.positions)
    adjacency = coo_matrix((edge_length, (graph.ends[:, 0], graph.ends[:, 1])), shape=(n, n)).tocsr()
    for part in np.flatnonzero(thin):
        ids = np.unique(graph.corners[label == part])
        if len(ids) < MIN_POSITIONS:
            thin[part] = False
            continue
        spine, side = _spine(graph.positions[ids], adjacency[ids][:, ids], dijkstra)
        spine_length = float(np.linalg.norm(np.diff(spine, axis=0), axis=1).sum())
        if spine_length < ELONGATION * 2 * float(np.linalg.norm(side, axis=1).max()):
            thin[part] = False
            continue
        spines.append(spine)
        sides.append(side)
    faces = thin[label]
    empty = np.zeros((0, STATIONS, 3))
    return ThinParts(faces, np.array(spines) if spines else empty, np.array(sides) if sides else empty)


def _spine(points: np.ndarray, adjacency, dijkstra) -> tuple[np.ndarray, np.ndarray]:
    """STATIONS points from one end of a part to the other (geodesic distance along its edges
    from the point farthest from its centre), and the half-width across it at each."""
    base = int(np.argmax(np.linalg.norm(points - points.mean(axis=0), axis=1)))
    from_base = dijkstra(adjacency, directed=False, indices=base)
    from_base[~np.isfinite(from_base)] = 0.0
    t = from_base / max(from_base.max(), 1e-12)
    bins = np.minimum((t * STATIONS).astype(int), STATIONS - 1)
    spine, side = np.zeros((STATIONS, 3)), np.zeros((STATIONS, 3))
    for k in range(STATIONS):
        sel = points[bins == k] if np.any(bins == k) else points[[int(np.argmin(np.abs(t - (k + 0.5) / STATIONS)))]]
        spine[k] = sel.mean(axis=0)
        if len(sel) > 1:
            vt = np.linalg.svd(sel - spine[k], full_matrices=False)[2]
            spread = (sel - spine[k]) @ vt[0]
            side[k] = vt[0] * 0.5 * float(spread.max() - spread.min())
    return spine, side
