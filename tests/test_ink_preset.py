"""The ink preset (issue 13): contour strokes, washes, paper, framing; the faithful preset unchanged."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from toolkit.camera import UNIT_RADIUS, Camera, Light, framed
from toolkit.errors import ToolkitError
from toolkit.mesh.catalog import get_mesh
from toolkit.rendering.contours import chains, edge_graph, line_edges
from toolkit.rendering.paths import StrokeStyle, stroke_vertices
from toolkit.rendering.presets import PRESETS, preset_style
from toolkit.rendering.renderer import Renderer
from toolkit.rendering.style import Style

INK = preset_style("ink")


@pytest.fixture(scope="module")
def renderers(ctx):
    made = {size: Renderer(ctx, *size) for size in ((320, 240), (640, 480))}
    yield made
    for r in made.values():
        r.release()


def ink_camera(gpu, style: Style = INK) -> Camera:
    return framed(Camera(), gpu.radius, style.frame_fill)


def test_faithful_preset_is_the_dissertation_defaults():
    assert preset_style("faithful") == Style()
    with pytest.raises(ToolkitError, match="unknown preset"):
        preset_style("watercolour")


def _chain_list(ends: np.ndarray) -> list[np.ndarray]:
    ids, chain = chains(ends)
    return np.split(ids, np.flatnonzero(np.diff(chain)) + 1)


def test_chains_link_edges_into_paths_and_loops():
    # a path 0-1-2-3, a loop 4-5-6 and a junction at 7 with three arms
    ends = np.array([[0, 1], [2, 1], [2, 3], [4, 5], [5, 6], [6, 4], [7, 8], [7, 9], [7, 10]])
    found = sorted(sorted(c.tolist()) for c in _chain_list(ends))
    assert [0, 1, 2, 3] in found
    assert [4, 4, 5, 6] in found  # a loop closes on its first id
    assert sum(1 for c in found if 7 in c) == 3  # a junction ends three chains
    assert sum(len(c) - 1 for c in found) == len(ends)  # every edge in exactly one chain
    # The order the pointer-jumping linker must keep (it replaced a walk along the edges): open
    # chains from the end met first in id order, then loops from the smaller end of their lowest edge.
    assert [c.tolist() for c in _chain_list(ends)] == [[0, 1, 2, 3], [7, 8], [7, 9], [7, 10], [4, 5, 6, 4]]
    ids, chain = chains(np.array([[3, 9], [9, 5], [5, 3], [1, 2]]))  # a loop given before a path
    assert ids.tolist() == [1, 2, 3, 9, 5, 3] and chain.tolist() == [0, 0, 1, 1, 1, 1]


def test_chains_of_every_length_come_out_whole_in_walking_order():
    # The pointer jumping stops once a doubling brings no half-edge to its path's end, and the
    # loops' lowest-edge search once nothing lowers: paths and loops of lengths around powers of
    # two, edges shuffled and turned at random, must still come out as whole walks.
    rng = np.random.default_rng(17)
    path_lengths, loop_lengths = [1, 2, 3, 4, 5, 8, 9, 16, 17, 33, 100, 257], [3, 4, 5, 8, 9, 31, 64, 65, 130]
    walks, ends, start = [], [], 0
    for length, closed in [(n, False) for n in path_lengths] + [(n, True) for n in loop_lengths]:
        ids = rng.permutation(np.arange(start, start + length + (0 if closed else 1)))
        start += len(ids)
        walk = np.r_[ids, ids[:1]] if closed else ids
        walks.append((walk.tolist(), closed))
        ends += [[a, b] if rng.random() < 0.5 else [b, a] for a, b in zip(walk[:-1], walk[1:])]
    ends = np.array(ends)[rng.permutation(len(ends))]
    found = _chain_list(ends)
    assert len(found) == len(walks) and sum(len(c) - 1 for c in found) == len(ends)
    assert [c[0] == c[-1] for c in found] == [False] * len(path_lengths) + [True] * len(loop_lengths)
    for chain in found:
        walk, closed = next(w for w in walks if chain[1] in w[0])
        if closed:  # the same cycle, from some point, one way or the other
            cycle = walk[:-1]
            k = cycle.index(chain[0])
            assert chain[:-1].tolist() in (cycle[k:] + cycle[:k], (cycle[k::-1] + cycle[:k:-1]))
        else:
            assert chain.tolist() in (walk, walk[::-1])


def test_contour_edges_of_a_sphere_form_one_closed_silhouette():
    graph = edge_graph(get_mesh("sphere-482"))
    edges = line_edges(graph, np.array([0.0, 0.0, 5.0]), crease_angle=60.0)
    loops = _chain_list(graph.ends[edges])
    longest = max(loops, key=len)
    assert longest[0] == longest[-1]  # closed
    assert len(longest) - 1 >= 0.9 * len(edges)  # the silhouette is (nearly) all of it


def test_facing_from_precomputed_offsets_is_the_per_face_difference():
    # line_edges tests n . e > n . c (one matrix-vector product a frame) instead of n . (e - c):
    # the same faces on axis-aligned and random views, near and far.
    rng = np.random.default_rng(3)
    for name in ("sphere-482", "bunny-2503", "cartoon-airplane", "bamboo", "bone"):
        graph = edge_graph(get_mesh(name))
        for yaw, pitch, distance in [(0, 0, 3.0), (90, 0, 1.0), (0, 90, 3.0), (45, 30, 1.5),
                                     *((rng.uniform(0, 360), rng.uniform(-80, 80), 2.0) for _ in range(8))]:
            eye = np.asarray(Camera(yaw=yaw, pitch=pitch, distance=distance).eye(), float)
            direct = np.einsum("ij,ij->i", graph.face_normals, eye - graph.centroids) > 0
            assert np.array_equal(graph.face_normals @ eye > graph.face_offsets, direct)


def _circle(radius: float, spacing: float):
    from toolkit.rendering.paths import Polylines

    n = int(2 * np.pi * radius / spacing)
    a = np.linspace(0, 2 * np.pi, n)
    p = np.c_[radius * np.cos(a), radius * np.sin(a)] + 200.0
    ones = np.ones(n)
    return Polylines(p, p, ones, 4.0 * ones, ones, np.zeros(n, int))


def test_polyline_smoothing_and_lengths_equal_their_definitions_exactly():
    # _smooth averages each inner point with its neighbours by slices, vector_lengths takes vector
    # lengths by explicit products: the values of the per-point gather and np.linalg.norm,
    # bit for bit (stroke vertices did not move).
    from toolkit.mesh.core import vector_lengths
    from toolkit.rendering.paths import _smooth, _starts

    rng = np.random.default_rng(12)
    line = np.repeat(np.arange(40), rng.integers(1, 9, 40))
    points = rng.normal(size=(len(line), 2)) * 300
    first = _starts(line)
    inner = np.flatnonzero(~(first | np.roll(first, -1)))
    expected = points
    for _ in range(2):
        step = expected.copy()
        step[inner] = (expected[inner - 1] + 2 * expected[inner] + expected[inner + 1]) / 4
        expected = step
    assert np.array_equal(_smooth(points, line), expected)
    assert np.array_equal(vector_lengths(points), np.linalg.norm(points, axis=1))
    normals = rng.normal(size=(4, 50, 3))  # curved_edges' (4, K, 3) normals, the line truth's (M, 3)
    assert np.array_equal(vector_lengths(normals), np.linalg.norm(normals, axis=2))


def test_row_gathers_and_rowwise_ops_equal_numpy_indexing_and_broadcasting_exactly():
    # The stroke geometry gathers (N, 2)/(N, 3) rows by np.take and scales rows component by
    # component (NumPy's fancy indexing and broadcasting over short rows loop row by row): the
    # same values, bit for bit, negative indices, empty and 2-D selections and 3-D arrays included.
    from toolkit.mesh.core import rows, rowwise

    rng = np.random.default_rng(5)
    for shape in ((300, 2), (300, 3), (4, 300, 3)):
        v = rng.normal(size=shape) * 10.0 ** rng.integers(-3, 4, size=shape)
        s = rng.normal(size=shape[:-1])
        assert np.array_equal(rowwise(np.divide, v, s), v / s[..., None])
        assert np.array_equal(rowwise(np.multiply, v, s), v * s[..., None])
        index = rng.integers(-shape[0], shape[0], 500)
        assert np.array_equal(rows(v, index), v[index])
        assert rows(v, np.zeros(0, int)).shape == v[np.zeros(0, int)].shape
        pairs = rng.integers(0, shape[0], (50, 2))  # (K, 2) ids of (P, 3) rows: segments' ends
        assert np.array_equal(rows(v, pairs), v[pairs])


def test_edge_graph_normals_and_centroids_equal_their_definitions_exactly():
    # Built by np.take, component-wise scaling and bincount (2x faster on the 855k airplane):
    # np.add.at's area-weighted sums, np.linalg.norm's normalisation and the corner mean, bit for bit.
    from toolkit.mesh.core import face_normals

    for name in ("sphere-482", "cartoon-airplane", "bone"):
        mesh = get_mesh(name)
        graph = edge_graph(mesh)
        positions, corners = graph.positions, graph.corners
        tri = positions[corners]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        normals = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
        assert np.array_equal(graph.face_normals, normals)
        areas = np.linalg.norm(n, axis=1)
        summed = np.zeros_like(positions)
        for k in range(3):
            np.add.at(summed, corners[:, k], normals * areas[:, None])
        summed /= np.maximum(np.linalg.norm(summed, axis=1, keepdims=True), 1e-12)
        assert np.array_equal(graph.normals, summed)
        assert np.array_equal(graph.centroids, tri.mean(axis=1))
        vertex_tri = mesh.vertices[mesh.faces].astype(np.float64)
        n = np.cross(vertex_tri[:, 1] - vertex_tri[:, 0], vertex_tri[:, 2] - vertex_tri[:, 0])
        assert np.array_equal(face_normals(mesh.vertices, mesh.faces),
                              n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30))


def test_dense_strokes_are_tessellated_every_step_on_the_same_outline():
    # The 855k airplane's contour points lie 0.05 px apart: 87k stroke triangles (path.frag 42 ms
    # a frame) for the pixels that 20k cover at half-pixel steps and 7k at 2 px steps. Points
    # closer than the step along a stroke are skipped: 2 px at 768 rows, the same share of a
    # smaller frame down to half a pixel.
    from toolkit.rendering.paths import VERTEX_FLOATS, _spaced, _triangles, tessellation_step

    s = np.array([0.0, 0.1, 0.3, 0.55, 0.6, 1.2, 1.25, 0.0, 0.2])  # two polylines
    first = np.array([1, 0, 0, 0, 0, 0, 0, 1, 0], bool)
    assert _spaced(s, first, 0.5).tolist() == [0, 3, 5, 6, 7, 8]  # ends, and one per half pixel
    assert [tessellation_step(scale) for scale in (0.125, 0.5, 1.0, 2.8)] == [0.5, 1.0, 2.0, 2.0]
    dense, sparse = _triangles(_circle(50.0, 0.05), 0.0, 1.0), _triangles(_circle(50.0, tessellation_step(1.0)), 0.0, 1.0)
    assert len(dense[0]) <= 1.05 * len(sparse[0]) and len(dense[0]) < len(_circle(50.0, 0.05).line) / 4
    for vertices, _ in (dense, sparse):
        v = vertices.reshape(-1, 2, VERTEX_FLOATS)
        radii = np.linalg.norm(v[:, :, :2] - 200.0, axis=2)  # the left and right outlines
        half = 0.5 * 4.0 + 0.75
        assert np.allclose(np.sort(radii[1:-1], axis=1), [50.0 - half, 50.0 + half], atol=0.01)
        assert v[-1, 0, 6] == pytest.approx(2 * np.pi * 50.0 / 48.0, rel=1e-3)  # brush u: the whole arc


def test_stroke_width_scales_with_the_output_height(renderers):
    gpu = renderers[(320, 240)].upload(get_mesh("bunny-2503"))
    shape = StrokeStyle(INK.line_width, INK.taper, INK.pressure, INK.stroke_jitter, INK.stroke_length,
                        INK.stroke_gaps, INK.atmosphere, INK.crease_angle)
    cam = ink_camera(gpu)
    widths = {}
    for h in (240, 480, 2160):
        w = h * 4 // 3
        v, _ = stroke_vertices(gpu.edge_graph, np.eye(4), cam.view(), cam.projection(w / h), (w, h),
                               np.array([0.0, 0.6, 0.8]), shape)
        widths[h] = float(np.median(v[:, 8]))
    assert widths[480] / widths[240] == pytest.approx(2.0, rel=0.05)
    assert widths[2160] / widths[240] == pytest.approx(9.0, rel=0.05)  # a 4K frame is not hairlines
    gpu.release()


def _stroke_width_px(image: np.ndarray) -> float:
    """Median width of dark ink: 2 x distance to paper on its skeleton (skimage), pixels."""
    from skimage import morphology

    dark = image.mean(axis=2) < 0.55 * np.median(image.mean(axis=2))
    width = 2 * ndimage.distance_transform_edt(dark)
    return float(np.median(width[morphology.skeletonize(dark)]))


def test_drawn_strokes_widen_with_the_frame(renderers):
    lines = INK.updated(washes=False, interior=False, bleed=0.0, dry_brush=0.0, paper_age=0.0, granulation=0.0)
    widths = []
    for _, r in sorted(renderers.items()):
        gpu = r.upload(get_mesh("sphere-482"))
        widths.append(_stroke_width_px(r.render(gpu, lines, ink_camera(gpu, lines))))
        gpu.release()
    assert widths[1] / widths[0] == pytest.approx(2.0, rel=0.25)


def _torus():
    import open3d as o3d

    import toolkit

    return toolkit.as_mesh(o3d.geometry.TriangleMesh.create_torus(torus_radius=1.0, tube_radius=0.35))


@pytest.mark.parametrize("make", [lambda: get_mesh("bunny"), _torus], ids=["bunny", "torus"])
def test_no_ink_outside_the_object_mask_plus_stroke_and_bleed(renderers, make):
    # The torus is where a new user found a stray 99-px line on the paper (issue 13).
    r = renderers[(320, 240)]
    gpu = r.upload(make())
    cam = ink_camera(gpu)
    image = r.render(gpu, INK, cam).astype(int)
    away = np.eye(4)
    away[0, 3] = 500.0  # the object far outside the frame: the paper alone
    paper = r.render(gpu, INK, cam, model=away).astype(int)
    mask = r.gbuffer(gpu, cam).mask
    reach = int(np.ceil(INK.line_width * 240 / 768 * 1.35 / 2 + 2 * INK.bleed)) + 2
    outside = ~ndimage.binary_dilation(mask, iterations=reach)
    assert outside.mean() > 0.5
    assert np.abs(image - paper)[outside].max() <= 2  # 8-bit rounding only
    inside = ndimage.binary_erosion(mask, iterations=2)
    assert np.abs(image - paper)[inside].mean() > 10  # and the object is inked
    gpu.release()


@pytest.mark.parametrize("key,off", [("contour_strokes", False), ("washes", False), ("wet_edge", 0.0),
                                     ("turbulence", 0.0), ("dry_brush", 0.0), ("stroke_gaps", 1.0),
                                     ("stroke_jitter", 0.0), ("paper_tone", "white"), ("paper_age", 0.0),
                                     ("ink_max", 1.0), ("atmosphere", 0.0), ("granulation", 0.0)])
def test_each_part_of_the_ink_look_is_switchable(renderers, key, off):
    r = renderers[(640, 480)]
    gpu = r.upload(get_mesh("bunny-2503"))
    cam = ink_camera(gpu)
    base = INK.updated(stroke_length=40.0)  # short strokes: lifts on every contour, so gaps show
    a = r.render(gpu, base, cam).astype(float)
    b = r.render(gpu, base.updated(**{key: off}), cam).astype(float)
    gpu.release()
    assert np.abs(a - b).mean() > 0.05, f"{key} changed nothing"


def test_ink_renders_are_deterministic(renderers):
    r = renderers[(320, 240)]
    gpu = r.upload(get_mesh("cow"))
    cam = ink_camera(gpu)
    assert np.array_equal(r.render(gpu, INK, cam), r.render(gpu, INK, cam))
    gpu.release()


def test_framing_leaves_paper_and_never_crops(renderers):
    r = renderers[(320, 240)]
    for name in ("bunny", "cartoon-airplane", "bamboo"):
        gpu = r.upload(get_mesh(name))
        for yaw in (0.0, 90.0, 200.0):
            mask = r.gbuffer(gpu, framed(Camera(yaw=yaw), gpu.radius, INK.frame_fill)).mask
            rows, cols = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
            assert rows[0] > 0 and rows[-1] < 239 and cols[0] > 0 and cols[-1] < 319  # not cropped
            assert (rows[-1] - rows[0]) / 240 <= INK.frame_fill + 0.02  # paper left around it
            assert mask.mean() < 0.5
        gpu.release()
    assert framed(Camera(), UNIT_RADIUS, 0.5).distance > Camera().distance
    assert framed(Camera(yaw=10.0, distance=2.5), UNIT_RADIUS, 0.0) == Camera(yaw=10.0, distance=2.5)  # frame_fill 0: the view's own


def test_every_preset_key_is_a_style_key():
    for name, values in PRESETS.items():
        preset_style(name)  # validates every value against its range
        assert set(values) <= set(Style.__dataclass_fields__)


def test_strokes_hide_behind_nearer_surfaces(renderers):
    # Two spheres, one in front of the other: the far one's silhouette behind the near one is not drawn.
    from toolkit.rendering.renderer import SceneObject
    from toolkit.rendering.scene import model_matrix

    r = renderers[(320, 240)]
    gpu = r.upload(get_mesh("sphere-482"))
    lines = INK.updated(washes=False, interior=False, bleed=0.0, paper_age=0.0, granulation=0.0, stroke_gaps=0.0,
                        dry_brush=0.0, atmosphere=0.0)
    cam = Camera(yaw=0.0, pitch=0.0, distance=3.0)
    near = SceneObject(gpu, lines, model_matrix((0.0, 0.0, 0.8), 0.0, 0.8))
    far = SceneObject(gpu, lines, model_matrix((0.0, 0.0, -0.8), 0.0, 0.8))
    r.draw_scene([near, far], cam, Light(), lines)
    both = r.read().mean(axis=2)
    r.draw_scene([near], cam, Light(), lines)
    alone = r.read().mean(axis=2)
    gpu.release()
    centre = np.zeros_like(both, bool)
    centre[95:145, 135:185] = True  # well inside the near sphere's disc, where the far silhouette would pass
    assert np.abs(both - alone)[centre].max() <= 2


def test_bamboo_leaves_are_thin_parts_and_closed_or_tubular_meshes_have_none():
    from toolkit.rendering.thinparts import find_thin_parts

    bamboo = find_thin_parts(edge_graph(get_mesh("bamboo")))
    assert len(bamboo.spines) == 403  # the procedural plant has 403 leaves, each found
    assert 0.3 < bamboo.faces.mean() < 0.8   # leaves, not the culms (tubes: short rims for their area)
    widths = 2 * np.linalg.norm(bamboo.sides, axis=2)
    lengths = np.linalg.norm(np.diff(bamboo.spines, axis=1), axis=2).sum(axis=1)
    assert np.median(lengths / widths.max(axis=1)) > 3  # spines run along the leaves, not across
    for name in ("bunny", "cow", "cartoon-airplane", "sphere-482"):
        assert not find_thin_parts(edge_graph(get_mesh(name))).faces.any(), name


def test_smooth_contour_edges_follow_the_round_surface_not_the_polygon():
    from toolkit.rendering.contours import CURVE_SAMPLES, curved_edges

    graph = edge_graph(get_mesh("sphere-482"))
    radius = np.linalg.norm(graph.positions, axis=1).mean()  # vertices lie on the sphere
    a, b = graph.ends[:, 0], graph.ends[:, 1]
    curve, _ = curved_edges(graph, a, b, crease_angle=60.0)  # (sample, edge, 3)
    t = (np.arange(CURVE_SAMPLES) / CURVE_SAMPLES)[:, None, None]
    chord = (1 - t) * graph.positions[a][None] + t * graph.positions[b][None]
    curve_error = np.abs(np.linalg.norm(curve[1:], axis=2) - radius).mean()
    chord_error = np.abs(np.linalg.norm(chord[1:], axis=2) - radius).mean()
    assert curve_error < 0.25 * chord_error
    box = edge_graph(get_mesh("cartoon-airplane"))  # creases stay straight
    sharp = np.flatnonzero(box.dihedral_cos < np.cos(np.radians(60.0)))[:50]
    bent, _ = curved_edges(box, box.ends[sharp, 0], box.ends[sharp, 1], crease_angle=60.0)
    straight = (1 - t) * box.positions[box.ends[sharp, 0]][None] + t * box.positions[box.ends[sharp, 1]][None]
    assert np.abs(bent - straight).max() < 1e-9


def test_cli_preset_and_api_preset_give_the_same_pixels(tmp_path, capsys):
    import toolkit
    from toolkit.cli.main import main
    from toolkit.images import read_rgb

    for preset in ("faithful", "ink"):
        out = tmp_path / f"{preset}.png"
        assert main(["render", "sphere-482", "-o", str(out), "--width", "96", "--height", "72",
                     "--preset", preset]) == 0
        api = toolkit.render("sphere-482", width=96, height=72, preset=preset).image
        assert np.array_equal(read_rgb(out), api), preset
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_:  # argparse's choices: one line, status 2
        main(["render", "sphere-482", "-o", str(tmp_path / "x.png"), "--preset", "oil"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--preset: invalid choice: 'oil'" in err[0]


def test_config_and_scene_presets(tmp_path):
    from toolkit.experiment.config import expand, load_experiment
    from toolkit.rendering.scene import load_scene

    config = tmp_path / "c.toml"
    config.write_text('meshes = ["sphere-482"]\n[[part]]\nname = "a"\n[[part]]\nname = "b"\npreset = "faithful"\n'
                      '[[part]]\nname = "c"\npreset = "faithful"\nstyle = { washes = true }\n')
    a, b, c = (cell.style for cell in expand(load_experiment(config)))
    assert a == preset_style("ink") and b == Style() and c == Style(washes=True)
    config.write_text('meshes = ["sphere-482"]\npreset = "watercolour"\n')
    with pytest.raises(ToolkitError, match=r"c.toml: config.preset.*unknown preset 'watercolour'"):
        load_experiment(config)
    scene = tmp_path / "s.toml"
    scene.write_text('preset = "ink"\n[effects]\nwashes = false\n[[object]]\nmesh = "sphere-482"\n')
    placements, effects = load_scene(scene, Style())
    assert effects == preset_style("ink", washes=False) and placements[0].style == effects
    scene.write_text('preset = 3\n[[object]]\nmesh = "sphere-482"\n')
    with pytest.raises(ToolkitError, match="preset"):
        load_scene(scene)


def test_a_scene_is_framed_to_its_extent_as_seen():
    from toolkit.camera import framed_view

    rng = np.random.default_rng(0)
    points = rng.uniform(-1, 1, (200, 3)) * [1.5, 0.6, 2.0] + [0.4, 0.0, -1.0]  # off centre, deep
    for yaw in (0.0, 70.0):
        cam = framed_view(Camera(yaw=yaw), points, 0.7, 4 / 3)
        clip = np.c_[points, np.ones(len(points))] @ (cam.projection(4 / 3) @ cam.view()).T
        ndc = np.abs(clip[:, :2] / clip[:, 3:4])
        assert max(ndc[:, 0].max(), ndc[:, 1].max()) == pytest.approx(0.7, abs=0.005)  # fills, never crops


@pytest.mark.parametrize("offset, scale", [((1e30, 0.0, 0.0), 1.0), ((0.0, 0.0, 0.0), 1e30), ((200.0, 0.0, 0.0), 1.0)])
def test_a_scene_no_view_can_hold_says_so(recwarn, offset, scale):
    # A scene placed beyond the farthest view (or around the camera) rendered blank paper, unexplained.
    from toolkit.camera import framed_view

    points = np.random.default_rng(0).uniform(-0.5, 0.5, (50, 3)) * scale + offset
    with pytest.warns(UserWarning, match=r"far\.toml: does not fit the frame even from the farthest view"):
        framed_view(Camera(), points, 0.7, 4 / 3, "far.toml")
    framed_view(Camera(), points / scale - np.asarray(offset) / scale, 0.7, 4 / 3, "near.toml")  # the same, at home
    assert not [w for w in recwarn.list if "near.toml" in str(w.message)]


@pytest.mark.parametrize("size", [(1.0, 1.0), (1.0, 0.6)])
def test_a_square_or_wide_open_sheet_is_not_a_thin_part(size):
    # An open square's boundary squared over its area is 16, above the strip ratio; its spine is
    # not long for its width, so it keeps its polygons and outlines (a wide leaf, a sail, a page).
    from toolkit.mesh.core import make_mesh
    from toolkit.rendering.thinparts import find_thin_parts

    n = 12
    u, v = np.meshgrid(np.linspace(0, size[0], n), np.linspace(0, size[1], n), indexing="ij")
    vertices = np.c_[u.ravel(), v.ravel(), 0.05 * np.sin(3 * u.ravel())]
    a = (np.arange(n - 1)[:, None] * n + np.arange(n - 1)[None]).ravel()
    faces = np.r_[np.c_[a, a + n, a + 1], np.c_[a + 1, a + n, a + n + 1]]
    sheet = make_mesh("sheet", vertices, faces)
    assert not find_thin_parts(edge_graph(sheet)).faces.any()
    strip = make_mesh("strip", vertices * [1.0, 0.12, 1.0], faces)  # the same grid, 8x longer than wide
    assert find_thin_parts(edge_graph(strip)).faces.all()


@pytest.mark.parametrize("text", [
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",                                          # one triangle
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 2 5\n",    # a non-manifold edge
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n",                        # a flat quad
], ids=["triangle", "non-manifold", "quad"])
def test_small_open_meshes_render_in_the_ink_preset(tmp_path, capsys, text):
    # A lone triangle counted as a thin part, so the body's index buffer was empty and the
    # render a moderngl traceback (found trying the default preset on tiny inputs).
    from toolkit.cli.main import main
    from toolkit.images import read_rgb

    mesh = tmp_path / "m.obj"
    mesh.write_text(text)
    out = tmp_path / "m.png"
    assert main(["render", str(mesh), "-o", str(out), "--width", "96", "--height", "72"]) == 0
    image = read_rgb(out).astype(float)
    assert image.std() > 2  # something drawn on the paper


def test_a_mesh_that_is_all_thin_parts_draws_its_strokes(renderers):
    from toolkit.mesh.core import make_mesh, normalise

    n = 12
    u, v = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 0.12, n), indexing="ij")
    a = (np.arange(n - 1)[:, None] * n + np.arange(n - 1)[None]).ravel()
    strip = normalise(make_mesh("strip", np.c_[u.ravel(), v.ravel(), 0.05 * np.sin(3 * u.ravel())],
                                np.r_[np.c_[a, a + n, a + 1], np.c_[a + 1, a + n, a + n + 1]]))
    r = renderers[(320, 240)]
    gpu = r.upload(strip)
    assert gpu.thin_parts.faces.all()
    cam = ink_camera(gpu)
    with_strokes = r.render(gpu, INK, cam).astype(float)
    without = r.render(gpu, INK.updated(contour_strokes=False), cam).astype(float)
    gpu.release()
    assert (with_strokes.mean(axis=2) < without.mean(axis=2) - 40).sum() > 100  # the blade's stroke
