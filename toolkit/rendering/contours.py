"""Object-space lines for brush strokes: a mesh's contour, crease and boundary edges seen from
an eye, linked into chains (after Jiang et al., *Real-time GPU contour curves from 3D meshes*,
EGSR 2022: contour edges -> linked chains -> parameterised strokes; here on the CPU, vectorised,
the chain linking by pointer jumping, which no library offers on an edge list).

Face-based contours (an edge between a face turned towards the eye and one turned away) are the
exact silhouette of the polygonal mesh, so a 482-vertex sphere's strokes follow its polygon, and
welded positions make UV seams and flat-shaded splits no lines.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from toolkit.mesh.core import Mesh, rows, rowwise, unit_vectors, vector_lengths
from toolkit.mesh.edges import Edges, mesh_edges


@dataclass(frozen=True)
class EdgeGraph:
    """A mesh's edges (mesh/edges.py) with what the strokes read of them, built once per mesh.

    edges: the topology; normals (P, 3) area-weighted unit normals at positions; faces (E, 2)
    the edge's two faces, -1 unless exactly two (boundary and non-manifold edges are lines);
    face_normals (M, 3) unit; centroids (M, 3); dihedral_cos (E,) cosine between the two
    faces' normals (1 where they are not two)."""

    edges: Edges
    normals: np.ndarray
    faces: np.ndarray
    face_normals: np.ndarray
    centroids: np.ndarray
    dihedral_cos: np.ndarray

    @property
    def positions(self) -> np.ndarray:
        return self.edges.positions

    @property
    def ends(self) -> np.ndarray:
        return self.edges.ends

    @property
    def corners(self) -> np.ndarray:
        return self.edges.corners

    @cached_property  # this and the two below: per mesh, not per frame (2.5M edges on the 855k airplane)
    def flipped(self) -> np.ndarray:
        return self.edges.flipped & (self.edges.count == 2)

    @cached_property
    def sides(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(E,) whether each edge has two faces, its first face, its second (0 when none)."""
        return self.faces[:, 1] >= 0, self.faces[:, 0], np.maximum(self.faces[:, 1], 0)

    def creases(self, crease_angle: float) -> np.ndarray:
        """(E,) two-faced edges whose dihedral angle exceeds `crease_angle` degrees."""
        if crease_angle not in self._creases:
            self._creases[crease_angle] = self.sides[0] & (self.dihedral_cos < np.cos(np.radians(crease_angle)))
        return self._creases[crease_angle]

    @cached_property
    def _creases(self) -> dict[float, np.ndarray]:
        return {}

    @cached_property
    def face_offsets(self) -> np.ndarray:
        """(M,) n . centroid of each face: a face faces an eye e where n . e > its offset, one
        matrix-vector product a frame instead of (M, 3) differences (38 -> 4 ms, 1.7M faces)."""
        return np.einsum("ij,ij->i", self.face_normals, self.centroids)

    def edge_of(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return self.edges.edge_of(a, b)


def edge_graph(mesh: Mesh) -> EdgeGraph:
    """The edge graph of `mesh`: its edges, face normals and area-weighted position normals."""
    edges = mesh_edges(mesh)
    positions, corners = edges.positions, edges.corners
    two = edges.count == 2
    faces = np.stack([edges.faces[:, 0], np.where(two, edges.faces[:, 1], -1)], axis=1)
    # Built once per mesh, but 1.7M faces on the 855k airplane: rows gathered once by np.take,
    # one cross product for the face normals (face_normals' values) and the area weights, sums
    # by bincount in np.add.at's order (corner 0 of every face, then 1, 2).
    p0, p1, p2 = (rows(positions, corners[:, k]) for k in range(3))
    cross = np.cross(p1 - p0, p2 - p0)
    normals = unit_vectors(cross)
    weighted = rowwise(np.multiply, normals, vector_lengths(cross))
    at = corners.T.reshape(-1)
    at_positions = unit_vectors(np.stack([np.bincount(at, np.tile(weighted[:, c], 3), minlength=len(positions))
                                          for c in range(3)], axis=1), 1e-12)
    f0, f1 = faces[:, 0], np.maximum(faces[:, 1], 0)
    cos = np.where(two, np.einsum("ij,ij->i", rows(normals, f0), rows(normals, f1)), 1.0)
    flipped = edges.flipped & two
    return EdgeGraph(edges, at_positions, faces, normals, (p0 + p1 + p2) / 3, np.where(flipped, -cos, cos))


CURVE_SAMPLES = 4  # points per smooth contour edge (the edge's ends included once)


def curved_edges(graph: EdgeGraph, a: np.ndarray, b: np.ndarray, *,
                 crease_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Points on the edges a[i] -> b[i] as the smooth surface their vertex normals describe,
    CURVE_SAMPLES per edge from a (b excluded), and each point's normal: smooth edges (dihedral
    below `crease_angle`) become PN-triangle cubic edge curves (Vlachos et al. 2001: tangents at
    both ends perpendicular to their normals), so a 482-vertex sphere's strokes follow its round
    silhouette, not its polygon; creases and boundaries stay straight. (CURVE_SAMPLES, K, 3)
    each, sample by sample: each sample's (K, 3) points in one pass over whole arrays (an array
    of samples per edge, (K, CURVE_SAMPLES, 3), broadcast 3-long rows: 5x the time)."""
    p0, p1 = rows(graph.positions, a), rows(graph.positions, b)
    n0, n1 = rows(graph.normals, a), rows(graph.normals, b)
    edges = graph.edge_of(a, b)
    smooth = (graph.faces[edges, 1] >= 0) & (graph.dihedral_cos[edges] > np.cos(np.radians(crease_angle)))
    w01 = np.einsum("ij,ij->i", p1 - p0, n0) * smooth
    w10 = np.einsum("ij,ij->i", p0 - p1, n1) * smooth
    b1 = (2 * p0 + p1 - rowwise(np.multiply, n0, w01)) / 3
    b2 = (2 * p1 + p0 - rowwise(np.multiply, n1, w10)) / 3
    points = np.empty((CURVE_SAMPLES, len(a), 3))
    normals = np.empty((CURVE_SAMPLES, len(a), 3))
    for k in range(CURVE_SAMPLES):  # Bernstein weights of t = k / CURVE_SAMPLES: exact dyadic numbers
        t = k / CURVE_SAMPLES
        points[k] = (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * b1 + 3 * (1 - t) * t ** 2 * b2 + t ** 3 * p1
        normals[k] = (1 - t) * n0 + t * n1
    return points, unit_vectors(normals, 1e-12)


def line_edges(graph: EdgeGraph, eye: np.ndarray, *, crease_angle: float) -> np.ndarray:
    """Ids of the edges to draw from `eye` (model space): contours (one face towards the eye,
    one away), creases (dihedral angle above `crease_angle`, at least one face towards the eye)
    and boundaries (open or non-manifold edges). Visibility is the depth test's job."""
    facing = graph.face_normals @ np.asarray(eye, float) > graph.face_offsets
    two, f0, f1 = graph.sides
    front0, front1 = facing[f0], facing[f1]
    contour = two & ((front0 != front1) ^ graph.flipped)
    crease = graph.creases(crease_angle) & (front0 | front1)
    return np.flatnonzero(contour | crease | ~two)


def chains(ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Link edges (K, 2) into chains of position ids: maximal paths through positions of degree
    2, so a chain ends at a line end or a junction; a closed loop starts and ends at the smaller
    end of its lowest edge. Returns the ids chain after chain and each id's chain number: open
    chains first, each from its end met first in id order, then loops by their lowest edge.

    Vectorised over half-edges (h leaves ends.flat[h] along edge h // 2) by pointer jumping: a
    Python walk along the edges cost 9 ms a bamboo frame."""
    if not len(ends):
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    flat = ends.reshape(-1).astype(np.int64)
    n = len(flat)
    half = np.arange(n)
    order = np.argsort(flat, kind="stable")        # half-edges by (from id, h): the visiting order
    rank = np.empty(n, np.int64)
    rank[order] = half
    _, group, degree = np.unique(flat, return_inverse=True, return_counts=True)
    first = np.r_[0, np.cumsum(degree)[:-1]][group]  # where each half-edge's from-id group starts
    through = degree[group] == 2                    # from-id of degree 2: a path passes through it
    # The successor of h: at its to-id, the other half-edge leaving it, when that id has degree 2.
    back = half ^ 1
    partner = order[np.clip(2 * first[back] + 1 - rank[back], 0, n - 1)]  # meaningful where `through`
    succ = np.where(through[back], partner, -1)
    steps = int(np.ceil(np.log2(n))) + 2
    last, dist = _jump_to_ends(succ, steps)
    on_path = succ[last] < 0
    ids, chain = _open_chains(np.flatnonzero(~through), rank, last, dist, on_path, flat)
    loops = np.flatnonzero(~on_path)
    if len(loops):
        ids_loop, chain_loop = _loops(loops, succ, flat, steps)
        ids, chain = np.r_[ids, ids_loop], np.r_[chain, chain_loop + (chain[-1] + 1 if len(chain) else 0)]
    return ids, chain


def _open_chains(starts: np.ndarray, rank: np.ndarray, last: np.ndarray, dist: np.ndarray, on_path: np.ndarray,
                 flat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The open chains from the half-edges leaving a line end or junction (`starts`): each is met
    from both ends, and walked from the end whose half-edge comes first in the visiting order."""
    starts = starts[rank[starts] < rank[last[starts] ^ 1]]
    starts = starts[np.argsort(rank[starts])]
    chain_of_end = np.full(len(flat), -1)
    chain_of_end[last[starts]] = np.arange(len(starts))
    member = np.flatnonzero(on_path)
    member = member[chain_of_end[last[member]] >= 0]
    c = chain_of_end[last[member]]
    size = dist[starts] + 2                          # ids per chain: its half-edges and the last to-id
    offset = np.r_[0, np.cumsum(size)[:-1]]
    ids = np.empty(int(size.sum()), np.int64)
    ids[offset[c] + dist[starts][c] - dist[member]] = flat[member]
    ids[offset + size - 1] = flat[last[starts] ^ 1]
    return ids, np.repeat(np.arange(len(starts)), size)


def _jump_to_ends(succ: np.ndarray, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Pointer jumping: each half-edge's last half-edge and distance to it (on a loop, some
    half-edge of the loop: succ of that is still >= 0), at most `steps` doublings.

    It stops once a doubling brings no half-edge to its end: path distances run 0, 1, 2 ... up
    its path, so after j doublings one at a distance beyond 2^j means one at 2^j + 1, which the
    next doubling would bring there; every path's values are then final."""
    half = np.arange(len(succ))
    last = np.where(succ >= 0, succ, half)
    dist = (succ >= 0).astype(np.int64)
    at_end = -1
    for _ in range(steps):
        ahead = dist[last]  # 0 only where `last` is an end
        now = int(np.count_nonzero(ahead == 0))
        if now == at_end:
            break
        at_end = now
        dist = dist + ahead
        last = last[last]
    return last, dist


def _loops(members: np.ndarray, succ: np.ndarray, flat: np.ndarray, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Closed loops among the half-edges `members` (both directions of each): by lowest edge,
    each walked from the smaller end of that edge along it, its first id repeated at its end."""
    n = len(succ)
    low_edge = np.full(n, n)
    low_half = np.full(n, n)
    low_edge[members], low_half[members] = members // 2, members
    jump = succ.copy()
    for _ in range(steps):                           # each directed loop's lowest edge and half-edge
        ahead = jump[members]
        edge_now, half_now = low_edge[members], low_half[members]
        edge_next, half_next = np.minimum(edge_now, low_edge[ahead]), np.minimum(half_now, low_half[ahead])
        # Nothing lowered: each value is at most the one a jump ahead, so constant around every
        # cycle of the jump, and of its square: a fixed point, as the remaining steps would reach.
        if np.array_equal(edge_next, edge_now) and np.array_equal(half_next, half_now):
            break
        low_edge[members], low_half[members] = edge_next, half_next
        jump[members] = jump[ahead]
    edge = low_edge[members]
    start = 2 * edge + (flat[2 * edge + 1] < flat[2 * edge])  # leaving the smaller end
    keep = low_half[members] == low_half[start]
    members, edge, start = members[keep], edge[keep], start[keep]
    kept = np.zeros(n, bool)
    kept[members] = True
    cut = np.where(kept & ~np.isin(succ, start), succ, -1)  # each kept loop opened before its start
    _, dist = _jump_to_ends(cut, steps)
    loop_edges, loop_of = np.unique(edge, return_inverse=True)
    size = np.bincount(loop_of) + 1
    offset = np.r_[0, np.cumsum(size)[:-1]]
    starts = start[np.unique(loop_of, return_index=True)[1]]
    out = np.empty(int(size.sum()), np.int64)
    out[offset[loop_of] + dist[starts][loop_of] - dist[members]] = flat[members]
    out[offset + size - 1] = flat[starts]
    return out, np.repeat(np.arange(len(loop_edges)), size)
