"""The catalogue: every name builds without download, with the counts the issue states."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.mesh.catalog import ENTRIES, TABLE_4_1, get_mesh

# Expected distinct-position counts; the dissertation's where we reproduce it exactly.
EXPECTED = {"bunny": 28088, "bunny-2503": 2503, "sphere-482": 482, "sphere-58082": 58082}
# Procedural meshes that only approximate table 4.1's counts: stated tolerance 2%.
APPROX = {"cartoon-airplane": 1018, "cartoon-airplane-855k": 855275, "bamboo": 73859}


@pytest.mark.parametrize("name", list(ENTRIES))
def test_every_catalogue_mesh_builds_normalised(name):
    mesh = get_mesh(name)
    extent = mesh.vertices.max(0) - mesh.vertices.min(0)
    assert extent.max() == pytest.approx(1.0, abs=1e-5)
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-4)
    if name in EXPECTED:
        assert mesh.position_count == EXPECTED[name]
    if name in APPROX:
        assert abs(mesh.position_count - APPROX[name]) / APPROX[name] < 0.02


def test_textured_meshes_carry_uvs_and_texture():
    for name in ("bunny10k", "sphere-482", "bamboo"):
        mesh = get_mesh(name)
        assert mesh.uvs is not None and mesh.texture is not None and mesh.texture.ndim == 3


def test_table_4_1_names_are_in_catalogue():
    assert set(TABLE_4_1) <= set(ENTRIES)


def test_procedural_meshes_are_deterministic():
    a, b = ENTRIES["bamboo"].build(), ENTRIES["bamboo"].build()
    np.testing.assert_array_equal(a.vertices, b.vertices)
    assert a.content_hash() == b.content_hash()
