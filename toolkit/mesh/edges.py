"""A mesh's undirected edges over welded positions (UV seams and flat-shading splits are not
edges), with the faces on each: the topology the line truth and the renderer's contour strokes
both read. Vectorised by one sort of integer edge keys (no per-edge loop)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from toolkit.mesh.core import Mesh


@dataclass(frozen=True)
class Edges:
    """positions (P, 3) float64 distinct positions; corners (M, 3) each face's position ids;
    ends (E, 2) position ids, lower first, sorted; keys (E,) lo * P + hi of each edge (sorted);
    halves (E, 2) the first two half-edges on the edge, 3 f + k running from corner k of face f
    to corner k + 1 (second -1 when it has one); count (E,) faces on it (> 2: non-manifold);
    flipped (E,) the two faces traverse it the same way (inconsistent orientation; coherent
    neighbours traverse a shared edge in opposite directions)."""

    positions: np.ndarray
    corners: np.ndarray
    ends: np.ndarray
    keys: np.ndarray
    halves: np.ndarray
    count: np.ndarray
    flipped: np.ndarray

    @cached_property
    def faces(self) -> np.ndarray:
        """(E, 2) the faces of `halves` (second -1 when the edge has one)."""
        return np.where(self.halves >= 0, self.halves // 3, -1)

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
    # Half-edge h = 3 f + k runs from corner k of face f to corner k + 1 (element-wise minimum
    # and maximum: a row-wise min over (6M, 2) pairs cost half the function).
    origin = corners.reshape(-1).astype(np.int64)
    target = corners[:, [1, 2, 0]].reshape(-1).astype(np.int64)
    key = np.minimum(origin, target) * len(positions) + np.maximum(origin, target)
    order = np.argsort(key, kind="stable")  # half-edges of one edge together, in id order
    sorted_keys = key[order]
    start = np.flatnonzero(np.r_[True, sorted_keys[1:] != sorted_keys[:-1]])
    keys, count = sorted_keys[start], np.diff(np.r_[start, len(order)])
    first = order[start]
    second = np.where(count >= 2, order[np.minimum(start + 1, len(order) - 1)], -1)
    flipped = (second >= 0) & (origin[first] == origin[np.maximum(second, 0)])
    ends = np.stack([keys // len(positions), keys % len(positions)], axis=1)
    return Edges(positions, corners, ends, keys, np.stack([first, second], axis=1), count, flipped)
