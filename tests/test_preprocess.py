"""Preprocessing: each operation against a stated tolerance, recipes, budget, cache, errors."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.errors import ToolkitError
from toolkit.mesh.catalog import get_mesh
from toolkit.mesh.core import make_mesh
from toolkit.preprocessing import quality
from toolkit.preprocessing.operations import Step, op_decimate, op_remesh, op_repair
from toolkit.preprocessing.recipes import budget_faces, parse_step, recipe_steps, run_steps


def test_remesh_reaches_target_edge_length_within_15_percent():
    out = op_remesh(get_mesh("bunny-2503"), {"edge": 0.02})
    assert abs(quality.mean_edge_length(out) - 0.02) / 0.02 < 0.15


def test_meshlib_remesh_reaches_the_edge_length_keeps_the_surface_and_thins_slivers():
    # method=meshlib: the fast path for million-face meshes (results/performance/remeshing.md).
    mesh = get_mesh("sphere-58082")
    out = op_remesh(mesh, {"edge": 0.01, "method": "meshlib", "drop_uvs": True})
    assert abs(quality.mean_edge_length(out) - 0.01) / 0.01 < 0.15
    assert quality.hausdorff_pct(mesh, out)[1] < 0.1
    slivers = [np.mean(quality.triangle_shapes(m)[0] < 30) for m in (mesh, out)]
    assert slivers[1] < slivers[0]
    with pytest.raises(ToolkitError, match="method='cgal'"):
        op_remesh(mesh, {"edge": 0.01, "method": "cgal", "drop_uvs": True})


@pytest.mark.parametrize("name, target", [("bunny", 5000), ("bunny10k", 3000), ("cow", 1500)])
def test_decimation_hits_face_count_within_2_percent(name, target):
    out = op_decimate(get_mesh(name), {"faces": target})
    assert abs(out.face_count - target) / target <= 0.02


def test_uvs_survive_decimation_of_textured_bunny():
    mesh = get_mesh("bunny10k")
    out = op_decimate(mesh, {"faces": 3000})
    assert out.uvs is not None and out.texture is not None
    assert 0.0 <= out.uvs.min() and out.uvs.max() <= 1.0
    # The texture still covers most of the same UV box (decimation did not collapse the atlas).
    assert np.ptp(out.uvs, axis=0).min() > 0.8 * np.ptp(mesh.uvs, axis=0).min()


@pytest.mark.parametrize("name, recipe, bound", [
    ("sphere-482", "lowpoly-fix", 2.0), ("cartoon-airplane", "lowpoly-fix", 2.0),
    ("bunny", "lod", 1.0), ("cow", "lod", 1.0),
])
def test_recipes_keep_shape_within_hausdorff_bound(name, recipe, bound):
    _, reports = run_steps(get_mesh(name), recipe_steps(recipe), use_cache=False)
    assert max(r.hausdorff_max_pct for r in reports) <= bound  # % of bounding-box diagonal


def test_lowpoly_fix_decides_per_region():
    # sphere-482 has no crease: all of it is subdivided. The cartoon airplane mixes boxes (creases
    # kept, crease-split normals) and round wheels (subdivided): both happen in one mesh.
    sphere_mesh, sphere = run_steps(get_mesh("sphere-482"), recipe_steps("lowpoly-fix"), use_cache=False)
    plane_mesh, plane = run_steps(get_mesh("cartoon-airplane"), recipe_steps("lowpoly-fix"), use_cache=False)
    assert "0% of vertices on creases" in sphere[-1].note and "subdivision x2" in sphere[-1].note
    assert sphere_mesh.vertex_count == sphere_mesh.position_count  # smooth: no split normals
    assert "subdivision x2" in plane[-1].note and plane_mesh.vertex_count > plane_mesh.position_count
    # Fewer faces than the dissertation's smooth variants (58,082 / 855,275 vertices).
    assert sphere[-1].vertices_after < 58082 and plane[-1].vertices_after < 855275


def test_repair_cleans_a_constructed_broken_mesh():
    # A unit tetrahedron with a duplicated vertex, a zero-area face and one flipped face.
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0, 0]], float)
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [4, 2, 3], [0, 1, 4]])  # last: zero area
    f[1] = f[1][::-1]  # flipped
    with pytest.warns(UserWarning):
        broken = make_mesh("broken", v, f)
    out = op_repair(broken, {})
    manifold, watertight = quality.topology(out)
    assert out.position_count == 4 and out.face_count == 4
    assert manifold and watertight
    # Coherent orientation: every edge is used once in each direction.
    edges = np.concatenate([out.faces[:, [0, 1]], out.faces[:, [1, 2]], out.faces[:, [2, 0]]])
    assert len({tuple(e) for e in edges}) == 12


def test_budget_picks_fewer_faces_for_a_smaller_object():
    mesh = get_mesh("bunny")
    near, _ = budget_faces(mesh, edge_px=4.0, distance=1.5)
    far, _ = budget_faces(mesh, edge_px=4.0, distance=6.0)
    assert far < near
    assert near / far == pytest.approx(16.0, rel=1e-3)  # faces scale with projected area


def test_same_input_and_steps_give_identical_output():
    steps = [Step("repair"), Step("decimate", {"ratio": 0.3})]
    a, _ = run_steps(get_mesh("cow"), steps, use_cache=False)
    b, _ = run_steps(get_mesh("cow"), steps, use_cache=False)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.faces, b.faces)


def test_cached_result_is_reused():
    steps = [Step("decimate", {"ratio": 0.5})]
    first, _ = run_steps(get_mesh("bone"), steps)
    second, reports = run_steps(get_mesh("bone"), steps)
    np.testing.assert_array_equal(first.faces, second.faces)
    assert reports[0].faces_after == first.face_count


@pytest.mark.parametrize("step, message", [
    ("nosuch", "unknown operation"), ("decimate:face=10", "unknown parameter 'face'"),
    ("decimate:faces=10", "cannot keep a shape"), ("remesh:edge=2", "outside"),
    ("decimate:faces=abc", r"faces='abc': expected a whole number > 0"), ("budget:mode=always", "not one of ceiling, match"),
    # Values checked with the names, before any work: each was a traceback, a silent no-op or a misleading message.
    ("budget:edge_px=0", r"edge_px=0: expected a number > 0"),  # ZeroDivisionError
    ("smooth:steps=-1", r"steps=-1: expected a whole number >= 0"),  # ran, changing nothing
    ("decimate:ratio=2", r"ratio=2: expected a ratio in \(0, 1\)"),  # "target 11608 faces is not below"
    ("normals:crease=200", r"crease=200: expected degrees in 0..180"),  # every edge smooth, silently
    ("subdivide:iterations=true", r"iterations=True: expected a whole number >= 0"),  # one iteration
])
def test_bad_steps_name_the_problem(step, message):
    with pytest.raises(ToolkitError, match=message):
        run_steps(get_mesh("cow"), [parse_step(step)], use_cache=False)


def test_steps_that_cannot_keep_uvs_refuse():
    with pytest.raises(ToolkitError, match="cannot keep texture coordinates"):
        run_steps(get_mesh("bunny10k"), [Step("subdivide", {"scheme": "loop"})], use_cache=False)


def test_cli_preprocess_and_compare_write_their_outputs(tmp_path, capsys):
    import cv2

    from toolkit.cli.main import main

    out = tmp_path / "cow.ply"
    assert main(["preprocess", "cow", str(out), "--step", "decimate:ratio=0.5"]) == 0
    assert "| decimate |" in capsys.readouterr().out and out.is_file()
    also = tmp_path / "cow-o.ply"  # -o, as every other command takes its output, writes the same mesh
    assert main(["preprocess", "cow", "-o", str(also), "--step", "decimate:ratio=0.5"]) == 0
    assert f"{also}:" in capsys.readouterr().out and also.read_bytes() == out.read_bytes()
    assert main(["compare", "sphere-482", "--recipe", "lowpoly-fix", "--truth", "sphere-58082", "-o", str(tmp_path / "cmp"),
                 "--width", "128", "--height", "96", "--frames", "2"]) == 0
    table = (tmp_path / "cmp" / "compare.md").read_text()
    assert "| lowpoly_shading |" in table and "edge F1" in table and "SSIM" in table
    assert cv2.imread(str(tmp_path / "cmp" / "sheet.png")).shape == (96, 256, 3)


def test_remesh_in_pixels_and_budget_match_reach_the_screen_edge_length():
    from toolkit.camera import px_per_unit

    plane = get_mesh("cartoon-airplane")
    out = op_remesh(plane, {"edge_px": 12.0})
    assert abs(quality.mean_edge_length(out) * px_per_unit() - 12.0) / 12.0 < 0.15
    coarse = op_decimate(get_mesh("bunny"), {"faces": 2000})
    kept, _ = run_steps(coarse, [Step("budget", {"edge_px": 8.0})], use_cache=False)
    matched, reports = run_steps(coarse, [Step("budget", {"edge_px": 8.0, "mode": "match"})], use_cache=False)
    target, _ = budget_faces(coarse, edge_px=8.0)
    assert kept.face_count == 2000  # ceiling: a coarse mesh is left alone
    assert abs(matched.face_count - target) / target < 0.3 and "remesh to 8-px edges" in reports[-1].note


def test_decimation_keeps_thin_parts_of_a_subdivided_flat_mesh():
    # fast-simplification collapsed parts of the 855k airplane (Hausdorff 26.5% of the diagonal at
    # 68k faces); the default topology-preserving quadric keeps them. The 2k-face airplane midpoint-
    # subdivided twice (32k faces, the same parts) shows it in a test's time: measured Hausdorff
    # max 0.58% (quality) against 1.33% (fast) at 1,500 faces.
    from toolkit.preprocessing.operations import op_subdivide
    from toolkit.preprocessing.quality import hausdorff_pct

    dense = op_subdivide(get_mesh("cartoon-airplane"), {"scheme": "midpoint", "iterations": 2})
    kept = op_decimate(dense, {"faces": 1500})
    fast = op_decimate(dense, {"faces": 1500, "method": "fast"})
    assert hausdorff_pct(dense, kept)[1] < 1.0
    assert hausdorff_pct(dense, kept)[1] < hausdorff_pct(dense, fast)[1]


def test_unique_positions_equals_numpy_unique_rows():
    # The lexsort weld behind position counts, same_surface, topology and the edge tables.
    from toolkit.mesh.core import unique_positions

    rng = np.random.default_rng(4)
    points = rng.integers(-3, 4, (5000, 3)).astype(np.float32) / 2  # many repeats
    rows, inverse = unique_positions(points)
    expect, expect_inverse = np.unique(points, axis=0, return_inverse=True)
    assert np.array_equal(rows, expect) and np.array_equal(inverse, expect_inverse.reshape(-1))
    assert len(unique_positions(np.array([[0.0, -0.0, 1.0], [0.0, 0.0, 1.0]], np.float32))[0]) == 1


def test_a_step_that_keeps_the_triangles_reports_without_measuring_again(monkeypatch):
    # lowpoly-fix on the 1.7M-face airplane: the normals step (positions kept) re-sampled the
    # Hausdorff distance and re-ran the topology and shape measures, a third of the step.
    from toolkit.preprocessing import recipes

    mesh = get_mesh("cow")
    repair, normals = Step("repair"), Step("normals", {"crease": 40.0})
    before, (first,) = run_steps(mesh, [repair], use_cache=False)
    after = recipes._apply(normals, before)
    assert after.vertex_count > before.vertex_count  # crease splits: the same triangles, more vertices

    def refuse(*args, **kwargs):
        raise AssertionError("measured again")

    for name in ("hausdorff_pct", "topology", "triangle_shapes"):
        monkeypatch.setattr(quality, name, refuse)
    report = recipes._report(normals, before, after, mesh, 0.1, "", first)
    assert (report.op, report.vertices_after, report.faces_after) == ("normals", after.position_count, after.face_count)
    for key in ("hausdorff_mean_pct", "hausdorff_max_pct", "min_angle_deg", "p5_angle_deg", "mean_aspect",
                "manifold", "watertight"):
        assert getattr(report, key) == getattr(first, key), key
