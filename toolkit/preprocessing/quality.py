"""Mesh quality measures for preprocessing reports: Hausdorff distance, triangle shape, topology."""

from __future__ import annotations

import numpy as np

from toolkit.mesh.core import Mesh
from toolkit.mesh.edges import Edges, mesh_edges


_HAUSDORFF: dict[tuple[str, str], tuple[float, float]] = {}  # repair's bound and its step report ask alike


def hausdorff_pct(a: Mesh, b: Mesh) -> tuple[float, float]:
    """Symmetric Hausdorff (mean, max) between two meshes in % of a's bounding-box diagonal.

    pymeshlab's sampled distance, both directions, sampling vertices and faces; remembered by
    the two meshes' content, so the same pair is sampled once.
    """
    key = (a.content_hash(), b.content_hash())
    if key not in _HAUSDORFF:
        if len(_HAUSDORFF) >= 64:
            _HAUSDORFF.pop(next(iter(_HAUSDORFF)))
        _HAUSDORFF[key] = _sampled_hausdorff(a, b)
    return _HAUSDORFF[key]


def _sampled_hausdorff(a: Mesh, b: Mesh) -> tuple[float, float]:
    import pymeshlab

    ms = pymeshlab.MeshSet()
    for m in (a, b):
        ms.add_mesh(pymeshlab.Mesh(m.vertices.astype(np.float64), m.faces.astype(np.int32)))
    diag = float(np.linalg.norm(a.vertices.max(0) - a.vertices.min(0)))
    results = []
    for sampled, target, n in ((0, 1, a.vertex_count), (1, 0, b.vertex_count)):
        r = ms.get_hausdorff_distance(sampledmesh=sampled, targetmesh=target, sampleface=True,
                                      samplenum=int(min(max(n, 1000), 200_000)))
        results.append(r)
    mean = max(r["mean"] for r in results) / diag * 100
    worst = max(r["max"] for r in results) / diag * 100
    return float(mean), float(worst)


def same_surface(a: Mesh, b: Mesh) -> bool:
    """Whether two meshes have the same triangles in space (vertex splits, reordering, winding
    and normals aside): equal distinct positions and equal sets of triangles over them."""
    if a.face_count != b.face_count:
        return False
    (pa, ia), (pb, ib) = a.welded, b.welded
    if pa.shape != pb.shape or not np.array_equal(pa, pb):
        return False
    return bool(np.array_equal(_triangle_keys(ia[a.faces], len(pa)), _triangle_keys(ib[b.faces], len(pb))))


def _triangle_keys(faces: np.ndarray, n: int) -> np.ndarray:
    """The triangles over `n` positions, each as its sorted corner ids, in sorted order (one
    int64 key each while ids fit in 21 bits: a 1-D sort, 10x faster than sorting rows)."""
    f = np.sort(faces, axis=1).astype(np.int64)
    if n < 1 << 21:
        return np.sort((f[:, 0] << 42) | (f[:, 1] << 21) | f[:, 2])
    return f[np.lexsort(f.T[::-1])]


def triangle_shapes(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """Per face, from one pass over the triangles: its smallest corner angle in degrees (one arccos,
    of the largest corner cosine) and its aspect ratio, longest edge
    over shortest altitude, normalised so an equilateral triangle is 1. Edge by edge in (M, 3)
    arrays: 0.56 s on 1.7M faces, 2.7 s as separate angle and aspect passes."""
    p, f = mesh.vertices.astype(np.float64), mesh.faces
    c0, c1, c2 = p[f[:, 0]], p[f[:, 1]], p[f[:, 2]]
    e0, e1, e2 = c1 - c0, c2 - c1, c0 - c2  # edge k runs from corner k to corner k + 1
    l0, l1, l2 = np.sqrt(_dot(e0, e0)), np.sqrt(_dot(e1, e1)), np.sqrt(_dot(e2, e2))
    # Corner k lies between edge k and edge k + 2 reversed.
    cos = np.maximum(np.maximum(-_dot(e0, e2) / np.maximum(l0 * l2, 1e-30), -_dot(e1, e0) / np.maximum(l1 * l0, 1e-30)),
                     -_dot(e2, e1) / np.maximum(l2 * l1, 1e-30))
    smallest = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    cross = np.cross(e0, c2 - c0)
    longest = np.maximum(np.maximum(l0, l1), l2)
    altitude = np.sqrt(_dot(cross, cross)) / np.maximum(longest, 1e-30)
    return smallest, longest / np.maximum(altitude, 1e-30) * (np.sqrt(3) / 2)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot products of two (M, 3) arrays."""
    return np.einsum("ij,ij->i", a, b)


def mean_edge_length(mesh: Mesh) -> float:
    tri = mesh.vertices[mesh.faces].astype(np.float64)
    return float(np.linalg.norm(tri[:, [1, 2, 0]] - tri, axis=2).mean())


_TOPOLOGY: dict[str, tuple[bool, bool]] = {}  # by mesh content: a step that keeps the surface asks again


def topology(mesh: Mesh) -> tuple[bool, bool]:
    """(two-manifold, watertight) on welded positions, as pymeshlab's topological measures
    define them: no edge on more than two faces and one fan of faces around every vertex;
    watertight adds no boundary edge. By hand on the mesh's edges (tested against pymeshlab):
    its measures took 4.8 s of a report on the 1.7M-face airplane."""
    key = mesh.content_hash()
    if key not in _TOPOLOGY:
        if len(_TOPOLOGY) >= 64:
            _TOPOLOGY.pop(next(iter(_TOPOLOGY)))
        edges = mesh_edges(mesh)
        in_use = np.count_nonzero(np.bincount(edges.corners.ravel(), minlength=len(edges.positions)))
        manifold = bool(edges.count.max() <= 2 and _fans(edges) == in_use)
        _TOPOLOGY[key] = manifold, manifold and not bool((edges.count == 1).any())
    return _TOPOLOGY[key]


def _fans(edges: Edges) -> int:
    """Fans of faces around all vertices together: the components of the face corners, two
    corners at one vertex joined where their faces share an edge through it (each fan stays
    at its vertex, so one fan a vertex means as many fans as vertices in use)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    def after(h: np.ndarray) -> np.ndarray:  # the corner a half-edge runs to (it starts at corner h)
        return h - h % 3 + (h % 3 + 1) % 3

    two = edges.count == 2
    h1, h2, same_way = edges.halves[two, 0], edges.halves[two, 1], edges.flipped[two]
    rows = np.r_[h1, after(h1)]
    cols = np.r_[np.where(same_way, h2, after(h2)), np.where(same_way, after(h2), h2)]
    n = edges.corners.size
    graph = coo_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(n, n)).tocsr()
    return int(connected_components(graph, directed=False)[0])
