"""Geometric line truth: the lines a mesh has, from its own geometry, not from the renderer's
interpolated normals.

Occluding contours, boundaries and creases from face (geometric) normals and face adjacency,
crease = dihedral angle above `crease_angle`. Two independent computations:

- `image_lines`: per pixel, on the face-id and depth buffers of the front-most surface;
- `feature_edges` + `Renderer.visible_edges`: the mesh's feature edges in object space,
  rasterised as 1-px lines with a depth test.

They must agree (tests/test_linetruth.py), which is how we know neither is wrong. Neither uses
vertex normals, so a mesh whose vertices are shared across sharp edges keeps its creases.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from toolkit.cache import cached_array, source_hash
from toolkit.camera import Camera
from toolkit.evaluation.metrics import bounding_slices
from toolkit.mesh.core import Mesh, face_normals, rows, vector_lengths
from toolkit.mesh.edges import mesh_edges

DEPTH_JUMP = 0.02  # relative depth step beyond the surface's own slope: an occlusion


@dataclass(frozen=True)
class LineTruth:
    """True line pixels (H, W) bool, 1 px wide, top row first.

    contour: occluding contours and boundaries (silhouettes, folds, open edges);
    crease: visible edges whose dihedral angle exceeds the crease angle."""

    contour: np.ndarray
    crease: np.ndarray

    @property
    def lines(self) -> np.ndarray:
        return self.contour | self.crease


@dataclass(frozen=True)
class EdgeTable:
    """Undirected edges of a mesh over welded positions (UV seams are not edges).

    ends (E, 2) welded position ids; faces (E, 2) the two faces of a manifold edge (-1 for the
    second face of a boundary edge); count (E,) faces per edge (> 2: non-manifold);
    flipped (E,) the two faces are oriented inconsistently across the edge; component (M,)
    each face's connected part; intersections (I, 2, 3) segments where parts cross; adjacent
    sorted keys min(f, g) * M + max(f, g) of the face pairs that share a manifold edge;
    normals (M, 3) unit face normals and centroids (M, 3), float64 (kept: every view asks)."""

    positions: np.ndarray
    ends: np.ndarray
    faces: np.ndarray
    count: np.ndarray
    flipped: np.ndarray
    component: np.ndarray
    intersections: np.ndarray
    adjacent: np.ndarray
    normals: np.ndarray
    centroids: np.ndarray

    @cached_property  # per mesh, not per view: 2.5M edges on the 855k airplane
    def manifold_pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The two faces of each manifold edge and whether they are oriented inconsistently."""
        manifold = self.count == 2
        return self.faces[manifold, 0], self.faces[manifold, 1], self.flipped[manifold]


_EDGE_TABLES: dict[str, EdgeTable] = {}  # by mesh content: the runner scores one truth mesh many times


def edge_table(mesh: Mesh) -> EdgeTable:
    """Every edge once, with its faces; vectorised (no per-edge Python loop)."""
    key = mesh.content_hash()
    if key not in _EDGE_TABLES:
        if len(_EDGE_TABLES) >= 8:
            _EDGE_TABLES.pop(next(iter(_EDGE_TABLES)))
        _EDGE_TABLES[key] = _build_edge_table(mesh, key)
    return _EDGE_TABLES[key]


def _build_edge_table(mesh: Mesh, content: str) -> EdgeTable:
    """The edge table of `mesh`, whose content hash is `content`."""
    edges = mesh_edges(mesh)  # the topology (mesh/edges.py); the line rules below are the truth's own
    component = _components(edges.corners, len(edges.positions))
    segments = _crossings(edges.positions, edges.corners, component, content)
    pairs = edges.faces[edges.count == 2]
    adjacent = np.sort(pairs.min(1).astype(np.int64) * len(mesh.faces) + pairs.max(1))
    return EdgeTable(edges.positions, edges.ends, edges.faces, edges.count, edges.flipped, component, segments,
                     adjacent, face_normals(mesh.vertices, mesh.faces),
                     mesh.vertices[mesh.faces].astype(np.float64).mean(axis=1))


def _crossings(positions: np.ndarray, corners: np.ndarray, component: np.ndarray, content: str) -> np.ndarray:
    """`intersection_segments` of the welded triangles, kept in the cache by the mesh's content
    hash and the code that welds and cuts them, when the mesh has parts to cross: bamboo's 448
    parts took 5.3 s of every process's first metric call (47,957 segments; read back in 0.09 s,
    the same arrays)."""
    if component.max(initial=0) == 0:  # one part crosses nothing
        return intersection_segments(positions[corners], component)
    key = f"{content}-{source_hash('evaluation/linetruth', 'mesh/edges')}"
    return cached_array("intersections", key, lambda: intersection_segments(positions[corners], component))


def _components(faces: np.ndarray, n_positions: int) -> np.ndarray:
    """Connected part of each face (faces sharing a position are connected), via scipy.sparse."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = len(faces)
    rows = np.repeat(np.arange(m), 3)
    graph = coo_matrix((np.ones(3 * m), (rows, faces.reshape(-1) + m)), shape=(m + n_positions,) * 2)
    _, labels = connected_components(graph, directed=False)
    return labels[:m]


def intersection_segments(triangles: np.ndarray, component: np.ndarray) -> np.ndarray:
    """Segments (I, 2, 3) where triangles (M, 3, 3) of different parts cross (wing through
    fuselage): visible lines no edge of either part carries. Coplanar pairs are skipped.

    Written by hand (Moller 1997's interval test, vectorised over candidate pairs from a scipy
    KD-tree): none of the pinned libraries returns triangle-triangle intersection segments."""
    if component.max(initial=0) == 0:
        return np.zeros((0, 2, 3), np.float32)
    centroids = triangles.mean(axis=1)
    radius = np.linalg.norm(triangles - centroids[:, None], axis=2).max(axis=1)
    pairs = _candidate_pairs(triangles, centroids, radius, component)
    if not len(pairs):
        return np.zeros((0, 2, 3), np.float32)
    a, b = triangles[pairs[:, 0]], triangles[pairs[:, 1]]
    seg_a, ok_a = _plane_cut(a, b)
    seg_b, ok_b = _plane_cut(b, a)
    direction = np.cross(_normal(a), _normal(b))
    t_a = np.einsum("pkj,pj->pk", seg_a, direction)
    t_b = np.einsum("pkj,pj->pk", seg_b, direction)
    lo = np.maximum(t_a.min(1), t_b.min(1))
    hi = np.minimum(t_a.max(1), t_b.max(1))
    ok = ok_a & ok_b & (hi > lo) & (np.linalg.norm(direction, axis=1) > 1e-12)
    # The overlap of the two cuts, as points on seg_a (both lie on the planes' common line); only
    # for crossing pairs: the others' cut points are not finite (a numpy warning on a scene).
    seg_a, t_a, lo, hi = seg_a[ok], t_a[ok], lo[ok], hi[ok]
    span = np.where(np.abs(t_a[:, 1] - t_a[:, 0]) > 1e-30, t_a[:, 1] - t_a[:, 0], 1.0)
    ends = [seg_a[:, 0] + ((t - t_a[:, 0]) / span)[:, None] * (seg_a[:, 1] - seg_a[:, 0]) for t in (lo, hi)]
    return np.stack(ends, axis=1).astype(np.float32)


def _candidate_pairs(triangles: np.ndarray, centroids: np.ndarray, radius: np.ndarray,
                     component: np.ndarray) -> np.ndarray:
    """Face pairs (K, 2) of different parts whose bounding spheres overlap: for each pair of parts
    with overlapping boxes, only the faces inside the other's box, matched with a KD-tree."""
    from scipy.spatial import cKDTree

    parts = [np.flatnonzero(component == c) for c in range(component.max() + 1)]
    lo = np.array([triangles[p].reshape(-1, 3).min(0) for p in parts])
    hi = np.array([triangles[p].reshape(-1, 3).max(0) for p in parts])
    overlap = np.all((lo[:, None] <= hi[None]) & (lo[None] <= hi[:, None]), axis=2)
    found = []
    for i, j in zip(*np.nonzero(np.triu(overlap, 1))):
        a = parts[i][np.all((triangles[parts[i]] >= lo[j]).any(1) & (triangles[parts[i]] <= hi[j]).any(1), axis=1)]
        b = parts[j][np.all((triangles[parts[j]] >= lo[i]).any(1) & (triangles[parts[j]] <= hi[i]).any(1), axis=1)]
        if not len(a) or not len(b):
            continue
        reach = float(radius[a].max() + radius[b].max())
        near = cKDTree(centroids[a]).query_ball_tree(cKDTree(centroids[b]), reach)
        rows = np.repeat(a, [len(n) for n in near])
        cols = b[np.concatenate([np.asarray(n, int) for n in near])] if len(rows) else rows
        found.append(np.stack([rows, cols], 1))
    pairs = np.concatenate(found) if found else np.zeros((0, 2), int)
    dist = np.linalg.norm(centroids[pairs[:, 0]] - centroids[pairs[:, 1]], axis=1)
    return pairs[dist <= radius[pairs[:, 0]] + radius[pairs[:, 1]]]


def _normal(tri: np.ndarray) -> np.ndarray:
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)


def _plane_cut(tri: np.ndarray, other: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where each triangle crosses the plane of `other`: a segment (P, 2, 3), and whether it does."""
    n = _normal(other)
    s = np.einsum("pkj,pj->pk", tri - other[:, :1], n)
    scale = np.abs(tri).max(axis=(1, 2)) + 1e-30
    s = np.where(np.abs(s) < 1e-9 * scale[:, None], 1e-9 * scale[:, None], s)  # touching counts as above
    with np.errstate(divide="ignore", invalid="ignore"):  # non-crossing edges are discarded below
        points = np.stack([tri[:, k] + (s[:, k] / (s[:, k] - s[:, (k + 1) % 3]))[:, None] * (tri[:, (k + 1) % 3] - tri[:, k])
                           for k in range(3)], axis=1)
    crosses = np.stack([s[:, k] * s[:, (k + 1) % 3] < 0 for k in range(3)], axis=1)
    ok = crosses.sum(1) == 2
    order = np.argsort(~crosses, axis=1, kind="stable")[:, :2]  # the two crossed edges first
    return np.take_along_axis(points, order[:, :, None], axis=1), ok


def feature_edges(mesh: Mesh, eye: np.ndarray, *, crease_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Object-space line segments (S, 2, 3) seen from `eye` (model space), and whether each is a
    crease (else a contour or boundary).

    Boundary: one face. Non-manifold: more than two faces (drawn as a boundary). Crease: the
    dihedral angle between the two face normals exceeds `crease_angle` degrees. Contour: one
    face turned towards the eye and the other away (Hertzmann and Zorin 2000). Intersections
    of separate parts count as creases."""
    table = edge_table(mesh)
    normals, centroids = table.normals, table.centroids
    facing = np.einsum("ij,ij->i", normals, np.asarray(eye, float) - centroids) > 0
    manifold = table.count == 2
    f0, f1 = table.faces[:, 0], np.maximum(table.faces[:, 1], 0)
    sign = np.where(table.flipped, -1.0, 1.0)
    cos = np.einsum("ij,ij->i", rows(normals, f0), rows(normals, f1)) * sign
    crease = manifold & (cos < np.cos(np.radians(crease_angle)))
    contour = manifold & ((facing[f0] != facing[f1]) ^ table.flipped)
    border = ~manifold
    keep = crease | contour | border
    segments = np.concatenate([rows(table.positions, table.ends[keep]).astype(np.float32), table.intersections])
    is_crease = np.concatenate([(crease & ~contour)[keep], np.ones(len(table.intersections), bool)])
    return segments, is_crease


def image_lines(face_id: np.ndarray, depth: np.ndarray, mesh: Mesh, camera: Camera, *, crease_angle: float,
                pixel_angle: float, depth_jump: float = DEPTH_JUMP) -> LineTruth:
    """Line pixels from the face-id and linear-depth buffers of `mesh` seen by `camera`.

    For each pixel p on the object and each 4-neighbour q inside the frame (the frame border
    is no contour): contour when q is off the object, or farther than the surface's slope
    explains (d_q > d_p (1 + depth_jump) + 2 d_p a tan(theta), a the pixel angle, theta the
    angle of p's face to the view ray), or when q is on a continuous surface whose face turns
    the other way. Crease when the surface is continuous and the two faces' normals are more
    than `crease_angle` apart, or belong to different connected parts (where parts meet or
    cross); marked on one side only, so lines are 1 px wide."""
    table = edge_table(mesh)
    normals = table.normals
    view = camera.view()
    # Columns of the view-space normals: three 1-D gathers per pixel pair cost a third of (N, 3) rows'.
    nx, ny, nz = (np.ascontiguousarray(c) for c in (normals @ view[:3, :3].T).T)
    to_eye = camera.eye()[None, :] - table.centroids
    towards = np.einsum("ij,ij->i", normals, to_eye)
    facing = towards > 0
    folds = _fold_faces(table, facing)
    cos_view = np.abs(towards) / np.maximum(vector_lengths(to_eye), 1e-30)
    # Per face, then gathered per pixel: a face spans many pixels (the same values, 8 ms less).
    nz_face = np.clip(cos_view, 0.1, 1.0)
    slope_face = (2.0 * pixel_angle * np.sqrt(1.0 - nz_face * nz_face) / nz_face).astype(np.float32)

    full = face_id.shape
    box = bounding_slices(face_id >= 0, 1)  # lines lie on the object; its neighbours are in the box
    face_id, depth = face_id[box], depth[box]
    on = face_id >= 0
    # float32 like the depth buffer the values come from; int32 ids: half the bytes per pass.
    f = np.where(on, face_id, 0).astype(np.int32)
    d = np.where(on, depth, 0).astype(np.float32)  # off-object pixels are excluded by `on`
    near_within = d * np.float32(depth_jump) + d * slope_face[f]  # per p, for all four q
    far_beyond = near_within + d
    cos_limit = np.cos(np.radians(crease_angle))
    contour = np.zeros(on.shape, bool)
    crease = np.zeros(on.shape, bool)
    for axis in (0, 1):
        # p and its neighbour q as two views of the box; a q beyond the frame (the frame border
        # is no contour) is simply never paired. The depth step and the face change of a pair
        # are the same seen from either side: computed once for both shifts.
        lo, hi = _pair_slices(on.ndim, axis, 1)
        step = np.abs(d[hi] - d[lo])
        change = on[lo] & on[hi] & (f[lo] != f[hi])
        for p_at, q_at in ((lo, hi), (hi, lo)):
            p_on, p_f = on[p_at], f[p_at]
            q_on, q_f = on[q_at], f[q_at]
            far = q_on & (d[q_at] > far_beyond[p_at])
            contour[p_at] |= p_on & (~q_on | far)
            # Face changes on a continuous surface are few (a face spans many pixels): the face
            # rules below run on those pixels alone.
            continuous = step <= near_within[p_at]
            continuous &= change
            continuous &= ~far
            at = np.flatnonzero(continuous)
            fp, fq = p_f.ravel()[at].astype(np.intp), q_f.ravel()[at].astype(np.intp)
            # A fold: the surface turns away between p and q. Either q's face is seen from behind,
            # or the back-facing faces between them cover no pixel (q's face is no neighbour of
            # p's, and p's face borders a back-facing one).
            front = facing[fp]
            turned = front & ~facing[fq]
            maybe = front & ~turned & folds[fp]
            turned[maybe] = ~_adjacent(table.adjacent, fp[maybe], fq[maybe], len(facing))
            _mark(contour[p_at], at[turned])
            if p_at is lo:  # creases on one side only
                bent = nx[fp] * nx[fq] + ny[fp] * ny[fq] + nz[fp] * nz[fq] < cos_limit
                _mark(crease[p_at], at[bent | (table.component[fp] != table.component[fq])])
    # Where the box was cut by the growing margin rather than the frame, its edge pixels are
    # off the object: the frame-border rule (`inside`) only ever applies at the real frame.
    out_contour, out_crease = np.zeros(full, bool), np.zeros(full, bool)
    out_contour[box], out_crease[box] = contour, crease & ~contour
    return LineTruth(out_contour, out_crease)


def agreement(renderer, mesh: Mesh, camera: Camera, *, crease_angle: float = 60.0,
              tolerance: float = 2.0) -> dict[str, float]:
    """How well the two truths agree on `mesh` seen by `camera`: precision, recall and F1 of the
    object-space lines against the image-space ones (`tolerance` px), and their pixel counts."""
    from toolkit.evaluation.metrics import edge_accuracy

    gpu = renderer.upload(mesh)
    try:
        gb = renderer.gbuffer(gpu, camera)
        image = image_lines(gb.face_id, gb.depth, mesh, camera, crease_angle=crease_angle,
                            pixel_angle=camera.pixel_angle(renderer.height))
        segments, _ = feature_edges(mesh, camera.eye(), crease_angle=crease_angle)
        drawn = renderer.visible_edges(gpu, camera, segments)
    finally:
        gpu.release()
    return {**edge_accuracy(drawn, image.lines, tolerance=tolerance), "image_px": float(image.lines.sum()),
            "object_px": float(drawn.sum()), "crease_px": float(image.crease.sum())}


def _fold_faces(table: EdgeTable, facing: np.ndarray) -> np.ndarray:
    """(M,) bool: faces with a contour edge (a neighbour turned the other way)."""
    f0, f1, flipped = table.manifold_pairs
    turn = (facing[f0] != facing[f1]) ^ flipped
    out = np.zeros(len(facing), bool)
    out[f0[turn]] = out[f1[turn]] = True
    return out


def _adjacent(keys: np.ndarray, f: np.ndarray, g: np.ndarray, m: int) -> np.ndarray:
    query = np.minimum(f, g).astype(np.int64) * m + np.maximum(f, g)
    at = np.minimum(np.searchsorted(keys, query), max(len(keys) - 1, 0))
    return keys[at] == query if len(keys) else np.zeros(query.shape, bool)


def _pair_slices(ndim: int, axis: int, shift: int) -> tuple[tuple[slice, ...], tuple[slice, ...]]:
    """Index tuples (p, q) such that a[q] is a[p] moved `shift` pixels along `axis` (both in frame)."""
    p, q = [slice(None)] * ndim, [slice(None)] * ndim
    p[axis], q[axis] = (slice(None, -shift), slice(shift, None)) if shift > 0 else (slice(-shift, None), slice(None, shift))
    return tuple(p), tuple(q)


def _mark(view: np.ndarray, flat: np.ndarray) -> None:
    """Set the pixels of `view` (a 2-D slice of a larger array) at C-order flat indices `flat`."""
    row, col = np.divmod(flat, view.shape[1])
    view[row, col] = True
