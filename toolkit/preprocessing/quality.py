"""Mesh quality measures for preprocessing reports: Hausdorff distance, triangle shape, topology."""

from __future__ import annotations

import numpy as np

from toolkit.mesh.core import Mesh, corner_angles
from toolkit.mesh.edges import weld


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


def triangle_angles(mesh: Mesh) -> np.ndarray:
    """All corner angles in degrees, shape (M, 3)."""
    return np.degrees(corner_angles(mesh.vertices, mesh.faces))


def aspect_ratios(mesh: Mesh) -> np.ndarray:
    """Longest edge over shortest altitude, normalised so an equilateral triangle is 1."""
    tri = mesh.vertices[mesh.faces].astype(np.float64)
    edges = np.linalg.norm(tri[:, [1, 2, 0]] - tri, axis=2)
    area2 = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    longest = edges.max(1)
    altitude = area2 / np.maximum(longest, 1e-30)
    return longest / np.maximum(altitude, 1e-30) * (np.sqrt(3) / 2)


def mean_edge_length(mesh: Mesh) -> float:
    tri = mesh.vertices[mesh.faces].astype(np.float64)
    return float(np.linalg.norm(tri[:, [1, 2, 0]] - tri, axis=2).mean())


_TOPOLOGY: dict[str, tuple[bool, bool]] = {}  # by mesh content: a step that keeps the surface asks again


def topology(mesh: Mesh) -> tuple[bool, bool]:
    """(two-manifold, watertight) from pymeshlab's topological measures, on welded positions."""
    import pymeshlab

    key = mesh.content_hash()
    if key not in _TOPOLOGY:
        if len(_TOPOLOGY) >= 64:
            _TOPOLOGY.pop(next(iter(_TOPOLOGY)))
        positions, corners = weld(mesh)  # welded by us: faster than meshlab's own merge
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(positions, corners.astype(np.int32)))
        t = ms.get_topological_measures()
        manifold = bool(t["is_mesh_two_manifold"])
        _TOPOLOGY[key] = manifold, manifold and int(t["boundary_edges"]) == 0
    return _TOPOLOGY[key]
