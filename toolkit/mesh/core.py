"""The one in-memory mesh type: validation, normals, normalisation to the unit box and back."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from toolkit.cache import array_hash
from toolkit.errors import ToolkitError
from toolkit.limits import max_faces


@dataclass(frozen=True)
class Mesh:
    """Triangle mesh with per-vertex normals and optional per-vertex UVs and texture.

    vertices (N, 3) float32, faces (M, 3) int32, normals (N, 3) float32 unit length,
    uvs (N, 2) float32 or None, texture (H, W, 3) uint8 or None. Vertices may be split at
    UV seams; `position_count` counts distinct positions (what a modelling tool reports).
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray | None = None
    texture: np.ndarray | None = None
    source: str = ""
    normals_from: str = "computed"  # "file" (its vn), "smoothing groups" (its s), "supplied", "computed"
    frame: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)  # input coords = v * frame[3] + frame[:3]

    @property
    def vertex_count(self) -> int:
        return int(len(self.vertices))

    @property
    def face_count(self) -> int:
        return int(len(self.faces))

    @cached_property  # computed once per mesh (a frozen dataclass): reports, repair and edges all ask
    def welded(self) -> tuple[np.ndarray, np.ndarray]:
        """(distinct positions (P, 3), each vertex's index among them): `unique_positions`."""
        return unique_positions(self.vertices)

    @property
    def position_count(self) -> int:
        """Distinct vertex positions, i.e. the count before splitting at UV seams."""
        return int(len(self.welded[0]))

    def content_hash(self) -> str:
        """SHA-256 of the geometry, UVs and texture: the cache key for preprocessing."""
        return array_hash(self.vertices, self.faces, self.uvs, self.texture)


def unique_positions(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct rows of (N, 3) `points` in lexicographic order and each row's index among them:
    np.unique(points, axis=0, return_inverse=True), by a lexsort of the columns (4.5x faster:
    np.unique compares rows as records; 0.78 s on 854k vertices). -0.0 counts as 0.0."""
    p = np.ascontiguousarray(points) + points.dtype.type(0)  # -0.0 + 0 = 0.0
    order = np.lexsort(p.T[::-1])
    rows = p[order]
    first = np.ones(len(rows), bool)
    first[1:] = np.any(rows[1:] != rows[:-1], axis=1)
    inverse = np.empty(len(rows), np.intp)
    inverse[order] = np.cumsum(first) - 1
    return rows[first], inverse


def vector_lengths(v: np.ndarray) -> np.ndarray:
    """Euclidean lengths of vectors along the last axis: np.linalg.norm(v, axis=-1)'s values
    (the same products, summed in the same order) at a third of its time on per-frame arrays,
    whose reduction over a 2- or 3-long axis runs row by row."""
    total = v[..., 0] * v[..., 0]
    for k in range(1, v.shape[-1]):
        total = total + v[..., k] * v[..., k]
    return np.sqrt(total)


def rows(a: np.ndarray, index: np.ndarray) -> np.ndarray:
    """a[index] for integer `index` along the first axis: the same rows, by np.take, which copies
    them whole; NumPy's fancy indexing of (N, 2) or (N, 3) arrays copies element by element
    (4-10x slower on per-frame arrays)."""
    return np.take(a, index, axis=0)


def rowwise(op: np.ufunc, v: np.ndarray, s: np.ndarray) -> np.ndarray:
    """op(v, s[..., None]): each vector of `v` (last axis) with its scalar of `s`, one component
    at a time (the same values: broadcasting a scalar over 2- or 3-long rows loops row by row,
    3x slower)."""
    out = np.empty(v.shape, np.result_type(v, s))
    for k in range(v.shape[-1]):
        op(v[..., k], s, out=out[..., k])
    return out


def unit_vectors(v: np.ndarray, floor: float = 1e-30) -> np.ndarray:
    """Vectors (last axis) divided by their lengths, at least `floor` (a zero vector stays zero)."""
    return rowwise(np.divide, v, np.maximum(vector_lengths(v), floor))


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit face normals (M, 3), float64; zero-area faces give a zero vector."""
    tri = rows(vertices, faces).astype(np.float64)
    return unit_vectors(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]))


def corner_angles(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Interior angle at each face corner (M, 3), radians."""
    tri = rows(vertices, faces).astype(np.float64)
    angles = np.zeros(faces.shape)
    for k in range(3):
        a = tri[:, (k + 1) % 3] - tri[:, k]
        b = tri[:, (k + 2) % 3] - tri[:, k]
        cos = np.einsum("ij,ij->i", a, b) / np.maximum(
            np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-30)
        angles[:, k] = np.arccos(np.clip(cos, -1.0, 1.0))
    return angles


def angle_weighted_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Vertex normals weighted by each face's corner angle (Thürmer and Wüthrich 1998).

    Written with numpy because it must also run on UV-split vertex arrays in the render path,
    where a pymeshlab MeshSet round trip per call would cost more than the computation.
    """
    face_n, angles = face_normals(vertices, faces), corner_angles(vertices, faces)
    # Sums by bincount in np.add.at's order (corner 0 of every face, then 1, 2): the same values,
    # where np.add.at took 0.9 s of a 5M-face mesh's load.
    at, weights = faces.T.reshape(-1), angles.T.reshape(-1)
    normals = np.stack([np.bincount(at, np.tile(face_n[:, c], 3) * weights, minlength=len(vertices))
                        for c in range(3)], axis=1)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    fallback = np.array([0.0, 0.0, 1.0])
    normals = np.where(length > 1e-20, normals / np.maximum(length, 1e-30), fallback)
    return normals.astype(np.float32)


def _drop_degenerate(name: str, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Remove zero-area and repeated-index faces; warn when some were dropped, fail when all."""
    tri = rows(vertices, faces).astype(np.float64)
    area2 = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    scale = max(float(np.ptp(vertices, axis=0).max()), 1e-30)
    repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    keep = (area2 > 1e-14 * scale * scale) & ~repeated
    if not keep.any():
        raise ToolkitError(name, "all faces are degenerate (zero area)")
    dropped = int((~keep).sum())
    if dropped:
        warnings.warn(f"{name}: dropped {dropped} degenerate face(s)", stacklevel=3)
    return faces[keep]


def _non_finite(given: np.ndarray, vertices: np.ndarray) -> str:
    """What is wrong with positions that are not finite in float32 (the GPU's): NaN or infinite
    as `given` (float64), or finite numbers past float32's range (about 3.4e38), which became infinite."""
    rows = int((~np.isfinite(vertices)).any(axis=1).sum())
    if np.isfinite(given).all():
        return f"{rows} vertex position(s) beyond float32's range (|x| > 3.4e38): rescale the mesh"
    return f"{rows} vertex position(s) are NaN or infinite"


FLOAT32_LOSS = 2.0 ** -20  # of a mesh's size: the most its float32 positions may lose to their distance from the origin


def far_origin(positions: np.ndarray) -> np.ndarray | None:
    """The bounding box's centre (float64) when float32 positions would round off more than
    FLOAT32_LOSS of the mesh's size there (a scan in geographic coordinates: 0.5 units apart at
    5e6), else None. Such a mesh is centred before the cast; the others keep their own numbers."""
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    extent = float((hi - lo).max())
    step = float(np.spacing(np.float32(np.abs(positions).max())))  # float32's rounding there
    return (lo + hi) / 2 if step > FLOAT32_LOSS * extent else None


def _positions(vertices: object) -> np.ndarray:
    """Positions as float64, or float32 when given so (a float32 far-off mesh has lost its
    precision already, and centring a copy in float64 cost 4% of a 1.7M-face step's build)."""
    given = np.asarray(vertices)
    return given if given.dtype == np.float32 else given.astype(np.float64)


def make_mesh(name: str, vertices: np.ndarray, faces: np.ndarray, *, uvs: np.ndarray | None = None,
              texture: np.ndarray | None = None, source: str = "",
              normals: np.ndarray | None = None, normals_from: str = "supplied", where: str | None = None) -> Mesh:
    """Validate raw arrays and build a Mesh; every defect is a ToolkitError naming `where` (or `name`)."""
    label = where or name
    try:
        positions, faces = _positions(vertices), np.asarray(faces)
    except (TypeError, ValueError) as exc:  # ragged rows or text
        raise ToolkitError(label, f"vertices and faces must be numeric arrays of equal rows ({str(exc).split('.')[0]})") from None
    if positions.size == 0:
        raise ToolkitError(label, "mesh has no vertices")
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ToolkitError(label, f"vertices must be an (N, 3) array of positions, got shape {positions.shape}")
    if faces.size == 0:
        raise ToolkitError(label, "mesh has no triangle faces")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise ToolkitError(label, f"faces must be an (M, 3) array of vertex indices (triangles), got shape {faces.shape}")
    if faces.dtype.kind not in "iu":
        fractional = np.flatnonzero(faces != np.round(faces)) if faces.dtype.kind == "f" else [0]
        if len(fractional):
            raise ToolkitError(label, f"face indices must be integers, got {faces.dtype} {faces.flat[fractional[0]]!s}")
    if len(faces) > max_faces():
        raise ToolkitError(label, f"mesh too large ({len(faces):,} faces, limit {max_faces():,}); decimate it "
                           "first or raise SUMIE_MAX_FACES")
    with np.errstate(over="ignore"):  # a position past float32's range: one error below, no numpy warning
        vertices = positions.astype(np.float32, copy=False)
    if not np.isfinite(vertices).all():
        raise ToolkitError(label, _non_finite(positions, vertices))
    origin = far_origin(positions) if positions.dtype == np.float64 else None
    if origin is not None:
        vertices = (positions - origin).astype(np.float32)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise ToolkitError(label, f"face index out of range (0..{len(vertices) - 1}): found {int(faces.min())}..{int(faces.max())}")
    faces = _drop_degenerate(label, vertices, faces.astype(np.int32))
    if uvs is not None:
        uvs = np.asarray(uvs, dtype=np.float32)
        if uvs.shape != (len(vertices), 2) or not np.isfinite(uvs).all():
            raise ToolkitError(label, "texture coordinates do not match the vertices or are NaN")
    if normals is None:
        normals, normals_from = angle_weighted_normals(vertices, faces), "computed"
    else:
        normals = np.asarray(normals, dtype=np.float64)
        if normals.shape != vertices.shape or not np.isfinite(normals).all():
            raise ToolkitError(label, "normals do not match the vertices or are NaN")
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        normals = np.where(length > 1e-12, normals / np.maximum(length, 1e-30), angle_weighted_normals(vertices, faces))
    frame = (0.0, 0.0, 0.0, 1.0) if origin is None else (*map(float, origin), 1.0)
    return Mesh(name, vertices, faces, np.asarray(normals, dtype=np.float32), uvs, texture, source, normals_from, frame)


def normalise(mesh: Mesh) -> Mesh:
    """Centre the bounding box at the origin and scale its longest side to 1 (the frame
    composed with the mesh's own, so it still leads back to the input's coordinates)."""
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    extent = float((hi - lo).max())
    if extent <= 0:
        raise ToolkitError(mesh.name, "mesh has zero extent")
    centre = (lo + hi) / 2
    vertices = (mesh.vertices - centre) / extent
    *origin, scale = mesh.frame
    frame = (*(o + float(c) * scale for o, c in zip(origin, centre)), extent * scale)  # in float64, not centre's float32
    return replace(mesh, vertices=vertices.astype(np.float32), frame=frame)


def input_positions(mesh: Mesh, frame: tuple[float, float, float, float]) -> np.ndarray:
    """The vertices in the coordinates of the file a mesh came from (`frame` of its normalised
    input), float64: a far-off origin keeps its precision (float32 rounds 5e6 to 0.5)."""
    return mesh.vertices.astype(np.float64) * frame[3] + np.asarray(frame[:3])


def split_wedge_uvs(vertices: np.ndarray, faces: np.ndarray, wedge_uvs: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Turn per-corner UVs (M*3, 2) into per-vertex UVs by splitting vertices at seams."""
    v, f, (uvs,) = split_corners(vertices, faces, wedge_uvs)
    return v, f, uvs


def split_corners(vertices: np.ndarray, faces: np.ndarray, *attributes: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Per-corner attributes (each (M*3, k)) to per-vertex ones: a vertex is split wherever its
    corners disagree (UV seams, hard edges of a flat-shaded export)."""
    corners = faces.reshape(-1)
    key = np.concatenate([corners[:, None].astype(np.float64), *(a.astype(np.float64) for a in attributes)], axis=1)
    unique, inverse = np.unique(key, axis=0, return_inverse=True)
    new_faces = inverse.reshape(-1, 3).astype(np.int32)
    out, start = [], 1
    for a in attributes:
        out.append(unique[:, start:start + a.shape[1]].astype(np.float32))
        start += a.shape[1]
    return vertices[unique[:, 0].astype(np.int64)], new_faces, out


def merge_placed(name: str, meshes: list[Mesh], models: list[np.ndarray]) -> Mesh:
    """One mesh of several placed by 4x4 model matrices (rotation, translation, uniform scale):
    a scene's geometry in world coordinates, for its line truth and measuring renders. UVs and
    textures are dropped (each object has its own). Plain array concatenation, so by hand."""
    vertices, normals, faces, offset = [], [], [], 0
    for mesh, model in zip(meshes, models):
        model = np.asarray(model, np.float64)
        vertices.append(mesh.vertices @ model[:3, :3].T + model[:3, 3])
        turned = mesh.normals @ model[:3, :3].T
        normals.append(turned / np.maximum(np.linalg.norm(turned, axis=1, keepdims=True), 1e-12))
        faces.append(mesh.faces + offset)
        offset += len(mesh.vertices)
    return make_mesh(name, np.concatenate(vertices), np.concatenate(faces), normals=np.concatenate(normals),
                     normals_from="supplied", source=f"scene of {len(meshes)} objects")
