"""The pymeshlab bridge: a Mesh into a MeshSet and back, keeping UVs where pymeshlab can."""

from __future__ import annotations

from typing import Any

import numpy as np

from toolkit.mesh.core import Mesh, make_mesh, split_wedge_uvs


def to_meshset(mesh: Mesh, *, wedge_uvs: bool = False, positions: np.ndarray | None = None):
    """A pymeshlab MeshSet holding the mesh (per-vertex UVs, or per-wedge for texture decimation);
    `positions` (float64) in place of its own vertices, e.g. the input file's coordinates."""
    import pymeshlab

    kwargs: dict[str, Any] = {}
    if mesh.uvs is not None:
        kwargs["v_tex_coords_matrix"] = mesh.uvs.astype(np.float64)
    ms = pymeshlab.MeshSet()
    vertices = mesh.vertices.astype(np.float64) if positions is None else positions
    ms.add_mesh(pymeshlab.Mesh(vertices, mesh.faces.astype(np.int32), **kwargs))
    if wedge_uvs and mesh.uvs is not None:
        ms.compute_texcoord_transfer_vertex_to_wedge()  # also sets each face's texture index
    return ms


def from_meshset(ms, like: Mesh, *, keep_uvs: bool) -> Mesh:
    """Back to a Mesh; UVs from wedge or vertex coordinates when `keep_uvs`."""
    m = ms.current_mesh()
    v, f = m.vertex_matrix(), m.face_matrix()
    uvs = None
    if keep_uvs and like.uvs is not None:
        if m.has_wedge_tex_coord():
            v, f, uvs = split_wedge_uvs(v, f, m.wedge_tex_coord_matrix())
        elif m.has_vertex_tex_coord():
            uvs = m.vertex_tex_coord_matrix()
    return make_mesh(like.name, v, f, uvs=uvs, texture=like.texture if uvs is not None else None,
                     source=like.source)
