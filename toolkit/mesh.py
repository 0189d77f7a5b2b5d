"""The one in-memory mesh type, its validation, loading from files and normalisation."""

from __future__ import annotations

import hashlib
import warnings
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path

import numpy as np

from toolkit.errors import ToolkitError

PYMESHLAB_SUFFIXES = {".obj", ".ply", ".stl", ".off"}
MAX_FACES = 20_000_000  # about 1 GB of GPU buffers: beyond it, decimate first (sumie preprocess)
OPEN3D_SUFFIXES = {".gltf", ".glb"}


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

    @property
    def vertex_count(self) -> int:
        return int(len(self.vertices))

    @property
    def face_count(self) -> int:
        return int(len(self.faces))

    @cached_property  # np.unique over all vertices: computed once per mesh (a frozen dataclass)
    def position_count(self) -> int:
        """Distinct vertex positions, i.e. the count before splitting at UV seams."""
        return int(len(np.unique(self.vertices, axis=0)))

    def content_hash(self) -> str:
        """SHA-256 of the geometry, UVs and texture: the cache key for preprocessing."""
        h = hashlib.sha256()
        for arr in (self.vertices, self.faces, self.uvs, self.texture):
            if arr is not None:
                h.update(np.ascontiguousarray(arr).tobytes())
                h.update(str(arr.shape).encode())
        return h.hexdigest()[:16]


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit face normals (M, 3), float64; zero-area faces give a zero vector."""
    tri = vertices[faces].astype(np.float64)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)


def corner_angles(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Interior angle at each face corner (M, 3), radians."""
    tri = vertices[faces].astype(np.float64)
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
    normals = np.zeros((len(vertices), 3))
    for k in range(3):
        np.add.at(normals, faces[:, k], face_n * angles[:, k, None])
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    fallback = np.array([0.0, 0.0, 1.0])
    normals = np.where(length > 1e-20, normals / np.maximum(length, 1e-30), fallback)
    return normals.astype(np.float32)


def _drop_degenerate(name: str, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Remove zero-area and repeated-index faces; warn when some were dropped, fail when all."""
    tri = vertices[faces].astype(np.float64)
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


def make_mesh(name: str, vertices: np.ndarray, faces: np.ndarray, *, uvs: np.ndarray | None = None,
              texture: np.ndarray | None = None, source: str = "",
              normals: np.ndarray | None = None, where: str | None = None) -> Mesh:
    """Validate raw arrays and build a Mesh; every defect is a ToolkitError naming `where` (or `name`)."""
    label = where or name
    vertices = np.asarray(vertices, dtype=np.float32)
    faces = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) == 0:
        raise ToolkitError(label, "mesh has no vertices")
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
        raise ToolkitError(label, "mesh has no triangle faces")
    if len(faces) > MAX_FACES:
        raise ToolkitError(label, f"mesh too large ({len(faces):,} faces, limit {MAX_FACES:,}); decimate it first")
    if not np.isfinite(vertices).all():
        raise ToolkitError(label, f"{int((~np.isfinite(vertices)).any(axis=1).sum())} vertex position(s) are NaN or infinite")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise ToolkitError(label, f"face index out of range (0..{len(vertices) - 1}): found {int(faces.min())}..{int(faces.max())}")
    faces = _drop_degenerate(label, vertices, faces.astype(np.int32))
    if uvs is not None:
        uvs = np.asarray(uvs, dtype=np.float32)
        if uvs.shape != (len(vertices), 2) or not np.isfinite(uvs).all():
            raise ToolkitError(label, "texture coordinates do not match the vertices or are NaN")
    if normals is None:
        normals = angle_weighted_normals(vertices, faces)
    return Mesh(name, vertices, faces, np.asarray(normals, dtype=np.float32), uvs, texture, source)


def normalise(mesh: Mesh) -> Mesh:
    """Centre the bounding box at the origin and scale its longest side to 1."""
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    extent = float((hi - lo).max())
    if extent <= 0:
        raise ToolkitError(mesh.name, "mesh has zero extent")
    vertices = (mesh.vertices - (lo + hi) / 2) / extent
    return replace(mesh, vertices=vertices.astype(np.float32))


def split_wedge_uvs(vertices: np.ndarray, faces: np.ndarray, wedge_uvs: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Turn per-corner UVs (M*3, 2) into per-vertex UVs by splitting vertices at seams."""
    corners = faces.reshape(-1)
    key = np.concatenate([corners[:, None].astype(np.float64), wedge_uvs.astype(np.float64)], axis=1)
    unique, inverse = np.unique(key, axis=0, return_inverse=True)
    new_faces = inverse.reshape(-1, 3).astype(np.int32)
    return vertices[unique[:, 0].astype(np.int64)], new_faces, unique[:, 1:].astype(np.float32)


def _texture_path(mesh_path: Path, name: str) -> Path:
    """Resolve a texture file named by a mesh, refusing any path that leaves the mesh's folder."""
    folder = mesh_path.parent.resolve()
    candidate = (folder / name).resolve()
    if folder not in candidate.parents:
        raise ToolkitError(str(mesh_path), f"texture path '{name}' leaves the mesh's folder")
    if not candidate.is_file():
        raise ToolkitError(str(mesh_path), f"texture '{name}' is missing")
    return candidate


def _read_texture(path: Path) -> np.ndarray:
    import cv2

    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise ToolkitError(str(path), "texture is not a readable image")
    return np.ascontiguousarray(image[:, :, ::-1])


def _why_empty(path: Path) -> str:
    """Explain an OBJ that pymeshlab read as empty: it silently drops NaN vertices and bad indices."""
    if path.suffix.lower() != ".obj":
        return "mesh is empty (no faces)"
    vertex_count = 0
    for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
        parts = line.split()
        if parts[:1] == ["v"]:
            vertex_count += 1
            if not all(np.isfinite(float(x)) for x in parts[1:4] if _is_float(x)):
                return f"line {number}: vertex position is NaN or infinite"
        elif parts[:1] == ["f"]:
            indices = [int(p.split("/")[0]) for p in parts[1:] if p.split("/")[0].lstrip("-").isdigit()]
            if any(i == 0 or abs(i) > vertex_count for i in indices):
                return f"line {number}: face index out of range (1..{vertex_count})"
    return "mesh is empty (no faces)"


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _load_pymeshlab(path: Path) -> Mesh:
    import pymeshlab

    ms = pymeshlab.MeshSet()
    try:
        ms.load_new_mesh(str(path))
    except pymeshlab.PyMeshLabException as exc:
        raise ToolkitError(str(path), f"cannot be read as a mesh ({str(exc).strip().splitlines()[0]})") from None
    m = ms.current_mesh()
    if m.vertex_number() == 0 or m.face_number() == 0:
        raise ToolkitError(str(path), _why_empty(path))
    vertices, faces = m.vertex_matrix(), m.face_matrix()
    uvs = texture = None
    textures = m.textures() if hasattr(m, "textures") else {}
    if m.has_wedge_tex_coord() and textures:
        vertices, faces, uvs = split_wedge_uvs(vertices, faces, m.wedge_tex_coord_matrix())
        texture = _read_texture(_texture_path(path, next(iter(textures))))
    elif m.has_vertex_tex_coord() and textures:
        uvs = m.vertex_tex_coord_matrix()
        texture = _read_texture(_texture_path(path, next(iter(textures))))
    return make_mesh(path.stem, vertices, faces, uvs=uvs, texture=texture, source=str(path), where=str(path))


def _load_open3d(path: Path) -> Mesh:
    import open3d as o3d

    tm = o3d.io.read_triangle_mesh(str(path))
    if len(tm.vertices) == 0 or len(tm.triangles) == 0:
        raise ToolkitError(str(path), "mesh is empty or cannot be read")
    return make_mesh(path.stem, np.asarray(tm.vertices), np.asarray(tm.triangles), source=str(path), where=str(path))


def _check_texture_refs(path: Path) -> None:
    """Reject an OBJ whose material library points outside its folder or at missing textures."""
    if path.suffix.lower() != ".obj":
        return
    for line in path.read_text(errors="replace").splitlines():
        if line.startswith("mtllib "):
            mtl = _texture_path(path, line.split(maxsplit=1)[1].strip())
            for mline in mtl.read_text(errors="replace").splitlines():
                if mline.strip().startswith("map_Kd "):
                    _texture_path(path, mline.strip().split(maxsplit=1)[1])


def load_mesh(path: str | Path) -> Mesh:
    """Load OBJ/PLY/STL/OFF (pymeshlab, which triangulates polygons) or glTF (open3d), normalised."""
    path = Path(path)
    if not path.exists():
        raise ToolkitError(str(path), "file not found")
    if not path.is_file() or path.stat().st_size == 0:
        raise ToolkitError(str(path), "file is empty")
    suffix = path.suffix.lower()
    if suffix in PYMESHLAB_SUFFIXES:
        _check_texture_refs(path)
        mesh = _load_pymeshlab(path)
    elif suffix in OPEN3D_SUFFIXES:
        mesh = _load_open3d(path)
    else:
        raise ToolkitError(str(path), f"unsupported format '{suffix}' (use .obj .ply .stl .off .gltf .glb)")
    return normalise(mesh)
