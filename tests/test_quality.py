"""Preprocessing report measures checked against independent computations: pymeshlab's
topological measures for manifoldness, and per-corner angles for triangle shape."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.mesh.catalog import get_mesh
from toolkit.mesh.core import Mesh, corner_angles, make_mesh
from toolkit.preprocessing import quality

TET = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
TET_FACES = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def _mobius(n: int = 12) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    v = [[(1 + s * np.cos(a / 2)) * np.cos(a), (1 + s * np.cos(a / 2)) * np.sin(a), s * np.sin(a / 2)]
         for a in t for s in (-0.3, 0.3)]
    f = []
    for i in range(n):
        a, b = 2 * i, 2 * i + 1
        c, d = (2 * i + 2, 2 * i + 3) if i < n - 1 else (1, 0)  # the half twist joins the ends swapped
        f += [[a, b, d], [a, d, c]]
    return np.array(v), np.array(f)


def _shapes() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    far = TET + [3.0, 0.0, 0.0]
    shared = TET * [-1, -1, -1]  # a second tetrahedron meeting the first at vertex 0 only
    flipped = TET_FACES.copy()
    flipped[3] = flipped[3][::-1]
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    fin = np.vstack([TET, [[0.5, 0.5, -1.0]]])
    return {
        "tetrahedron": (TET, TET_FACES),
        "two tetrahedra apart": (np.vstack([TET, far]), np.vstack([TET_FACES, TET_FACES + 4])),
        # Two closed fans at one vertex: every edge has two faces, only the fans tell.
        "two tetrahedra at a vertex": (np.vstack([TET, shared[1:]]),
                                       np.vstack([TET_FACES, np.where(TET_FACES == 0, 0, TET_FACES + 3)[:, ::-1]])),
        "bowtie": (np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [-1, 0, 0], [-1, -1, 0]], float),
                   np.array([[0, 1, 2], [0, 3, 4]])),
        "square (boundary)": (square, np.array([[0, 1, 2], [0, 2, 3]])),
        "one face flipped": (TET, flipped),
        "fin on an edge": (fin, np.vstack([TET_FACES, [[0, 1, 4]]])),
        "mobius strip": _mobius(),
    }


def _pymeshlab(mesh: Mesh) -> tuple[bool, bool]:
    import pymeshlab

    from toolkit.mesh.edges import weld

    positions, corners = weld(mesh)
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(positions, corners.astype(np.int32)))
    t = ms.get_topological_measures()
    manifold = bool(t["is_mesh_two_manifold"])
    return manifold, manifold and int(t["boundary_edges"]) == 0


@pytest.mark.parametrize("name", list(_shapes()))
def test_topology_equals_pymeshlabs_measures_on_constructed_meshes(name):
    vertices, faces = _shapes()[name]
    mesh = make_mesh(name, vertices, faces)
    assert quality.topology(mesh) == _pymeshlab(mesh)


def test_topology_tells_the_cases_apart():
    """The constructed cases cover both answers of both flags (so the equality above is no
    agreement of two constants)."""
    got = {name: quality.topology(make_mesh(name, *shape)) for name, shape in _shapes().items()}
    assert got["tetrahedron"] == got["one face flipped"] == (True, True)
    assert got["square (boundary)"] == got["mobius strip"] == (True, False)
    assert got["two tetrahedra at a vertex"] == got["bowtie"] == got["fin on an edge"] == (False, False)


@pytest.mark.parametrize("name", ["cow", "bone", "airplane", "bunny-2503", "cartoon-airplane", "bamboo"])
def test_topology_equals_pymeshlabs_measures_on_catalogue_meshes(name):
    mesh = get_mesh(name)
    assert quality.topology(mesh) == _pymeshlab(mesh)


def test_topology_equals_pymeshlab_on_random_triangle_soups():
    rng = np.random.default_rng(11)
    seen = set()
    for trial in range(40):
        n = int(rng.integers(5, 12))
        vertices = rng.normal(size=(n, 3))
        faces = np.array([rng.choice(n, 3, replace=False) for _ in range(int(rng.integers(3, 16)))])
        faces = faces[np.unique(np.sort(faces, axis=1), axis=0, return_index=True)[1]]  # no duplicate triangles
        mesh = make_mesh(f"soup {trial}", vertices, faces)
        ours = quality.topology(mesh)
        assert ours == _pymeshlab(mesh), trial
        seen.add(ours)
    assert len(seen) >= 2


@pytest.mark.parametrize("name", ["cow", "bunny-2503", "sphere-482"])
def test_triangle_shapes_equal_per_corner_angles_and_the_aspect_definition(name):
    mesh = get_mesh(name)
    smallest, aspect = quality.triangle_shapes(mesh)
    per_corner = np.degrees(corner_angles(mesh.vertices, mesh.faces))  # each corner's own arccos
    np.testing.assert_allclose(smallest, per_corner.min(axis=1), rtol=0, atol=1e-9)
    tri = mesh.vertices[mesh.faces].astype(np.float64)
    edges = np.stack([np.linalg.norm(tri[:, (k + 1) % 3] - tri[:, k], axis=1) for k in range(3)], axis=1)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    # longest edge over the altitude onto it, x sqrt(3)/2: 1 for an equilateral triangle
    expected = edges.max(1) ** 2 / (2 * area) * (np.sqrt(3) / 2)
    np.testing.assert_allclose(aspect, expected, rtol=1e-9)


def test_triangle_shapes_of_known_triangles():
    v = np.array([[0, 0, 0], [1, 0, 0], [0.5, np.sqrt(3) / 2, 0], [0, 1, 0], [10, 0, 0]], float)
    mesh = make_mesh("known", v, np.array([[0, 1, 2], [0, 1, 3], [0, 4, 3]]))
    smallest, aspect = quality.triangle_shapes(mesh)
    np.testing.assert_allclose(smallest, [60.0, 45.0, np.degrees(np.arctan2(1, 10))], atol=1e-9)
    np.testing.assert_allclose(aspect[0], 1.0, atol=1e-12)
    assert aspect[2] > 5 * aspect[1] > 5
