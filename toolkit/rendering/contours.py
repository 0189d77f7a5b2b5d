"""Object-space lines for brush strokes: a mesh's contour, crease and boundary edges seen from
an eye, linked into chains (after Jiang et al., *Real-time GPU contour curves from 3D meshes*,
EGSR 2022: contour edges -> linked chains -> parameterised strokes; here on the CPU, vectorised
except the chain walk, which no library offers on an edge list).

Face-based contours (an edge between a face turned towards the eye and one turned away) are the
exact silhouette of the polygonal mesh, so a 482-vertex sphere's strokes follow its polygon, and
welded positions make UV seams and flat-shaded splits no lines.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.mesh.core import Mesh, face_normals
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

    @property
    def flipped(self) -> np.ndarray:
        return self.edges.flipped & (self.edges.count == 2)

    def edge_of(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return self.edges.edge_of(a, b)


def edge_graph(mesh: Mesh) -> EdgeGraph:
    """The edge graph of `mesh`: its edges, face normals and area-weighted position normals."""
    edges = mesh_edges(mesh)
    positions, corners = edges.positions, edges.corners
    two = edges.count == 2
    faces = np.stack([edges.faces[:, 0], np.where(two, edges.faces[:, 1], -1)], axis=1)
    normals = face_normals(positions, corners)
    areas = np.linalg.norm(np.cross(positions[corners[:, 1]] - positions[corners[:, 0]],
                                    positions[corners[:, 2]] - positions[corners[:, 0]]), axis=1)
    at_positions = np.zeros_like(positions)
    for k in range(3):
        np.add.at(at_positions, corners[:, k], normals * areas[:, None])
    at_positions /= np.maximum(np.linalg.norm(at_positions, axis=1, keepdims=True), 1e-12)
    f0, f1 = faces[:, 0], np.maximum(faces[:, 1], 0)
    cos = np.where(two, np.einsum("ij,ij->i", normals[f0], normals[f1]), 1.0)
    flipped = edges.flipped & two
    return EdgeGraph(edges, at_positions, faces, normals, positions[corners].mean(axis=1),
                     np.where(flipped, -cos, cos))


CURVE_SAMPLES = 4  # points per smooth contour edge (the edge's ends included once)


def curved_edges(graph: EdgeGraph, a: np.ndarray, b: np.ndarray, *,
                 crease_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Points on the edges a[i] -> b[i] as the smooth surface their vertex normals describe,
    CURVE_SAMPLES per edge from a (b excluded), and each point's normal: smooth edges (dihedral
    below `crease_angle`) become PN-triangle cubic edge curves (Vlachos et al. 2001: tangents at
    both ends perpendicular to their normals), so a 482-vertex sphere's strokes follow its round
    silhouette, not its polygon; creases and boundaries stay straight. (K, CURVE_SAMPLES, 3) each."""
    p0, p1 = graph.positions[a], graph.positions[b]
    n0, n1 = graph.normals[a], graph.normals[b]
    edges = graph.edge_of(a, b)
    smooth = ((graph.faces[edges, 1] >= 0) & (graph.dihedral_cos[edges] > np.cos(np.radians(crease_angle))))[:, None]
    w01 = np.einsum("ij,ij->i", p1 - p0, n0)[:, None] * smooth
    w10 = np.einsum("ij,ij->i", p0 - p1, n1)[:, None] * smooth
    b1, b2 = (2 * p0 + p1 - w01 * n0) / 3, (2 * p1 + p0 - w10 * n1) / 3
    t = (np.arange(CURVE_SAMPLES) / CURVE_SAMPLES)[None, :, None]
    points = ((1 - t) ** 3 * p0[:, None] + 3 * (1 - t) ** 2 * t * b1[:, None] + 3 * (1 - t) * t ** 2 * b2[:, None]
              + t ** 3 * p1[:, None])
    normals = (1 - t) * n0[:, None] + t * n1[:, None]
    return points, normals / np.maximum(np.linalg.norm(normals, axis=2, keepdims=True), 1e-12)


def line_edges(graph: EdgeGraph, eye: np.ndarray, *, crease_angle: float) -> np.ndarray:
    """Ids of the edges to draw from `eye` (model space): contours (one face towards the eye,
    one away), creases (dihedral angle above `crease_angle`, at least one face towards the eye)
    and boundaries (open or non-manifold edges). Visibility is the depth test's job."""
    facing = np.einsum("ij,ij->i", graph.face_normals, np.asarray(eye, float) - graph.centroids) > 0
    two = graph.faces[:, 1] >= 0
    front0 = facing[graph.faces[:, 0]]
    front1 = facing[np.maximum(graph.faces[:, 1], 0)]
    contour = two & ((front0 != front1) ^ graph.flipped)
    crease = two & (graph.dihedral_cos < np.cos(np.radians(crease_angle))) & (front0 | front1)
    return np.flatnonzero(contour | crease | ~two)


def chains(ends: np.ndarray) -> list[np.ndarray]:
    """Link edges (K, 2) into chains of position ids: maximal paths through positions of degree
    2, so a chain ends at a line end or a junction; closed loops start at their smallest id."""
    if not len(ends):
        return []
    flat = ends.reshape(-1)
    order = np.argsort(flat, kind="stable")
    ids, starts, degree = np.unique(flat[order], return_index=True, return_counts=True)
    slot = {int(v): i for i, v in enumerate(ids)}
    incident = order // 2  # edges in the order of their sorted end ids
    used = np.zeros(len(ends), bool)
    out: list[np.ndarray] = []

    def walk(v: int, e: int) -> np.ndarray:
        path = [v]
        while True:
            used[e] = True
            a, b = ends[e]
            v = int(b if a == v else a)
            path.append(v)
            i = slot[v]
            if degree[i] != 2:
                return np.array(path)
            pair = incident[starts[i]:starts[i] + 2]
            e = int(pair[0] if pair[1] == e else pair[1])
            if used[e]:
                return np.array(path)

    for i in np.flatnonzero(degree != 2):  # open chains first, from every end and junction
        for e in incident[starts[i]:starts[i] + degree[i]]:
            if not used[e]:
                out.append(walk(int(ids[i]), int(e)))
    for e in range(len(ends)):  # what is left is closed loops
        if not used[e]:
            out.append(walk(int(min(ends[e])), e))
    return out
