"""Geometric line truth: two independent computations agree, creases come from the geometry
(not the vertex normals), intersections of parts are lines, the frame border is not."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from toolkit.camera import Camera
from toolkit.evaluation import linetruth as lt
from toolkit.evaluation import metrics as ev
from toolkit.mesh.catalog import ENTRIES, get_mesh
from toolkit.mesh.core import make_mesh, normalise


def _both(renderer, mesh, camera, crease_angle=60.0):
    gpu = renderer.upload(mesh)
    gb = renderer.gbuffer(gpu, camera)
    image = lt.image_lines(gb.face_id, gb.depth, mesh, camera, crease_angle=crease_angle,
                           pixel_angle=camera.pixel_angle(renderer.height))
    segments, is_crease = lt.feature_edges(mesh, camera.eye(), crease_angle=crease_angle)
    obj = renderer.visible_edges(gpu, camera, segments)
    crease_only = renderer.visible_edges(gpu, camera, segments[is_crease])
    gpu.release()
    return image, obj, crease_only, gb


@pytest.fixture(scope="module")
def full_renderer(ctx):
    from toolkit.rendering.renderer import Renderer

    return Renderer(ctx, 1024, 768)


@pytest.mark.parametrize("name", list(ENTRIES))
def test_image_and_object_space_truth_agree_on_every_catalogue_mesh(gl, full_renderer, name):
    # The bar: F1 >= 0.97 at 1024x768, default view, 2-px tolerance (the evaluation's).
    acc = lt.agreement(full_renderer, get_mesh(name), Camera())
    assert acc["f1"] >= 0.97 and acc["image_px"] > 1000, acc


def octahedron() -> tuple[np.ndarray, np.ndarray]:
    v = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    f = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    return v, f


def test_shared_vertex_octahedron_has_crease_lines(gl, small_renderer):
    # Shared vertices give smooth interpolated normals, so the old buffer truth found no crease.
    # Its faces meet at 109.5 degrees (normals 70.5 apart > 60): every visible edge is a line.
    mesh = normalise(make_mesh("octahedron", *octahedron()))
    image, obj, crease_only, _ = _both(small_renderer, mesh, Camera(yaw=20, pitch=25))
    assert image.crease.sum() >= 40  # interior edges at 160x120, several 20-px edges
    assert ev.edge_accuracy(crease_only, image.crease, tolerance=2.0)["recall"] >= 0.9
    assert ev.edge_accuracy(obj, image.lines, tolerance=2.0)["f1"] >= 0.95


def test_flat_dihedral_below_the_crease_angle_is_no_line(gl, small_renderer):
    # The same octahedron with a crease angle of 80 degrees: 70.5 < 80, no crease anywhere.
    mesh = normalise(make_mesh("octahedron", *octahedron()))
    image, _, crease_only, _ = _both(small_renderer, mesh, Camera(yaw=20, pitch=25), crease_angle=80.0)
    assert image.crease.sum() == 0 and crease_only.sum() == 0


def box(centre, size) -> tuple[np.ndarray, np.ndarray]:
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    v = np.asarray(centre) + corners * np.asarray(size) / 2
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return v, f


def test_parts_crossing_each_other_draw_their_intersection(gl, small_renderer):
    # A plank through a block (a wing through a fuselage): where they cross is a line that no
    # edge of either part carries; both computations must find it.
    v1, f1 = box((0, 0, 0), (0.6, 0.4, 0.4))
    v2, f2 = box((0, 0.05, 0), (1.2, 0.06, 0.25))
    mesh = normalise(make_mesh("crossing", np.vstack([v1, v2]), np.vstack([f1, f2 + 8])))
    table = lt.edge_table(mesh)
    assert table.component.max() == 1 and len(table.intersections) >= 4
    image, obj, _, _ = _both(small_renderer, mesh, Camera(yaw=30, pitch=30))
    assert ev.edge_accuracy(obj, image.lines, tolerance=2.0)["f1"] >= 0.95


def test_intersections_of_parts_with_near_misses_raise_no_numpy_warning():
    # The ink look's still-life scene (an airplane, a sphere and a bone touching): candidate face
    # pairs that do not cross made non-finite cut points and an "invalid value encountered in
    # subtract" line in every run of the cell.
    import warnings

    from toolkit.mesh.core import merge_placed
    from toolkit.mesh.edges import weld
    from toolkit.rendering.scene import load_scene
    scene = Path(__file__).resolve().parents[1] / "meshes" / "scene_ink_still_life.toml"
    placements, _ = load_scene(scene)
    mesh = merge_placed("still life", [get_mesh(p.mesh) for p in placements], [p.model for p in placements])
    positions, faces = weld(mesh)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        segments = lt.intersection_segments(positions[faces].astype(np.float64),
                                            lt._components(faces, len(positions)))
    assert np.isfinite(segments).all()


def test_frame_border_is_not_a_contour(gl, small_renderer):
    # From inside the bounding sphere distance the sphere fills the frame: no true line at all
    # may lie on the frame's border rows and columns.
    image, obj, _, gb = _both(small_renderer, get_mesh("sphere-58082"), Camera(distance=0.75))
    border = np.zeros(gb.mask.shape, bool)
    border[[0, -1], :] = border[:, [0, -1]] = True
    assert gb.mask[border].all()
    assert not image.lines[border].any() and not obj[border].any()


def test_orientation_flip_is_not_a_crease():
    # One face of the octahedron wound the other way: the dihedral angle is unchanged.
    v, f = octahedron()
    f = f.copy()
    f[0] = f[0][::-1]
    mesh = make_mesh("flipped", v, f)
    table = lt.edge_table(mesh)
    assert table.flipped.sum() == 3  # the flipped face's three edges
    _, is_crease = lt.feature_edges(mesh, np.array([5.0, 4.0, 3.0]), crease_angle=80.0)
    assert not is_crease.any()


def test_where_parts_cross_is_kept_in_the_cache_by_the_mesh(tmp_path, monkeypatch):
    # Bamboo's 448 parts took 5.3 s of each process's first metric call to intersect; the
    # segments are now read back from the cache: none computed the second time, the same ones,
    # and computed again for moved geometry.
    monkeypatch.setenv("SUMIE_CACHE", str(tmp_path))
    real, calls = lt.intersection_segments, []
    monkeypatch.setattr(lt, "intersection_segments", lambda *a: calls.append(1) or real(*a))
    mesh = get_mesh("cartoon-airplane")  # 11 parts: wings through the fuselage
    first = lt._build_edge_table(mesh, mesh.content_hash()).intersections
    again = lt._build_edge_table(mesh, mesh.content_hash()).intersections
    assert len(calls) == 1 and len(first) > 100 and np.array_equal(first, again)
    moved = make_mesh("moved", mesh.vertices * np.float32(1.01), mesh.faces)
    lt._build_edge_table(moved, moved.content_hash())
    assert len(calls) == 2


def _image_lines_per_pixel(face_id, depth, mesh, camera, *, crease_angle, pixel_angle, depth_jump=lt.DEPTH_JUMP):
    """image_lines' rules (its docstring) pixel by pixel in float64: the vectorised version's check."""
    table = lt.edge_table(mesh)
    normals, to_eye = table.normals, camera.eye()[None, :] - table.centroids
    towards = np.einsum("ij,ij->i", normals, to_eye)
    facing = (towards > 0).tolist()
    nz = np.clip(np.abs(towards) / np.linalg.norm(to_eye, axis=1), 0.1, 1.0)
    tan = (np.sqrt(1.0 - nz * nz) / nz).tolist()
    f0, f1, flipped = table.manifold_pairs
    turn = ((towards[f0] > 0) != (towards[f1] > 0)) ^ flipped  # edges whose two faces turn apart
    folds = set(f0[turn].tolist()) | set(f1[turn].tolist())
    adjacent = set(table.adjacent.tolist())
    n_view, component = (normals @ camera.view()[:3, :3].T).tolist(), table.component.tolist()
    limit, m = np.cos(np.radians(crease_angle)), len(mesh.faces)
    ids, d = face_id.tolist(), depth.astype(np.float64).tolist()
    height, width = face_id.shape
    contour, crease = np.zeros(face_id.shape, bool), np.zeros(face_id.shape, bool)
    for y in range(height):
        for x in range(width):
            fp = ids[y][x]
            if fp < 0:
                continue
            dp = d[y][x]
            slope = 2.0 * dp * pixel_angle * tan[fp]
            for dy, dx in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                qy, qx = y + dy, x + dx
                if not (0 <= qy < height and 0 <= qx < width):
                    continue
                fq = ids[qy][qx]
                if fq < 0 or d[qy][qx] > dp * (1 + depth_jump) + slope:
                    contour[y, x] = True
                    continue
                if abs(d[qy][qx] - dp) > dp * depth_jump + slope or fq == fp:
                    continue
                hidden_fold = fp in folds and min(fp, fq) * m + max(fp, fq) not in adjacent
                if facing[fp] and (not facing[fq] or hidden_fold):
                    contour[y, x] = True
                if dy + dx == 1 and (np.dot(n_view[fp], n_view[fq]) < limit or component[fp] != component[fq]):
                    crease[y, x] = True
    return contour, crease & ~contour


@pytest.mark.parametrize("name, camera", [("bunny", Camera()), ("cow", Camera(yaw=100.0, pitch=29.0)),
                                          ("cartoon-airplane", Camera(yaw=-40.0, pitch=40.0)),
                                          ("bamboo", Camera(distance=0.9))])
def test_image_lines_follow_their_rules_pixel_by_pixel(gl, small_renderer, name, camera):
    # The vectorised line truth (float32 depth arithmetic, four shifted views, face rules on
    # face changes alone) marks exactly the pixels its rules, applied one pixel at a time in
    # float64, mark; tolerance: 0.2% of the line pixels, for depth comparisons that fall within
    # float32 rounding of their threshold.
    mesh = get_mesh(name)
    gpu = small_renderer.upload(mesh)
    gb = small_renderer.gbuffer(gpu, camera)
    gpu.release()
    kw = dict(crease_angle=60.0, pixel_angle=camera.pixel_angle(small_renderer.height))
    fast = lt.image_lines(gb.face_id, gb.depth, mesh, camera, **kw)
    contour, crease = _image_lines_per_pixel(gb.face_id, gb.depth, mesh, camera, **kw)
    assert contour.sum() > 50
    for got, want in ((fast.contour, contour), (fast.crease, crease)):
        assert (got != want).sum() <= 0.002 * max(want.sum(), 1), (name, int((got != want).sum()), int(want.sum()))
