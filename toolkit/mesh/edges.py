"""A mesh's undirected edges over welded positions (UV seams and flat-shading splits are not
edges), with the faces on each: the topology the line truth and the renderer's contour strokes
both read. Vectorised with np.unique over integer edge keys (no per-edge loop)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.mesh.core import Mesh


@dataclass(frozen=True)
class Edges:
    """positions (P, 3) float64 distinct positions; corners (M, 3) each face's position ids;
    ends (E, 2) position ids, lower first, sorted; keys (E,) lo * P + hi of each edge (sorted);
    faces (E, 2) the first two faces on the edge (second -1 when it has one); count (E,) faces on
    it (> 2: non-manifold); flipped (E,) the two faces traverse it the same way (inconsistent
    orientation; coherent neighbours traverse a shared edge in opposite directions)."""

    positions: np.ndarray
    corners: np.ndarray
    ends: np.ndarray
    keys: np.ndarray
    faces: np.ndarray
    count: np.ndarray
    flipped: np.ndarray

    def edge_of(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Edge ids joining positions a[i] and b[i] (each pair must be an edge)."""
        lo, hi = np.minimum(a, b).astype(np.int64), np.maximum(a, b).astype(np.int64)
        return np.searchsorted(self.keys, lo * len(self.positions) + hi)


def weld(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """(distinct positions (P, 3) float64, faces (M, 3) over them): vertices split at UV seams merged."""
    positions, inverse = mesh.welded
    return positions.astype(np.float64), inverse[mesh.faces]


def mesh_edges(mesh: Mesh) -> Edges:
    """Every edge of `mesh` once, with its faces."""
    positions, corners = weld(mesh)
    directed = corners[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    lo, hi = directed.min(axis=1), directed.max(axis=1)
    keys, inverse, count = np.unique(lo * len(positions) + hi, return_inverse=True, return_counts=True)
    order = np.argsort(inverse.reshape(-1), kind="stable")
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    first = order[start]
    second = np.where(count >= 2, order[np.minimum(start + 1, len(order) - 1)], -1)
    faces = np.stack([first // 3, np.where(second >= 0, second // 3, -1)], axis=1)
    flipped = (second >= 0) & (directed[first, 0] == directed[np.maximum(second, 0), 0])
    ends = np.stack([keys // len(positions), keys % len(positions)], axis=1)
    return Edges(positions, corners, ends, keys, faces, count, flipped)
