"""Procedural catalogue meshes, deterministic from a seed: UV spheres, a cartoon airplane, bamboo."""

from __future__ import annotations

import numpy as np

Arrays = tuple[np.ndarray, np.ndarray, np.ndarray]  # vertices, faces, uvs


def uv_sphere(segments: int, rings: int) -> Arrays:
    """Blender-style UV sphere: segments*(rings-1)+2 positions, split along the UV seam.

    Written by hand: open3d's create_sphere ties segments to 2x rings, so it cannot make
    table 4.1's 58,082-vertex sphere.
    """
    theta = np.linspace(0, np.pi, rings + 1)[1:-1]
    phi = np.linspace(0, 2 * np.pi, segments + 1)  # last column duplicates the first (seam)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    body = np.stack([np.sin(t) * np.cos(p), np.cos(t), -np.sin(t) * np.sin(p)], axis=-1)
    body[:, -1] = body[:, 0]  # the seam column shares positions exactly
    body = body.reshape(-1, 3)
    uv_body = np.stack([p / (2 * np.pi), 1 - t / np.pi], axis=-1).reshape(-1, 2)
    cols = segments + 1
    north, south = len(body), len(body) + 1
    verts = np.vstack([body, [[0, 1, 0], [0, -1, 0]]])
    uvs = np.vstack([uv_body, [[0.5, 1.0], [0.5, 0.0]]])
    faces = []
    for r in range(rings - 2):
        for s in range(segments):
            a, b = r * cols + s, r * cols + s + 1
            c, d = a + cols, b + cols
            faces += [[a, c, b], [b, c, d]]
    last = (rings - 2) * cols
    for s in range(segments):
        faces.append([north, s, s + 1])
        faces.append([south, last + s + 1, last + s])
    return verts.astype(np.float32), np.asarray(faces, np.int32), uvs.astype(np.float32)


def _o3d_parts_to_arrays(parts: list) -> Arrays:
    """Concatenate open3d TriangleMeshes; UVs are a planar projection (the airplane has no texture)."""
    verts, faces, offset = [], [], 0
    for part in parts:
        v, f = np.asarray(part.vertices), np.asarray(part.triangles)
        verts.append(v)
        faces.append(f + offset)
        offset += len(v)
    v = np.vstack(verts)
    uvs = (v[:, [0, 1]] - v[:, [0, 1]].min(0)) / np.ptp(v[:, [0, 1]], axis=0).max()
    return v.astype(np.float32), np.vstack(faces).astype(np.int32), uvs.astype(np.float32)


def _box(size: tuple[float, float, float], centre: tuple[float, float, float], subdivisions: int = 0):
    import open3d as o3d

    box = o3d.geometry.TriangleMesh.create_box(*size)
    box.translate(np.asarray(centre) - np.asarray(size) / 2)
    return box.subdivide_midpoint(subdivisions) if subdivisions else box


def _airplane_parts() -> dict[str, list]:
    """The airplane's open3d primitives, grouped by named part."""
    import open3d as o3d

    def torus(radius: float, tube: float, radial: int, tubular: int, at: tuple[float, float, float]):
        t = o3d.geometry.TriangleMesh.create_torus(torus_radius=radius, tube_radius=tube,
                                                   radial_resolution=radial, tubular_resolution=tubular)
        t.rotate(t.get_rotation_matrix_from_xyz((np.pi / 2, 0, 0)), center=(0, 0, 0))
        return t.translate(at)

    hub = o3d.geometry.TriangleMesh.create_cone(radius=0.07, height=0.09, resolution=16)
    hub.rotate(hub.get_rotation_matrix_from_xyz((0, np.pi / 2, 0)), center=(0, 0, 0))
    struts = []
    for z in (-0.16, 0.16):
        strut = o3d.geometry.TriangleMesh.create_cylinder(radius=0.012, height=0.16, resolution=8)
        strut.rotate(strut.get_rotation_matrix_from_xyz((np.pi / 2, 0, 0)), center=(0, 0, 0))
        struts.append(strut.translate((0.12, -0.17, z * 0.8)))
    return {
        "fuselage": [_box((1.0, 0.22, 0.24), (0.0, 0.0, 0.0), 2)],
        "cockpit": [_box((0.18, 0.12, 0.2), (0.12, 0.16, 0.0), 1)],
        "wing": [_box((0.26, 0.035, 1.2), (0.05, -0.06, 0.0), 2)],
        "tail": [_box((0.16, 0.025, 0.46), (-0.44, 0.04, 0.0), 1), _box((0.16, 0.2, 0.025), (-0.46, 0.17, 0.0), 1)],
        "propeller": [_box((0.02, 0.34, 0.05), (0.58, 0.0, 0.0), 1), hub.translate((0.5, 0.0, 0.0))],
        "wheels": [torus(0.05, 0.03, 24, 11, (0.12, -0.26, z)) for z in (-0.16, 0.16)],
        "gear": struts + [torus(0.025, 0.015, 12, 8, (-0.46, -0.14, 0.0))],
    }


def cartoon_airplane(levels: dict[str, int] | None = None) -> Arrays:
    """Low-poly, flat-faced cartoon airplane from open3d primitives (about 1,000 vertices).

    Boxy fuselage, flat wings and tail, a two-blade propeller on a cone hub, two wheels on
    struts and a tail wheel. Faces are flat and vertices shared per part: the dissertation's
    failing case. `levels` maps a part name to midpoint-subdivision iterations (no smoothing).
    """
    levels = levels or {}
    parts = []
    for name, meshes in _airplane_parts().items():
        k = levels.get(name, 0)
        parts += [m.subdivide_midpoint(k) if k else m for m in meshes]
    return _o3d_parts_to_arrays(parts)


# Midpoint levels giving 854,034 vertices, within 0.2% of the dissertation's 855,275 Blender edit
# (found by exhaustive search over levels 4-6 per part).
AIRPLANE_855K_LEVELS = {"fuselage": 4, "cockpit": 5, "wing": 4, "tail": 5, "propeller": 4, "wheels": 5, "gear": 5}


def _tube(path: np.ndarray, radius: np.ndarray, sides: int, v0: float) -> Arrays:
    """A closed-ring tube along a polyline path with per-point radius, UV (angle, length)."""
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    ref = np.array([1.0, 0.0, 0.0])
    side = np.cross(tangent, ref)
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    up = np.cross(side, tangent)
    ang = np.linspace(0, 2 * np.pi, sides + 1)
    ring = np.cos(ang)[None, :, None] * side[:, None] + np.sin(ang)[None, :, None] * up[:, None]
    verts = (path[:, None] + radius[:, None, None] * ring).reshape(-1, 3)
    arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    uv = np.stack(np.broadcast_arrays(ang[None] / (2 * np.pi), (v0 + arc[:, None]) * 4.0), -1).reshape(-1, 2)
    cols = sides + 1
    r, s = np.meshgrid(np.arange(len(path) - 1), np.arange(sides), indexing="ij")
    a = (r * cols + s).ravel()
    faces = np.concatenate([np.stack([a, a + 1, a + cols], 1), np.stack([a + 1, a + cols + 1, a + cols], 1)])
    return verts, faces, uv


def _leaf(rng: np.random.Generator, base: np.ndarray, direction: np.ndarray,
          length: float, n_len: int, n_wid: int) -> Arrays:
    """A thin lanceolate bamboo leaf: a drooping, slightly twisted strip."""
    direction = direction / np.linalg.norm(direction)
    side = np.cross(direction, [0.0, 1.0, 0.0])
    side /= max(np.linalg.norm(side), 1e-9)
    t = np.linspace(0, 1, n_len)
    w = np.linspace(-1, 1, n_wid)
    width = 0.11 * length * (0.97 * np.sin(np.pi * t) ** 0.6 + 0.03)  # floor: no zero-area tip faces
    droop = rng.uniform(0.3, 0.8) * length * t ** 2
    twist = rng.uniform(-0.4, 0.4) * t
    centre = base + direction[None] * (t * length)[:, None] - np.array([0, 1.0, 0]) * droop[:, None]
    normal = np.cross(side, direction)
    across = np.cos(twist)[:, None] * side + np.sin(twist)[:, None] * normal
    cup = 0.15 * width[:, None] * w[None] ** 2
    verts = (centre[:, None] + (width[:, None] * w[None])[..., None] * across[:, None]
             + cup[..., None] * normal).reshape(-1, 3)
    uv = np.stack(np.meshgrid(t, (w + 1) / 2, indexing="ij"), -1).reshape(-1, 2) * [1.0, 0.2]
    r, s = np.meshgrid(np.arange(n_len - 1), np.arange(n_wid - 1), indexing="ij")
    a = (r * n_wid + s).ravel()
    faces = np.concatenate([np.stack([a, a + n_wid, a + 1], 1), np.stack([a + 1, a + n_wid, a + n_wid + 1], 1)])
    return verts, faces, uv


def bamboo(seed: int = 0, stalks: int = 5, segments: int = 9, sides: int = 24, rings: int = 21,
           leaves: int = 403, leaf_grid: tuple[int, int] = (16, 8)) -> Arrays:
    """A bamboo plant: segmented, gently curved stalks with node rings and clusters of leaves."""
    rng = np.random.default_rng(seed)
    parts: list[Arrays] = []
    tips: list[tuple[np.ndarray, np.ndarray]] = []
    for k in range(stalks):
        root = np.array([rng.uniform(-0.35, 0.35), 0.0, rng.uniform(-0.35, 0.35)])
        lean = np.array([rng.uniform(-0.15, 0.15), 1.0, rng.uniform(-0.15, 0.15)])
        height = rng.uniform(2.2, 3.0)
        seg_len = height / segments
        r0 = rng.uniform(0.035, 0.05)
        for s in range(segments):
            t = np.linspace(0, 1, rings)
            h = (s + t) * seg_len
            bend = 0.04 * (h / height) ** 2
            path = root + np.outer(h, lean / np.linalg.norm(lean)) + np.outer(bend, [1.0, 0, 0.5])
            taper = r0 * (1 - 0.35 * (s + t) / segments)
            node = 1 + 0.18 * np.exp(-((t - 1.0) / 0.04) ** 2) + 0.12 * np.exp(-(t / 0.04) ** 2)
            parts.append(_tube(path, taper * node, sides, s * seg_len))
            if s >= segments // 2:
                tips.append((path[-1], lean))
    per_tip = leaves // len(tips)
    extra = leaves - per_tip * len(tips)
    for i, (tip, lean) in enumerate(tips):
        for _ in range(per_tip + (1 if i < extra else 0)):
            az = rng.uniform(0, 2 * np.pi)
            d = np.array([np.cos(az), rng.uniform(-0.2, 0.6), np.sin(az)]) + 0.3 * lean
            parts.append(_leaf(rng, tip, d, rng.uniform(0.25, 0.45), *leaf_grid))
    verts, faces, uvs, offset = [], [], [], 0
    for v, f, uv in parts:
        verts.append(v)
        faces.append(f + offset)
        uvs.append(uv)
        offset += len(v)
    return (np.vstack(verts).astype(np.float32), np.vstack(faces).astype(np.int32),
            np.vstack(uvs).astype(np.float32))
