"""Mesh loading, validation, normals and normalisation."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.errors import ToolkitError
from toolkit.mesh.core import angle_weighted_normals, make_mesh
from toolkit.mesh.io import load_mesh


def test_quads_are_triangulated(tmp_path):
    p = tmp_path / "quad.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    mesh = load_mesh(p)
    assert mesh.face_count == 2
    assert mesh.vertex_count == 4


def test_an_obj_with_a_byte_order_mark_and_crlf_lines_loads_whole(tmp_path):
    # Its first line read as "\ufeffv": one vertex short, then "face index out of range".
    p = tmp_path / "windows.obj"
    p.write_bytes(b"\xef\xbb\xbfv 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nv 0 0 1\r\nf 1 2 3\r\nf 1 3 4\r\n\tf 1 4 2\r\n")
    mesh = load_mesh(p)
    assert (mesh.position_count, mesh.face_count) == (4, 3)


def test_normalised_to_unit_box(tmp_path):
    p = tmp_path / "tri.obj"
    p.write_text("v 10 10 10\nv 14 10 10\nv 10 12 10\nf 1 2 3\n")
    mesh = load_mesh(p)
    np.testing.assert_allclose(mesh.vertices.max(0) - mesh.vertices.min(0), [1.0, 0.5, 0.0], atol=1e-6)
    np.testing.assert_allclose((mesh.vertices.max(0) + mesh.vertices.min(0)) / 2, 0.0, atol=1e-6)


def test_angle_weighted_normal_of_cube_corner_is_diagonal():
    # A cube corner (0,0,0) shared by 3 faces, 2 triangles each: angle weighting gives each face
    # equal weight (pi/2 split over its triangles), so the normal is -(1,1,1)/sqrt(3).
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [0, 1, 1]], float)
    f = np.array([[0, 2, 1], [0, 3, 2], [0, 1, 5], [0, 5, 4], [0, 4, 6], [0, 6, 3]])
    n = angle_weighted_normals(v, f)[0]
    np.testing.assert_allclose(n, -np.ones(3) / np.sqrt(3), atol=1e-6)


def test_a_few_degenerate_faces_are_dropped_with_warning():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 2, 2]], float)
    f = np.array([[0, 1, 2], [3, 3, 1]])
    with pytest.warns(UserWarning, match="dropped 1 degenerate"):
        mesh = make_mesh("m", v, f)
    assert mesh.face_count == 1


@pytest.mark.parametrize("vertices, faces, message", [
    (np.zeros((0, 3)), np.zeros((0, 3), int), "no vertices"),
    (np.array([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]]), np.array([[0, 1, 2]]), "NaN"),
    (np.eye(3), np.array([[0, 1, 7]]), "out of range"),
    (np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2]]), np.array([[0, 1, 2]]), "all faces are degenerate"),
    # Arrays of the wrong shape or kind were "no vertices"/"no triangle faces", or a ValueError
    (np.zeros((3, 2)), np.array([[0, 1, 2]]), r"vertices must be an \(N, 3\) array of positions, got shape \(3, 2\)"),
    (np.eye(4)[:, :3], np.array([[0, 1, 2, 3]]), r"faces must be an \(M, 3\) array .* got shape \(1, 4\)"),
    (np.eye(3), np.array([[0, 1, 1.5]]), "face indices must be integers, got float64 1.5"),
    (np.eye(3), np.array([[True, False, True]]), "face indices must be integers, got bool"),
    ([[0, 0, 0], [1, 0, 0, 3], [0, 1, 0]], [[0, 1, 2]], "numeric arrays of equal rows"),
    ([["a", "b", "c"]] * 3, [[0, 1, 2]], "numeric arrays"),
])
def test_bad_arrays_raise_one_clear_error(vertices, faces, message):
    with pytest.raises(ToolkitError, match=message):
        make_mesh("bad", vertices, faces)


def test_gltf_loads_through_open3d(tmp_path):
    import open3d as o3d

    box = o3d.geometry.TriangleMesh.create_box(2.0, 1.0, 1.0)
    path = tmp_path / "box.gltf"
    assert o3d.io.write_triangle_mesh(str(path), box)
    mesh = load_mesh(path)
    assert mesh.face_count == 12
    np.testing.assert_allclose(mesh.vertices.max(0) - mesh.vertices.min(0), [1.0, 0.5, 0.5], atol=1e-6)


def test_garbage_gltf_is_an_error_not_an_empty_mesh(tmp_path):
    path = tmp_path / "junk.glb"
    path.write_bytes(b"not a gltf file at all")
    with pytest.raises(ToolkitError, match="empty or cannot be read"):
        load_mesh(path)


def test_huge_mesh_is_refused(monkeypatch):
    import toolkit.limits

    monkeypatch.setattr(toolkit.limits, "MAX_FACES", 10)
    v = np.random.default_rng(0).uniform(size=(30, 3))
    with pytest.raises(ToolkitError, match="mesh too large"):
        make_mesh("big", v, np.arange(30).reshape(10, 3).repeat(2, axis=0)[:11] % 30)


def _sphere_arrays(radius: float, offset: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    from toolkit.mesh.procedural import uv_sphere

    vertices, faces = uv_sphere(24, 12)[:2]
    return np.asarray(vertices, np.float64) * radius + np.asarray(offset), np.asarray(faces)


def test_a_mesh_far_from_its_origin_keeps_its_shape():
    # A scan in geographic coordinates (5e6 m north, 0.1 m wide): cast to float32 before
    # centring, its positions rounded to 0.5 m and nearly every face became degenerate.
    from toolkit.mesh.core import input_positions, normalise

    near_v, faces = _sphere_arrays(0.1, (0.0, 0.0, 0.0))
    far_v, _ = _sphere_arrays(0.1, (512345.678, 5123456.789, 250.5))
    near, far = normalise(make_mesh("near", near_v, faces)), normalise(make_mesh("far", far_v, faces))
    assert far.face_count == near.face_count
    np.testing.assert_allclose(far.vertices, near.vertices, atol=1e-6)  # of the unit box
    np.testing.assert_allclose(input_positions(far, far.frame), far_v, rtol=0, atol=1e-6)  # metres: micrometres


def test_a_mesh_near_its_origin_keeps_its_float32_numbers():
    # Centring only where float32 would lose precision: catalogue meshes and their renders stay bit for bit.
    vertices, faces = _sphere_arrays(0.1, (0.3, 0.2, 0.1))
    mesh = make_mesh("near", vertices, faces)
    assert mesh.frame == (0.0, 0.0, 0.0, 1.0)
    assert np.array_equal(mesh.vertices, vertices.astype(np.float32))


def test_preprocess_writes_a_far_off_mesh_back_where_it_was(tmp_path):
    from toolkit.cli.main import main

    vertices, faces = _sphere_arrays(0.1, (512345.678, 5123456.789, 250.5))
    source, out = tmp_path / "far.obj", tmp_path / "out.ply"
    source.write_text("".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in vertices)
                      + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces))
    assert main(["preprocess", str(source), "-o", str(out), "--step", "decimate:ratio=0.9"]) == 0
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(out))
    written = ms.current_mesh().vertex_matrix()
    # The decimation moves vertices within the sphere's 0.2 m; float32 file coordinates were 0.5 m apart.
    np.testing.assert_allclose(written.min(0), vertices.min(0), rtol=0, atol=0.01)
    np.testing.assert_allclose(written.max(0), vertices.max(0), rtol=0, atol=0.01)


def test_a_utf16_obj_loads_as_its_text(tmp_path):
    # PowerShell's `>` writes UTF-16 with a byte-order mark: read as UTF-8 it had no faces.
    p = tmp_path / "powershell.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n", encoding="utf-16")
    mesh = load_mesh(p)
    assert (mesh.position_count, mesh.face_count) == (4, 4)


TETRA = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\n"
FACES = "f 1/1 3/3 2/2\nf 1/1 2/2 4/3\nf 1/1 4/3 3/3\nf 2/2 3/3 4/3\n"


def _library(tmp_path, mtl: str, obj: str, greys: dict[str, int]):
    import cv2

    for name, grey in greys.items():
        cv2.imwrite(str(tmp_path / name), np.full((8, 8, 3), grey, np.uint8))
    (tmp_path / "lib.mtl").write_text(mtl)
    (tmp_path / "m.obj").write_text("mtllib lib.mtl\n" + obj)
    return tmp_path / "m.obj"


def test_the_texture_is_the_one_of_the_material_the_faces_use(tmp_path, recwarn):
    # The library's first map_Kd was drawn whatever the faces used, and a texture of an unused
    # material had to exist ("texture 'gone.png' is missing").
    path = _library(tmp_path, "newmtl unused\nmap_Kd gone.png\nnewmtl skin\nmap_Kd skin.png\n",
                    TETRA + "usemtl skin\n" + FACES, {"skin.png": 90})
    mesh = load_mesh(path)
    assert mesh.texture is not None and (mesh.texture == 90).all()
    assert not recwarn.list


def test_several_textures_draw_the_most_faces_one_and_say_so(tmp_path):
    path = _library(tmp_path, "newmtl a\nmap_Kd a.png\nnewmtl b\nmap_Kd b.png\n",
                    TETRA + "usemtl a\nf 1/1 3/3 2/2\nusemtl b\nf 1/1 2/2 4/3\nf 1/1 4/3 3/3\nf 2/2 3/3 4/3\n",
                    {"a.png": 30, "b.png": 200})
    with pytest.warns(UserWarning, match=r"one texture per mesh: 'b.png' \(3 faces\) is drawn on every face, not 'a.png' \(1 faces\)"):
        mesh = load_mesh(path)
    assert (mesh.texture == 200).all()


def test_a_texture_without_coordinates_says_it_is_not_drawn(tmp_path):
    # It was left out silently: the render looked untextured with no word why.
    path = _library(tmp_path, "newmtl a\nmap_Kd a.png\n", TETRA + "usemtl a\nf 1/1 3/3 2/2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
                    {"a.png": 30})
    with pytest.warns(UserWarning, match=r"texture 'a.png' not drawn: 3 of 4 faces have no texture coordinates"):
        mesh = load_mesh(path)
    assert mesh.texture is None
