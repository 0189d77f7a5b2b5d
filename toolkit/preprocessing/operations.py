"""Preprocessing: repair, remesh, smooth, subdivide, decimate and re-normal a mesh, step by step.

Each operation is one library call (pymeshlab, fast-simplification) wrapped to keep UVs where the
library can and to refuse where it cannot. `run_steps` reports, per step, time, counts,
Hausdorff distance to the recipe's input, triangle quality and topology flags.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from toolkit.errors import ToolkitError
from toolkit.mesh.core import Mesh, angle_weighted_normals, corner_angles, face_normals, make_mesh
from toolkit.preprocessing.bridge import from_meshset, to_meshset


@dataclass(frozen=True)
class Step:
    """One operation with its parameters, e.g. Step("decimate", {"faces": 5000})."""

    op: str
    params: dict[str, Any] = field(default_factory=dict)

    def key(self) -> str:
        return json.dumps([self.op, self.params], sort_keys=True)


@dataclass
class StepReport:
    """What one step did and what it cost."""

    op: str
    params: dict[str, Any]
    seconds: float
    vertices_before: int
    faces_before: int
    vertices_after: int
    faces_after: int
    hausdorff_mean_pct: float
    hausdorff_max_pct: float
    min_angle_deg: float
    p5_angle_deg: float
    mean_aspect: float
    manifold: bool
    watertight: bool
    note: str = ""


def _refuse_uvs(mesh: Mesh, op: str, params: dict) -> None:
    if mesh.uvs is not None and not params.get("drop_uvs", False):
        raise ToolkitError(f"step {op}", "cannot keep texture coordinates; pass drop_uvs=true to drop them")


# ---- operations -------------------------------------------------------------------------

REPAIR_MAX_HAUSDORFF_PCT = 0.5  # repair may move surface this far (% of the diagonal), no more


def op_repair(mesh: Mesh, params: dict) -> Mesh:
    """Merge duplicate vertices, drop null/duplicate faces and unreferenced vertices, split
    non-manifold edges and vertices (never delete faces: a low-poly model's roof and its inner
    ceiling share edges, and removing faces there removes visible surface), orient faces
    coherently. Refuses when the result lies farther than `max_hausdorff_pct` from the input."""
    from toolkit.preprocessing.quality import hausdorff_pct, same_surface

    ms = to_meshset(mesh)
    ms.meshing_remove_duplicate_vertices()
    ms.meshing_remove_duplicate_faces()
    ms.meshing_remove_null_faces()
    ms.meshing_repair_non_manifold_edges(method="Split Vertices")
    ms.meshing_repair_non_manifold_vertices()
    ms.meshing_remove_unreferenced_vertices()
    ms.meshing_re_orient_faces_coherently()
    out = from_meshset(ms, mesh, keep_uvs=True)
    if signed_volume(out) * signed_volume(mesh) < 0:  # coherent, but the whole orientation flipped
        out = make_mesh(out.name, out.vertices, out.faces[:, ::-1], uvs=out.uvs, texture=out.texture,
                        source=out.source)
    bound = float(params.get("max_hausdorff_pct", REPAIR_MAX_HAUSDORFF_PCT))
    worst = 0.0 if same_surface(mesh, out) else hausdorff_pct(mesh, out)[1]
    if worst > bound:
        raise ToolkitError(f"{mesh.name}: step repair", f"would move the surface by {worst:.2f}% of the diagonal "
                           f"(bound {bound:g}%, raise it with repair:max_hausdorff_pct=...); nothing written")
    return out


def signed_volume(mesh: Mesh) -> float:
    """Sum of signed tetrahedron volumes: positive for an outward-oriented closed mesh."""
    tri = mesh.vertices[mesh.faces].astype(np.float64)
    return float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6)


def op_remesh(mesh: Mesh, params: dict) -> Mesh:
    """Isotropic explicit remeshing to `edge` (unit-box units) or `edge_px` (pixels on screen at
    the default view, or at `height`/`distance`/`fov`)."""
    import pymeshlab

    from toolkit.camera import px_per_unit

    _refuse_uvs(mesh, "remesh", params)
    if "edge_px" in params:
        view = {k: params[k] for k in ("height", "distance", "fov") if k in params}
        edge = float(params["edge_px"]) / px_per_unit(**view)
    elif "edge" in params:
        edge = float(params["edge"])
    else:
        raise ToolkitError("step remesh", "needs edge=UNITS or edge_px=PIXELS")
    if not 1e-4 <= edge <= 0.5:
        raise ToolkitError("step remesh", f"edge={edge} outside 0.0001..0.5 (unit-box units)")
    method = params.get("method", "pymeshlab")
    if method == "meshlib":
        return _remesh_meshlib(mesh, edge)
    if method != "pymeshlab":
        raise ToolkitError("step remesh", f"method={method!r}: expected pymeshlab or meshlib")
    ms = to_meshset(mesh)
    ms.meshing_isotropic_explicit_remeshing(targetlen=pymeshlab.PureValue(edge),
                                            iterations=int(params.get("iterations", 10)),
                                            featuredeg=float(params.get("featuredeg", 30.0)))
    return from_meshset(ms, mesh, keep_uvs=False)


def _remesh_meshlib(mesh: Mesh, edge: float) -> Mesh:
    """MeshLib's remeshing (split, collapse, flip, relax, projected onto the input): the one
    library that remeshed a 1M-face sphere within 30 s here (8 s; pymeshlab > 150 s;
    results/performance/remeshing.md). Coarser meshes keep more slivers than pymeshlab's."""
    from meshlib import mrmeshnumpy, mrmeshpy

    m = mrmeshnumpy.meshFromFacesVerts(mesh.faces.astype(np.int32), mesh.vertices.astype(np.float32))
    settings = mrmeshpy.RemeshSettings()
    settings.targetEdgeLen = float(edge)
    settings.projectOnOriginalMesh = True
    settings.packMesh = True
    settings.finalRelaxIters = 2
    mrmeshpy.remesh(m, settings)
    return make_mesh(mesh.name, mrmeshnumpy.getNumpyVerts(m), mrmeshnumpy.getNumpyFaces(m.topology), source=mesh.source)


def op_smooth(mesh: Mesh, params: dict) -> Mesh:
    """Positional smoothing: method=taubin (lambda, mu, steps) or hc (steps); UVs are kept."""
    method = params.get("method", "taubin")
    ms = to_meshset(mesh)
    steps = int(params.get("steps", 10))
    if method == "taubin":
        ms.apply_coord_taubin_smoothing(lambda_=float(params.get("lambda", 0.5)),
                                        mu=float(params.get("mu", -0.53)), stepsmoothnum=steps)
    elif method == "hc":
        for _ in range(steps):
            ms.apply_coord_hc_laplacian_smoothing()
    else:
        raise ToolkitError("step smooth", f"method={method!r} not one of taubin, hc")
    return from_meshset(ms, mesh, keep_uvs=True)


def op_smooth_normals(mesh: Mesh, params: dict) -> Mesh:
    """Normal-only smoothing: normals of a Taubin-smoothed copy on the unchanged positions."""
    smoothed = op_smooth(mesh, {"method": "taubin", "steps": params.get("steps", 10)})
    if smoothed.vertex_count != mesh.vertex_count:
        raise ToolkitError("step smooth_normals", "smoothing changed the vertex count")
    return Mesh(mesh.name, mesh.vertices, mesh.faces, smoothed.normals, mesh.uvs, mesh.texture, mesh.source)


def op_subdivide(mesh: Mesh, params: dict) -> Mesh:
    """Subdivision: scheme=loop|midpoint|butterfly, `iterations` times (UVs cannot be kept)."""
    _refuse_uvs(mesh, "subdivide", params)
    scheme = params.get("scheme", "loop")
    filters = {"loop": "meshing_surface_subdivision_loop", "midpoint": "meshing_surface_subdivision_midpoint",
               "butterfly": "meshing_surface_subdivision_butterfly"}
    if scheme not in filters:
        raise ToolkitError("step subdivide", f"scheme={scheme!r} not one of {', '.join(filters)}")
    import pymeshlab

    ms = to_meshset(mesh)
    getattr(ms, filters[scheme])(iterations=int(params.get("iterations", 1)),
                                 threshold=pymeshlab.PercentageValue(0.0))
    return from_meshset(ms, mesh, keep_uvs=False)


def _target_faces(mesh: Mesh, params: dict) -> int:
    if "faces" in params:
        target = int(params["faces"])
    elif "ratio" in params:
        target = int(round(mesh.face_count * float(params["ratio"])))
    else:
        raise ToolkitError("step decimate", "needs faces=N or ratio=R")
    if target < 20:
        raise ToolkitError("step decimate", f"target of {target} faces cannot keep a shape (minimum 20)")
    if target >= mesh.face_count:
        raise ToolkitError("step decimate", f"target {target} faces is not below the mesh's {mesh.face_count}")
    return target


def op_decimate(mesh: Mesh, params: dict) -> Mesh:
    """Quadric decimation to `faces` or `ratio`. method=quality (default): pymeshlab's edge
    collapse keeping topology, boundaries and planar regions (texture-aware when the mesh has
    UVs); method=fast: fast-simplification, about 3x quicker but free to collapse thin parts
    (it moved the 855k airplane by 26.5% of its diagonal at 68k faces, quality by 0.2%)."""
    target = _target_faces(mesh, params)
    method = params.get("method", "quality")
    if method not in ("quality", "fast"):
        raise ToolkitError("step decimate", f"method={method!r} not one of quality, fast")
    if mesh.uvs is not None:
        ms = to_meshset(mesh, wedge_uvs=True)
        ms.meshing_decimation_quadric_edge_collapse_with_texture(targetfacenum=target, preserveboundary=True)
        return from_meshset(ms, mesh, keep_uvs=True)
    if method == "quality":
        ms = to_meshset(mesh)
        ms.meshing_remove_duplicate_vertices()  # split copies would read as boundaries
        ms.meshing_decimation_quadric_edge_collapse(targetfacenum=target, preservetopology=True,
                                                    preserveboundary=True, planarquadric=True)
        return from_meshset(ms, mesh, keep_uvs=False)
    import fast_simplification

    v, f = fast_simplification.simplify(mesh.vertices, mesh.faces, target_count=target)
    used = np.unique(f)
    remap = np.zeros(len(v), np.int64)
    remap[used] = np.arange(len(used))
    return make_mesh(mesh.name, v[used], remap[f], source=mesh.source)


def crease_normals(vertices: np.ndarray, faces: np.ndarray, crease_deg: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split vertices where the dihedral angle exceeds `crease_deg` (Blender's auto-smooth).

    Written by hand: none of pymeshlab, open3d or trimesh splits normals by a crease angle.
    Each corner averages the angle-weighted normals of the faces around its vertex that lie
    within the crease angle of its own face. Returns (vertices, faces, normals), welded again.
    """
    fn, angles = face_normals(vertices, faces), corner_angles(vertices, faces)
    corner_v = faces.reshape(-1)
    corner_f = np.repeat(np.arange(len(faces)), 3)
    order = np.argsort(corner_v, kind="stable")          # corners grouped by vertex
    sv, sf, sa = corner_v[order], corner_f[order], angles.reshape(-1)[order]
    starts = np.searchsorted(sv, sv)                      # each sorted corner's group start
    sizes = np.searchsorted(sv, sv, side="right") - starts
    # Every (corner, corner of the same vertex) pair, vectorised: sum of degree^2 pairs.
    owner = np.repeat(np.arange(len(sv)), sizes)
    within = np.arange(len(owner)) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    other = np.repeat(starts, sizes) + within
    near = np.einsum("ij,ij->i", fn[sf[owner]], fn[sf[other]]) >= math.cos(math.radians(crease_deg))
    weighted = fn[sf[other]] * (sa[other] * near)[:, None]
    summed = np.stack([np.bincount(owner, weighted[:, k], minlength=len(sv)) for k in range(3)], axis=1)
    normals = np.zeros((len(corner_v), 3))
    normals[order] = summed / np.maximum(np.linalg.norm(summed, axis=1, keepdims=True), 1e-30)
    key = np.hstack([corner_v[:, None].astype(np.float64), np.round(normals, 5)])
    unique, inverse = np.unique(key, axis=0, return_inverse=True)
    return (vertices[unique[:, 0].astype(np.int64)], inverse.reshape(-1, 3).astype(np.int32),
            unique[:, 1:].astype(np.float32))


def op_normals(mesh: Mesh, params: dict) -> Mesh:
    """Angle-weighted normals; with `crease` (degrees) split at sharper edges (UVs kept when unsplit)."""
    if "crease" not in params:
        return Mesh(mesh.name, mesh.vertices, mesh.faces, angle_weighted_normals(mesh.vertices, mesh.faces),
                    mesh.uvs, mesh.texture, mesh.source)
    _refuse_uvs(mesh, "normals", params)
    v, f, n = crease_normals(mesh.vertices, mesh.faces, float(params["crease"]))
    return make_mesh(mesh.name, v, f, normals=n, source=mesh.source)


def crease_vertices(mesh: Mesh, crease_deg: float, *, flat_deg: float = 10.0) -> np.ndarray:
    """(N,) bool: vertices on a true crease.

    An edge is a crease when its dihedral angle exceeds `crease_deg` and one of its faces is
    flat-sided: that face's other edges are flat (< `flat_deg`) or creases too, as on a box,
    a wing or a cylinder's cap. A sharp edge among bent ones (a coarse cow's leg) is
    curvature, not a crease. Over welded positions, so UV seams are not edges."""
    fn = face_normals(mesh.vertices, mesh.faces)
    pos = mesh.welded[1]
    welded = pos[mesh.faces]
    edges = np.sort(welded[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)  # face f's edges: rows 3f..3f+2
    _, edge_id = np.unique(edges, axis=0, return_inverse=True)
    edge_id = edge_id.reshape(-1)
    order = np.argsort(edge_id, kind="stable")
    counts = np.bincount(edge_id)
    first = order[np.concatenate([[0], np.cumsum(counts)[:-1]])]
    second = np.where(counts == 2, order[np.minimum(np.concatenate([[0], np.cumsum(counts)[:-1]]) + 1,
                                                     len(order) - 1)], first)
    cos = np.einsum("ij,ij->i", fn[first // 3], fn[second // 3])
    bend = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    bend[counts != 2] = 180.0  # boundary and non-manifold edges are features
    sharp = bend > crease_deg
    per_face = edge_id.reshape(-1, 3)
    calm = (bend < flat_deg) | sharp
    flat_sided = calm[per_face].sum(axis=1) == 3  # every edge of the face flat or sharp
    crease = sharp & (flat_sided[first // 3] | flat_sided[second // 3])
    on = np.zeros(pos.max() + 1, bool)
    on[edges[np.isin(edge_id, np.flatnonzero(crease))].reshape(-1)] = True
    return on[pos]


def _crease_aware_subdivision(mesh: Mesh, crease_deg: float) -> Mesh:
    """One 1-to-4 split: new vertices take butterfly positions (on the smooth surface) unless
    their edge touches a crease, where they take the midpoint (flat faces and creases stay
    exactly as they were). pymeshlab's two schemes give the same topology, so the choice is
    per vertex."""
    mid = op_subdivide(mesh, {"scheme": "midpoint", "iterations": 1, "drop_uvs": True})
    smooth = op_subdivide(mesh, {"scheme": "butterfly", "iterations": 1, "drop_uvs": True})
    if not np.array_equal(mid.faces, smooth.faces):
        raise ToolkitError(f"{mesh.name}: step lowpoly_shading", "subdivision schemes disagree on topology")
    sharp = crease_vertices(mesh, crease_deg)
    edges = np.unique(np.sort(mesh.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    midpoints = mesh.vertices[edges].mean(axis=1)
    n = mesh.vertex_count
    both = np.round(np.vstack([midpoints, mid.vertices[n:]]).astype(np.float64), 6)
    _, ids = np.unique(both, axis=0, return_inverse=True)
    ids = ids.reshape(-1)
    edge_of_id = np.full(ids.max() + 1, -1)
    edge_of_id[ids[:len(edges)]] = np.arange(len(edges))
    source = edge_of_id[ids[len(edges):]]
    keep_mid = np.ones(len(source), bool)
    found = source >= 0
    keep_mid[found] = sharp[edges[source[found]]].any(axis=1)
    vertices = mid.vertices.copy()
    vertices[n:][~keep_mid] = smooth.vertices[n:][~keep_mid]
    return make_mesh(mesh.name, vertices, mid.faces, source=mesh.source)


def lowpoly_iterations(edge_px: float, params: dict) -> int:
    """Subdivisions lowpoly_shading makes for a mean edge of `edge_px` pixels: until the edge is
    under params' edge_px (8), at most params' iterations (2)."""
    wanted = math.ceil(math.log2(max(edge_px / float(params.get("edge_px", 8.0)), 1.0)))
    return min(int(params.get("iterations", 2)), wanted)


def op_lowpoly_shading(mesh: Mesh, params: dict) -> tuple[Mesh, str]:
    """Give a low-poly mesh a normal field the shaders can use, keeping its shape, per edge.

    Real low-poly models mix flat parts with true creases (wings, a box house) and coarse
    curved parts (a fuselage, a torus, a sphere). Edges sharper than `crease` degrees are
    creases where a face beside them is flat-sided (`crease_vertices`): they stay sharp
    (crease-split normals) and the faces around them stay flat. The
    rest is subdivided towards the smooth surface (butterfly: interpolating, so it does not
    shrink), as many times (at most `iterations`) as it takes to bring the mean edge under
    `edge_px` pixels at the default 1024x768 view; a mesh that is all creases or already fine
    enough keeps its positions.
    """
    from toolkit.camera import px_per_unit
    from toolkit.preprocessing.quality import mean_edge_length

    crease = float(params.get("crease", 60.0))
    sharp = crease_vertices(mesh, crease)
    edge_px = mean_edge_length(mesh) * px_per_unit()
    k = lowpoly_iterations(edge_px, params) if not sharp.all() else 0
    current = mesh
    for _ in range(k):
        current = _crease_aware_subdivision(current, crease)
    out = op_normals(current, {"crease": crease, "drop_uvs": True})
    action = f"crease-aware subdivision x{k}" + (" (UVs dropped)" if mesh.uvs is not None else "") if k         else "positions kept"
    return out, (f"{sharp.mean():.0%} of vertices on creases > {crease:g} deg, mean edge {edge_px:.1f} px: "
                 f"{action}, crease-split normals")


def op_resample(mesh: Mesh, params: dict) -> tuple[Mesh, str]:
    """Reach `faces` triangles: butterfly-subdivide (interpolating, shape kept) until there are
    enough, then decimate to the count (the speed-vs-accuracy sweep's knob; UVs are dropped
    when subdivision is needed)."""
    target = int(params["faces"])
    current, k = mesh, 0
    while current.face_count < target:
        current = op_subdivide(current, {"scheme": "butterfly", "iterations": 1, "drop_uvs": True})
        k += 1
    if current.face_count > target * 1.02:
        current = op_decimate(current, {"faces": target})
    return current, f"butterfly x{k}, then quadric decimation to {target} faces"


# Operations return a Mesh, or (Mesh, note) when they choose between strategies.
OPS: dict[str, Callable[[Mesh, dict], Mesh | tuple[Mesh, str]]] = {
    "repair": op_repair, "remesh": op_remesh, "smooth": op_smooth, "smooth_normals": op_smooth_normals,
    "subdivide": op_subdivide, "decimate": op_decimate, "normals": op_normals,
    "lowpoly_shading": op_lowpoly_shading, "resample": op_resample,
}
# What each numeric parameter may be, checked with the names before any work (a budget of
# edge_px=0 divided by zero, smooth:steps=-1 ran as a silent no-op): (what, test).
POSITIVE = ("a number > 0", lambda v: v > 0)
WHOLE = ("a whole number >= 0", lambda v: v == int(v) and v >= 0)
SIZE = ("a whole number > 0", lambda v: v == int(v) and v > 0)
RATIO = ("a ratio in (0, 1)", lambda v: 0 < v < 1)
ANGLE = ("degrees in 0..180", lambda v: 0 <= v <= 180)
FOV = ("degrees in (0, 180)", lambda v: 0 < v < 180)
ANY = ("a finite number", lambda v: True)
VALUES: dict[str, dict[str, tuple[str, Callable[[float], bool]]]] = {
    "repair": {"max_hausdorff_pct": POSITIVE},
    "remesh": {"edge": POSITIVE, "edge_px": POSITIVE, "height": SIZE, "distance": POSITIVE, "fov": FOV,
               "iterations": WHOLE, "featuredeg": ANGLE},
    "smooth": {"lambda": ANY, "mu": ANY, "steps": WHOLE}, "smooth_normals": {"steps": WHOLE},
    "subdivide": {"iterations": WHOLE}, "decimate": {"faces": SIZE, "ratio": RATIO}, "normals": {"crease": ANGLE},
    "lowpoly_shading": {"crease": ANGLE, "iterations": WHOLE, "edge_px": POSITIVE},
    "budget": {"edge_px": POSITIVE, "height": SIZE, "distance": POSITIVE, "fov": FOV}, "resample": {"faces": SIZE},
}


def check_values(op: str, params: dict) -> None:
    """Each numeric parameter of a step a number of its kind (VALUES), else one error naming it."""
    for key, value in params.items():
        if key not in VALUES.get(op, {}):
            continue
        what, fits = VALUES[op][key]
        number = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        if not (number and fits(value)):
            raise ToolkitError(f"step {op}", f"{key}={value!r}: expected {what}")


PARAMS: dict[str, set[str]] = {
    "repair": {"max_hausdorff_pct"}, "remesh": {"edge", "edge_px", "height", "distance", "fov", "iterations", "featuredeg", "drop_uvs",
                                                   "method"},
    "smooth": {"method", "lambda", "mu", "steps"}, "smooth_normals": {"steps"},
    "subdivide": {"scheme", "iterations", "drop_uvs"}, "decimate": {"faces", "ratio", "method"},
    "normals": {"crease", "drop_uvs"}, "lowpoly_shading": {"crease", "iterations", "edge_px"},
    "budget": {"edge_px", "height", "distance", "fov", "mode"}, "resample": {"faces"},
}
