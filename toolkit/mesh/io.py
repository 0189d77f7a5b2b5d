"""Mesh files into Meshes: OBJ by toolkit.mesh.objfile (normals and smoothing groups kept),
PLY/STL/OFF by pymeshlab, glTF by open3d; every defect one ToolkitError naming the file."""

from __future__ import annotations

import warnings
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from toolkit.errors import ToolkitError
from toolkit.mesh.core import Mesh, corner_angles, face_normals, make_mesh, normalise, split_corners
from toolkit.mesh.objfile import ObjData, material_textures

PYMESHLAB_SUFFIXES = {".ply", ".stl", ".off"}


OPEN3D_SUFFIXES = {".gltf", ".glb"}


def _named_file(mesh_path: Path, name: str, what: str = "texture") -> Path:
    """Resolve a file named by a mesh (`what`: a texture or a material library), refusing any
    path that leaves the mesh's folder."""
    candidate = _inside(mesh_path, name)
    if candidate is None:
        raise ToolkitError(str(mesh_path), f"{what} path '{name}' leaves the mesh's folder")
    if not candidate.is_file():
        raise ToolkitError(str(mesh_path), f"{what} '{name}' is missing")
    return candidate


def _inside(mesh_path: Path, name: str) -> Path | None:
    """The file `name` in the mesh's folder, or None where the name leads out of it."""
    folder = mesh_path.parent.resolve()
    candidate = (folder / name).resolve()
    return candidate if folder in candidate.parents else None


def source_files(path: Path) -> list[Path]:
    """The files a mesh file's Mesh is made from, itself first: an OBJ's material libraries and
    the textures they name, a .gltf's buffers and images, those that exist in its folder (a
    cell's key hashed the mesh file's bytes alone, so a run reused a render made with a texture
    since changed)."""
    from toolkit.mesh.objfile import mtllib_names

    if path.suffix.lower() == ".gltf":
        return [path, *_gltf_resources(path)]
    if path.suffix.lower() != ".obj":
        return [path]
    found = [path]
    for lib in mtllib_names(path):
        mtl = _inside(path, lib)
        if mtl is None or not mtl.is_file():
            continue  # loading it is the error; here there is nothing to hash
        found.append(mtl)
        found += [t for _, name in material_textures(mtl) if (t := _inside(path, name)) is not None and t.is_file()]
    return found


def _read_texture(path: Path) -> np.ndarray:
    from toolkit.images import read_rgb

    return read_rgb(path, what="texture")


def _load_pymeshlab(path: Path) -> Mesh:
    """PLY, STL, OFF through pymeshlab (normals computed: these readers keep none per corner)."""
    import pymeshlab

    _check_header(path)
    ms = pymeshlab.MeshSet()
    try:
        ms.load_new_mesh(str(path))
    except Exception as exc:  # pymeshlab raises its own type, and C++ errors (length_error) as others
        detail = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise ToolkitError(str(path), f"cannot be read as a mesh ({detail})") from None
    m = ms.current_mesh()
    if m.vertex_number() == 0 or m.face_number() == 0:
        raise ToolkitError(str(path), "mesh is empty (no faces)")
    vertices, faces = m.vertex_matrix(), m.face_matrix()
    if not np.isfinite(vertices).all():
        raise ToolkitError(str(path), "vertex positions are NaN or infinite")
    return make_mesh(path.stem, vertices, faces, source=str(path), where=str(path))


def _check_header(path: Path) -> None:
    """A PLY header that declares more elements than the file can hold is refused before the
    reader allocates them (a lying header made pymeshlab throw from inside std::vector)."""
    if path.suffix.lower() != ".ply":
        return
    head = path.read_bytes()[:65536]
    end = head.find(b"end_header")
    if not head.startswith(b"ply") or end < 0:
        raise ToolkitError(str(path), "cannot be read as a PLY mesh (no 'ply' ... 'end_header' header)")
    declared = 0
    for line in head[:end].decode("ascii", "replace").splitlines():
        parts = line.split()
        if parts[:1] == ["element"] and len(parts) >= 3:
            if not parts[2].isdigit():
                raise ToolkitError(str(path), f"bad element count in header: {line.strip()!r}")
            declared += int(parts[2])
    body = path.stat().st_size - end
    if declared > body:  # every element takes at least one byte, binary or ASCII
        raise ToolkitError(str(path), f"header declares {declared:,} elements but only {body:,} bytes follow")


def _load_obj(path: Path) -> Mesh:
    """OBJ through toolkit.objfile: its normals (vn) or smoothing groups (s) are honoured, and
    computed only where the file has neither; textures are checked before they are read.

    A file whose every face is `s off` and that has no vn carries no shading choice (exporters
    such as 3ds Max write it by default): its normals are computed smooth, as viewers do."""
    from toolkit.mesh.objfile import read_obj

    data = read_obj(path)
    if not len(data.corners):
        raise ToolkitError(str(path), "mesh is empty (no faces)")
    chosen = _texture_name(path, data)
    faces = data.corners[:, :, 0]
    attributes, normals_from = [], "computed"
    uv_index, normal_index = data.corners[:, :, 1].reshape(-1), data.corners[:, :, 2].reshape(-1)
    texture = None
    if chosen is not None and (uv_index >= 0).all():
        texture = _read_texture(_named_file(path, chosen))
        attributes.append(data.uvs[uv_index])
    elif chosen is not None:
        bare = int((data.corners[:, :, 1] < 0).any(axis=1).sum())
        warnings.warn(f"{path}: texture '{chosen}' not drawn: {bare:,} of {len(faces):,} faces have no "
                      "texture coordinates (vt)", stacklevel=3)
    if (normal_index >= 0).all():
        attributes.append(data.normals[normal_index])
        normals_from = "file"
    elif data.has_smoothing and data.smoothing.any():
        attributes.append(smoothing_group_normals(data.positions, faces, data.smoothing))
        normals_from = "smoothing groups"
    vertices = data.positions
    if attributes:
        vertices, faces, split = split_corners(vertices, faces, *attributes)
    else:
        split = []
    uvs = split[0] if texture is not None else None
    normals = split[-1] if normals_from != "computed" else None
    return make_mesh(path.stem, vertices, faces, uvs=uvs, texture=texture, source=str(path), normals=normals,
                     normals_from=normals_from, where=str(path))


def _texture_name(path: Path, data: ObjData) -> str | None:
    """The one texture an OBJ is drawn with (one per mesh): the map_Kd of the materials its
    faces use (`usemtl`), the most faces' when they use several, which a warning says; the
    libraries' first map_Kd when no face names a material. A texture was once the libraries'
    first whatever the faces used, and every texture named there had to exist."""
    maps = [m for lib in data.mtllibs for m in material_textures(_named_file(path, lib, "material library"))]
    if not maps:
        return None
    if not (data.material >= 0).any():
        return maps[0][1]
    of_material: dict[str, str] = {}
    for material, name in maps:
        of_material.setdefault(material, name)
    faces: dict[str, int] = {}  # texture -> faces drawn with it, in the order the file first uses them
    for index, count in zip(*np.unique(data.material[data.material >= 0], return_counts=True)):
        name = of_material.get(data.material_names[index])
        if name is not None:
            faces[name] = faces.get(name, 0) + int(count)
    if not faces:
        return None
    chosen = max(faces, key=faces.get)
    if len(faces) > 1:
        others = ", ".join(f"'{n}' ({c:,} faces)" for n, c in faces.items() if n != chosen)
        warnings.warn(f"{path}: one texture per mesh: '{chosen}' ({faces[chosen]:,} faces) is drawn on every "
                      f"face, not {others}", stacklevel=4)
    return chosen


def _gltf_resources(path: Path) -> list[Path]:
    """The external buffers and images a .gltf names (data: URIs are inside it), in its folder."""
    import json

    try:
        gltf = json.loads(path.read_text(encoding="utf-8"))
        uris = [item.get("uri", "") for key in ("buffers", "images") for item in gltf.get(key, [])]
    except (ValueError, AttributeError, TypeError):  # not glTF JSON: loading it is the error
        return []
    named = [_inside(path, unquote(u)) for u in uris if isinstance(u, str) and u and not u.startswith("data:")]
    return [p for p in named if p is not None and p.is_file()]


def smoothing_group_normals(positions: np.ndarray, faces: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """Per-corner normals (M*3, 3) as OBJ smoothing groups define them: faces of one group
    average (angle-weighted) around a shared position; group 0 faces are flat."""
    face_n, angles = face_normals(positions, faces), corner_angles(positions, faces)
    corner_pos = faces.reshape(-1)
    corner_group = np.repeat(groups, 3)
    key = np.stack([corner_pos, corner_group], axis=1)
    _, bucket = np.unique(key, axis=0, return_inverse=True)
    bucket = bucket.reshape(-1)
    weighted = np.repeat(face_n, 3, axis=0) * angles.reshape(-1, 1)
    summed = np.zeros((bucket.max() + 1, 3))
    np.add.at(summed, bucket, weighted)
    smooth = summed[bucket]
    smooth /= np.maximum(np.linalg.norm(smooth, axis=1, keepdims=True), 1e-30)
    return np.where((corner_group == 0)[:, None], np.repeat(face_n, 3, axis=0), smooth)


def _load_open3d(path: Path) -> Mesh:
    import open3d as o3d

    # Its reader's own warnings (printed to stdout) would be a second line beside the one error.
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        tm = o3d.io.read_triangle_mesh(str(path))
    if len(tm.vertices) == 0 or len(tm.triangles) == 0:
        raise ToolkitError(str(path), "mesh is empty or cannot be read")
    normals = np.asarray(tm.vertex_normals) if tm.has_vertex_normals() else None
    return make_mesh(path.stem, np.asarray(tm.vertices), np.asarray(tm.triangles), source=str(path),
                     normals=normals, where=str(path))


def load_mesh(path: str | Path) -> Mesh:
    """Load OBJ (toolkit.objfile), PLY/STL/OFF (pymeshlab) or glTF (open3d), normalised."""
    path = Path(path)
    if not path.exists():
        raise ToolkitError(str(path), "file not found")
    if path.is_dir():
        raise ToolkitError(str(path), "is a directory, not a mesh file")
    if not path.is_file() or path.stat().st_size == 0:
        raise ToolkitError(str(path), "file is empty")
    check_format(path)
    suffix = path.suffix.lower()
    if suffix == ".obj":
        mesh = _load_obj(path)
    elif suffix in PYMESHLAB_SUFFIXES:
        mesh = _load_pymeshlab(path)
    else:
        mesh = _load_open3d(path)
    return normalise(mesh)


def check_format(path: Path) -> None:
    """Refuse a file whose name gives no mesh format this module reads: before loading, and
    when a config is read (a run found an .fbx, or a file without an extension, only at its cell)."""
    suffix = path.suffix.lower()
    if suffix == ".obj" or suffix in PYMESHLAB_SUFFIXES or suffix in OPEN3D_SUFFIXES:
        return
    if suffix == ".toml":  # a scene is placed meshes: only the commands that draw whole frames take one
        raise ToolkitError(str(path), "a scene (or config) file, not a mesh: render, animate, run and tune take "
                           "scenes; this command takes one mesh")
    if not suffix:
        raise ToolkitError(str(path), "no extension to tell the mesh format (name it .obj .ply .stl .off .gltf or .glb)")
    raise ToolkitError(str(path), f"unsupported format '{suffix}' (use .obj .ply .stl .off .gltf .glb)")
