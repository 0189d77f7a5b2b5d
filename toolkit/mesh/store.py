"""Meshes in .npz files: the one format of the catalogue cache and the preprocessing cache."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from toolkit.files import atomic_path
from toolkit.mesh.core import Mesh


def save_npz(path: Path, mesh: Mesh, *, with_texture: bool = True, **notes: str) -> None:
    """Write `mesh` (its arrays, source, normals provenance and frame) and text `notes`, atomically.
    `with_texture=False` leaves the texture out when the reader already holds it."""
    arrays = {k: getattr(mesh, k) for k in ("vertices", "faces", "normals", "uvs", "texture")
              if getattr(mesh, k) is not None and (with_texture or k != "texture")}
    with atomic_path(path) as tmp:
        np.savez(tmp, source=np.array(mesh.source), normals_from=np.array(mesh.normals_from),
                 frame=np.array(mesh.frame), **{f"note_{k}": np.array(v) for k, v in notes.items()}, **arrays)


def load_npz(path: Path, name: str, *, texture: np.ndarray | None = None) -> tuple[Mesh, dict[str, str]]:
    """The mesh written by `save_npz` and its notes; `texture` stands in for one not stored."""
    with np.load(path) as data:
        get = lambda k: data[k] if k in data else None  # noqa: E731
        uvs = get("uvs")
        stored = get("texture")
        mesh = Mesh(name, data["vertices"], data["faces"], data["normals"], uvs,
                    stored if stored is not None else (texture if uvs is not None else None), str(data["source"]),
                    str(data["normals_from"]), tuple(float(x) for x in data["frame"]))
        notes = {k[5:]: str(data[k]) for k in data.files if k.startswith("note_")}
    return mesh, notes
