"""Mesh quality measures for preprocessing reports: Hausdorff distance, triangle shape, topology."""

from __future__ import annotations

import numpy as np

from toolkit.mesh.core import Mesh, corner_angles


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
    """Whether two meshes have the same triangles in space (vertex splits, reordering and normals
    aside): equal face counts, equal distinct positions, equal sorted face areas."""
    if a.face_count != b.face_count:
        return False
    pa, pb = np.unique(a.vertices, axis=0), np.unique(b.vertices, axis=0)
    if pa.shape != pb.shape or not np.array_equal(pa, pb):
        return False
    return bool(np.allclose(np.sort(_areas(a)), np.sort(_areas(b)), rtol=1e-6, atol=0.0))


def _areas(mesh: Mesh) -> np.ndarray:
    tri = mesh.vertices[mesh.faces].astype(np.float64)
    return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)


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


def topology(mesh: Mesh) -> tuple[bool, bool]:
    """(two-manifold, watertight) from pymeshlab's topological measures, on welded positions."""
    from toolkit.preprocessing.bridge import to_meshset

    ms = to_meshset(mesh)
    ms.meshing_remove_duplicate_vertices()
    t = ms.get_topological_measures()
    manifold = bool(t["is_mesh_two_manifold"])
    return manifold, manifold and int(t["boundary_edges"]) == 0
