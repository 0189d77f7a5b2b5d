"""Evaluation metrics against known answers (each expected value derived in its comment)."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.evaluation import metrics as ev
from toolkit.evaluation.references import read_image


def test_identical_images_have_zero_distance_and_perfect_f1():
    rng = np.random.default_rng(0)
    d = rng.uniform(0, 1, (64, 64))
    h = ev.tone_histogram(d)
    assert ev.tone_emd(h, h) == 0.0 and ev.tone_chi2(h, h) == 0.0
    assert ev.tone_intersection(h, h) == pytest.approx(1.0)
    lines = np.zeros((50, 50), bool)
    lines[25, 5:45] = True
    assert ev.edge_accuracy(lines, lines)["f1"] == 1.0


@pytest.mark.parametrize("k", [1, 3, 7])
def test_histogram_shifted_by_k_bins_has_emd_k_over_bins(k):
    # All mass moves k bins of width 1/32: the EMD is k/32 by definition.
    h1 = np.zeros(32)
    h1[4] = 1.0
    h2 = np.roll(h1, k)
    assert ev.tone_emd(h1, h2) == pytest.approx(k / 32)


@pytest.mark.parametrize("k", [1, 3, 5])
def test_straight_line_cut_into_k_pieces(k):
    density = np.zeros((40, 200))
    edges = np.linspace(10, 190, k + 1).astype(int)
    for a, b in zip(edges[:-1], edges[1:]):
        density[19:22, a:b - 6] = 1.0  # 3-px thick pieces with 6-px gaps
    s = ev.strokes(density)
    assert s["stroke_count"] == k
    skeleton_px = s["skeleton_px"]
    assert s["endpoints_per_100px"] == pytest.approx(100 * 2 * k / skeleton_px)


def test_line_displaced_by_one_pixel_matches_at_2px_not_half_px():
    truth = np.zeros((50, 50), bool)
    truth[25, 5:45] = True
    drawn = np.roll(truth, 1, axis=0)
    assert ev.edge_accuracy(drawn, truth, tolerance=2.0)["f1"] == 1.0
    assert ev.edge_accuracy(drawn, truth, tolerance=0.5)["f1"] == 0.0


def test_synthetic_seal_is_masked_and_silk_is_not():
    silk = np.full((80, 80, 3), [0.80, 0.70, 0.52])  # yellowed silk: orange, unsaturated
    silk[20:40, 20:40] = [0.75, 0.12, 0.10]           # a vermilion seal
    mask = ev.seal_mask(silk)
    assert mask[25:35, 25:35].all()
    assert not mask[60:, 60:].any()
    density, valid = ev.ink_density(silk)
    assert not valid[30, 30] and density[valid].max() < 0.05  # the seal is not read as ink


@pytest.mark.parametrize("paper", [[0.97, 0.97, 0.96], [0.78, 0.68, 0.50]])
def test_paper_estimate_gives_paper_zero_ink_on_white_and_yellowed_grounds(paper):
    img = np.tile(np.asarray(paper), (100, 100, 1))
    img[40:60, 10:90] = [0.05, 0.05, 0.05]  # a black stroke, 16% of the image
    density, valid = ev.ink_density(img)
    assert density[0, 0] == pytest.approx(0.0, abs=1e-6)
    assert density[50, 50] > 0.85


def test_known_back_face_layout_gives_expected_leak():
    front = np.full((10, 10, 3), 0.5)
    shown = front.copy()
    shown[:2] = 0.9  # 2 of 10 object rows show a surface behind
    mask = np.ones((10, 10), bool)
    assert ev.back_face_leak(shown, front, mask=mask) == pytest.approx(0.2)


def test_contour_continuity_counts_breaks():
    contour = np.zeros((60, 60), bool)
    contour[30, 5:55] = True
    lines = contour.copy()
    lines[:, 20:24] = False
    lines[:, 40:46] = False  # two gaps, 4 and 6 px: wider than twice the 1-px tolerance
    result = ev.contour_continuity(lines, contour, tolerance=1.0)
    assert result["contour_breaks_per_100px"] == pytest.approx(100 * 2 / 50)
    assert result["contour_covered_by_one"] < 0.5


def test_shading_fidelity_of_equal_images_is_what_ssim_gives_them_exactly():
    """shading_fidelity returns 1 and 100 dB for equal crops without filtering: the values
    skimage's SSIM map and the squared error give an image and its copy, bit for bit."""
    from scipy import ndimage
    from skimage import metrics

    rng = np.random.default_rng(4)
    img = rng.integers(0, 256, (60, 80, 3), dtype=np.uint8)
    mask = np.zeros((60, 80), bool)
    mask[10:50, 15:70] = True
    inner = ndimage.binary_erosion(mask, iterations=3)
    a = ev.grey(img).astype(np.float32)
    _, ssim_map = metrics.structural_similarity(a, a.copy(), data_range=1.0, full=True)
    assert float(ssim_map[inner].mean()) == 1.0
    assert ev.shading_fidelity(img, img.copy(), mask=mask) == {"ssim": 1.0, "psnr_db": 100.0}
    other = img.copy()
    other[30, 40] = 255 - other[30, 40]  # one pixel inside: the filtered path
    assert ev.shading_fidelity(other, img, mask=mask)["ssim"] < 1.0


def test_shading_fidelity_identity_and_faceting():
    rng = np.random.default_rng(1)
    img = rng.uniform(0, 1, (40, 40))
    mask = np.ones((40, 40), bool)
    assert ev.shading_fidelity(img, img, mask=mask) == {"ssim": pytest.approx(1.0), "psnr_db": 100.0}
    faces = np.repeat(np.arange(4), 10)[None, :].repeat(40, 0)
    flat = np.repeat(np.array([0.2, 0.4, 0.6, 0.8]), 10)[None, :].repeat(40, 0)  # a step per face
    smooth = np.linspace(0.2, 0.8, 40)[None, :].repeat(40, 0)
    assert ev.faceting_index(flat, faces) > 3 * ev.faceting_index(smooth, faces)


def test_paintings_read_through_the_same_transform(references_dir):
    files = sorted(references_dir.glob("*.jpg"))
    if not files:
        pytest.skip("reference paintings not present")
    coverage = [float((ev.ink_density(read_image(f), border=0.03)[0] > 0.1).mean()) for f in files]
    assert 0.1 < np.median(coverage) < 0.9  # paper is found on silk and paper alike


@pytest.mark.parametrize("name", ["sphere-482", "cartoon-airplane", "bunny"])
def test_high_wobble_scores_as_more_broken(gl, ctx, name):
    # Figure 4.2: high wobble gives sketchy edges. Measured at 256x192 on llvmpipe against the
    # geometric contour, wobble 0 -> 1: breaks per 100 px 4.94 -> 5.93 (sphere-482), 3.97 -> 4.07
    # (airplane), 3.55 -> 4.01 (bunny); endpoints per 100 skeleton px 12.2 -> 12.7, 19.2 -> 26.8,
    # 19.0 -> 19.8.
    from toolkit.camera import Camera, Light
    from toolkit.evaluation.measure import measure_render
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.renderer import Renderer
    from toolkit.rendering.style import Style

    renderer = Renderer(ctx, 256, 192)
    gpu = renderer.upload(get_mesh(name))
    breaks, endpoints = [], []
    for wobble in (0.0, 1.0):
        style = Style(wobble=wobble)
        image = renderer.render(gpu, style, Camera())
        row = measure_render(renderer, gpu, gpu, image, style, Camera(), Light(), metrics=("edges", "strokes"))
        breaks.append(row["contour_breaks_per_100px"])
        endpoints.append(row["endpoints_per_100px"])
    assert breaks[1] > breaks[0] * 1.02
    assert endpoints[1] > endpoints[0] * 1.02


def test_reference_renders_of_the_same_frame_are_not_drawn_again(gl, small_renderer, monkeypatch):
    # measure_render reuses the image as the shading reference (truth is the rendered mesh) and
    # as the front-only render (nothing shows through): every value as with the renders drawn.
    from toolkit.camera import Camera, Light
    from toolkit.evaluation.measure import measure_render
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.presets import preset_style
    from toolkit.rendering.style import Style

    gpu = small_renderer.upload(get_mesh("cow"))
    for style in (Style(), preset_style("ink"), Style(alpha=True, alpha_threshold=0.9, culling=False)):
        image = small_renderer.render(gpu, style, Camera())
        drawn = measure_render(small_renderer, gpu, gpu, image, style, Camera(), Light(), image_is_render=False)
        renders = []
        real = small_renderer.render
        monkeypatch.setattr(small_renderer, "render", lambda *a, **k: (renders.append(k), real(*a, **k))[1])
        reused = measure_render(small_renderer, gpu, gpu, image, style, Camera(), Light())
        monkeypatch.undo()
        assert reused == drawn
        assert len(renders) == (2 if style.alpha else 1)  # the lines-only render (+ front-only when blending)
    gpu.release()


def test_reference_buffers_are_drawn_only_for_groups_that_read_them(gl, small_renderer, monkeypatch):
    # The truth buffers were drawn for every call, tone or strokes alone included (a third of a
    # 1024x768 call's GL time on the bunny); now once per mesh, only for edges, shading or leak.
    from toolkit.camera import Camera, Light
    from toolkit.evaluation.measure import measure_render
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.style import Style

    gpu, other = small_renderer.upload(get_mesh("cow")), small_renderer.upload(get_mesh("bunny-2503"))
    image = small_renderer.render(gpu, Style(), Camera())
    every = measure_render(small_renderer, gpu, other, image, Style(), Camera(), Light())
    drawn = []
    real = small_renderer.gbuffer
    monkeypatch.setattr(small_renderer, "gbuffer", lambda mesh, *a, **k: (drawn.append(mesh), real(mesh, *a, **k))[1])
    for metrics, truth, meshes in ((("tone",), gpu, []), (("strokes",), gpu, []), (("edges",), gpu, [gpu]),
                                   (("shading", "leak"), gpu, [gpu]), (("edges", "leak"), other, [other, gpu]),
                                   (("tone", "strokes", "edges", "shading", "leak"), other, [other, gpu])):
        drawn.clear()
        row = measure_render(small_renderer, gpu, truth, image, Style(), Camera(), Light(), metrics=metrics)
        assert drawn == meshes, metrics
        if truth is other:
            assert all(row[k] == every[k] for k in row), metrics  # the same values as one call with all groups
    monkeypatch.undo()
    for mesh in (gpu, other):
        mesh.release()


def test_fast_lightness_and_seal_mask_match_scikit_image_within_stated_tolerances(references_dir):
    # ink_density's L* and seal mask moved from scikit-image's float64 rgb2lab/rgb2hsv to a
    # uint8 table + float32 (3x faster): L* within 1e-5, seal masks on 99.9% of pixels.
    from scipy import ndimage
    from skimage import color

    from toolkit.evaluation import metrics as ev
    from toolkit.images import read_rgb

    rng = np.random.default_rng(3)
    images = [rng.integers(0, 256, (120, 160, 3)).astype(np.uint8), rng.random((40, 50, 3))]
    images += [read_rgb(p) for p in sorted(references_dir.glob("*.jpg"))[:5]]
    for image in images:
        f = image.astype(float) / 255 if image.dtype == np.uint8 else image
        assert np.abs(ev.lightness(image) - color.rgb2lab(f)[..., 0] / 100).max() < 1e-5
        hsv = color.rgb2hsv(f)
        red = ((hsv[..., 0] < 0.05) | (hsv[..., 0] > 0.92)) & (hsv[..., 1] > 0.35) & (hsv[..., 2] > 0.2)
        assert np.mean(ev.seal_mask(image) != ndimage.binary_dilation(red, iterations=2)) < 1e-3


def test_seal_mask_tests_only_pixels_that_can_be_red_and_equals_hsv_of_the_whole_image():
    # seal_mask converts to HSV only the pixels _maybe_red lets through: the mask must equal
    # OpenCV's HSV test on every pixel, here on colours dense around each bound (hue 18 and
    # 331.2 degrees, saturation 0.35, value 0.2), uint8 and float.
    import cv2

    rng = np.random.default_rng(11)
    hsv = np.stack([rng.choice([0, 17.5, 18, 18.5, 180, 331, 331.2, 331.5, 359.9], (96, 128)),
                    rng.choice([0.0, 0.34, 0.349, 0.35, 0.351, 0.36, 1.0], (96, 128)),
                    rng.choice([0.0, 0.19, 0.2, 0.201, 0.21, 1.0], (96, 128))], axis=-1).astype(np.float32)
    as_float = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)
    images = [as_float, np.clip(np.rint(as_float * 255), 0, 255).astype(np.uint8),
              rng.integers(0, 256, (96, 128, 3)).astype(np.uint8)]
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    for image in images:
        rgb = image.astype(np.float32) / 255 if image.dtype == np.uint8 else image
        h, s, v = np.moveaxis(cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV), -1, 0)
        red = ((h < 18) | (h > 331.2)) & (s > 0.35) & (v > 0.2)
        expected = cv2.dilate(red.astype(np.uint8), cross, iterations=2).astype(bool)
        assert red.any() and np.array_equal(ev.seal_mask(image), expected)
    grey = np.repeat(images[1][..., :1], 3, axis=2)
    assert not ev.seal_mask(grey).any()


def test_lightness_of_grey_and_single_channel_images_equals_that_of_rgb():
    # The uint8 table is applied per channel (cv2.LUT): (H, W) and (H, W, 1) give the same L*;
    # (H, W, 3) of that grey and the float path within 1e-6 (float32 Y weights sum to 1 +- 1 ulp).
    rng = np.random.default_rng(5)
    grey = rng.integers(0, 256, (30, 40)).astype(np.uint8)
    expected = ev.lightness(grey)
    assert expected.shape == (30, 40) and np.array_equal(ev.lightness(grey[..., None]), expected)
    assert np.abs(ev.lightness(np.repeat(grey[..., None], 3, axis=2)) - expected).max() < 1e-6
    assert np.abs(ev.lightness(grey / 255.0) - expected).max() < 1e-6


def test_stroke_neighbour_counts_and_faceting_gradient_equal_scipy():
    # strokes' neighbour counts (cv2.filter2D on uint8) and faceting_index's Sobel gradient
    # (cv2.Sobel, float32) replaced SciPy's convolve and float64 sobel: counts equal, faceting
    # within 1e-6 (float32 rounding of the grey values and gradients, on noise: the worst case).
    from scipy import ndimage

    rng = np.random.default_rng(2)
    pixels = rng.random((60, 70)) < 0.3
    kernel = np.ones((3, 3), int)
    kernel[1, 1] = 0
    assert np.array_equal(ev._neighbours(pixels), ndimage.convolve(pixels.astype(int), kernel, mode="constant") * pixels)
    image = rng.integers(0, 256, (60, 70, 3)).astype(np.uint8)
    face_id = (np.arange(70)[None, :] // 7 + 10 * (np.arange(60)[:, None] // 6)).astype(np.int64)
    face_id[:5] = -1
    g = ev.grey(image)
    grad = np.hypot(ndimage.sobel(g, 0), ndimage.sobel(g, 1))
    on = face_id >= 0
    edge = np.zeros(on.shape, bool)
    edge[1:] |= on[1:] & (face_id[:-1] >= 0) & (face_id[:-1] != face_id[1:])
    edge[:, 1:] |= on[:, 1:] & (face_id[:, :-1] >= 0) & (face_id[:, :-1] != face_id[:, 1:])
    expected = grad[edge].mean() / grad[on & ~edge].mean()
    assert ev.faceting_index(image, face_id) == pytest.approx(expected, rel=1e-6)


def test_nearest_line_of_each_covered_contour_pixel_is_scipys_feature_transform():
    # contour_continuity finds each covered contour pixel's line by trying offsets nearest
    # first (ties: lowest column, then row) instead of a feature transform of the whole box:
    # the same line as SciPy's distance_transform_edt(return_indices=True) on random dots and
    # drawn lines, so the same continuity numbers.
    import cv2
    from scipy import ndimage
    from skimage import measure

    rng = np.random.default_rng(8)
    for trial in range(60):
        h, w = rng.integers(20, 120, 2)
        if trial % 2:
            lines = rng.random((h, w)) < rng.uniform(0.01, 0.2)
        else:
            canvas = np.zeros((h, w), np.uint8)
            for _ in range(6):
                a, b = rng.integers(0, [w, h], 2), rng.integers(0, [w, h], 2)
                cv2.line(canvas, tuple(map(int, a)), tuple(map(int, b)), 1, 1)
            lines = canvas.astype(bool)
        labels = measure.label(lines, connectivity=2)
        dist, (iy, ix) = ndimage.distance_transform_edt(labels == 0, return_indices=True)
        tolerance = (1.5, 2.0, 3.0)[trial % 3]
        near = dist <= tolerance
        assert np.array_equal(near, ev.within(lines, tolerance))
        assert np.array_equal(ev._nearest_labels(labels, np.nonzero(near), tolerance), labels[iy, ix][near])


def test_thinning_is_shared_within_one_block_for_equal_pixels_only(monkeypatch):
    # measure_render thins the lines once when strokes and drawn_lines see the same ink; a
    # different image, or a later block, is thinned anew (nothing outlives the block).
    real, calls = ev.morphology.skeletonize, []
    monkeypatch.setattr(ev.morphology, "skeletonize", lambda image: calls.append(image.shape) or real(image))
    ink = np.zeros((40, 50), bool)
    ink[10:14, 5:45] = True
    other = ink.copy()
    other[20:24, 5:45] = True
    with ev.shared_thinning():
        first, again, moved = ev.thin(ink), ev.thin(ink.copy()), ev.thin(other)
    assert len(calls) == 2 and again is first and not first.flags.writeable
    assert first.sum() < moved.sum() and np.array_equal(first, real(ink))
    ev.thin(ink)
    assert len(calls) == 3


def test_opencv_morphology_equals_scipys_defaults_up_to_the_border():
    # grow/shrink (OpenCV) replaced SciPy's binary_dilation/erosion and edge_softness's 5 x 5
    # range SciPy's maximum/minimum_filter: the same pixels, also where the mask touches the
    # border (SciPy treats outside pixels as off; its grey filters reflect).
    import cv2
    from scipy import ndimage

    rng = np.random.default_rng(9)
    mask = rng.random((45, 55)) < 0.4
    mask[0, :] = mask[:, -1] = True
    for iterations in (1, 3):
        assert np.array_equal(ev.grow(mask, iterations), ndimage.binary_dilation(mask, iterations=iterations))
        assert np.array_equal(ev.shrink(mask, iterations), ndimage.binary_erosion(mask, iterations=iterations))
    density = rng.random((45, 55)).astype(np.float32)
    square = np.ones((5, 5), np.uint8)
    assert np.array_equal(cv2.dilate(density, square, borderType=cv2.BORDER_REFLECT), ndimage.maximum_filter(density, 5))
    assert np.array_equal(cv2.erode(density, square, borderType=cv2.BORDER_REFLECT), ndimage.minimum_filter(density, 5))


def test_uniform_lbp_gives_scikit_images_codes(references_dir):
    # The likeness texture features' LBP runs as whole-array steps instead of skimage's
    # per-pixel loop (24 of 68 ms of a frame's tone features): the same codes on noise, flat,
    # two-level, one-row and one-column images and on paintings, borders included.
    from skimage import feature

    from toolkit.evaluation.likeness import uniform_lbp

    rng = np.random.default_rng(21)
    images = [rng.integers(0, 256, (37, 53)), rng.integers(0, 3, (40, 41)) * 100, np.full((9, 12), 7),
              rng.integers(0, 256, (1, 9)), rng.integers(0, 256, (9, 1)), rng.integers(250, 256, (30, 20))]
    images = [i.astype(np.uint8) for i in images]
    images += [(ev.grey(read_image(p)) * 255).astype(np.uint8) for p in sorted(references_dir.glob("*.jpg"))[:3]]
    for image in images:
        assert np.array_equal(uniform_lbp(image), feature.local_binary_pattern(image, 8, 1, method="uniform"))


def test_distance_to_paper_gives_scipys_exact_distances(references_dir):
    # The stroke widths' distance transform is OpenCV's (6-8x SciPy's speed): SciPy's exact
    # Euclidean distances bit for bit on noise, blobs, one-row, one-column and all-paper masks
    # and on paintings' solid ink, with OpenCV on one thread (as on a pool thread, where it
    # runs serially and its float32 values moved in their last bits) or several, and SciPy's
    # own where there is no paper at all.
    import cv2
    from scipy import ndimage

    from toolkit.evaluation.likeness import SOLID, at_feature_scale, distance_to_paper

    rng = np.random.default_rng(8)
    masks = [rng.random((37, 53)) > 0.3, ndimage.binary_dilation(rng.random((60, 70)) > 0.995, iterations=6),
             rng.random((1, 9)) > 0.5, rng.random((9, 1)) > 0.5, np.zeros((5, 6), bool), np.ones((4, 7), bool),
             np.zeros((0, 0), bool)]
    masks += [ev.ink_density(at_feature_scale(read_image(p)))[0] >= SOLID for p in sorted(references_dir.glob("*.jpg"))[:4]]
    threads = cv2.getNumThreads()
    try:
        for count in (1, 2):
            cv2.setNumThreads(count)
            for mask in masks:
                got, want = distance_to_paper(mask), ndimage.distance_transform_edt(mask)
                assert got.dtype == np.float64 and np.array_equal(got, want)
    finally:
        cv2.setNumThreads(threads)


def test_a_frame_leaks_nothing_against_itself():
    image = np.random.default_rng(4).integers(0, 256, (20, 30, 3)).astype(np.uint8)
    mask = np.ones((20, 30), bool)
    assert ev.back_face_leak(image, image, mask=mask) == 0.0
    assert ev.back_face_leak(image, 255 - image, mask=mask) == 1.0  # every pixel differs by > 8 levels somewhere


def test_metrics_computed_on_the_objects_box_equal_the_whole_frame():
    # edge accuracy, contour continuity, SSIM/PSNR and leak now work on the bounding box of
    # what they count (2x faster at the default view): padding the frame must change nothing.
    from toolkit.evaluation import metrics as ev

    rng = np.random.default_rng(5)
    truth = np.zeros((60, 80), bool)
    truth[20, 10:60] = truth[20:45, 10] = True
    lines = np.roll(truth, 1, axis=0) & (rng.random(truth.shape) > 0.2)
    mask = np.zeros((60, 80), bool)
    mask[15:50, 5:65] = True
    image = (rng.random((60, 80, 3)) * 255).astype(np.uint8)
    other = np.clip(image.astype(int) + rng.integers(-20, 20, image.shape), 0, 255).astype(np.uint8)

    def pad(a: np.ndarray) -> np.ndarray:
        return np.pad(a, [(30, 25), (40, 35)] + [(0, 0)] * (a.ndim - 2), constant_values=0)

    for f, args in ((ev.edge_accuracy, (lines, truth)), (ev.contour_continuity, (lines, truth))):
        assert f(*args) == f(*(pad(a) for a in args))
    got, padded = ev.shading_fidelity(image, other, mask=mask), ev.shading_fidelity(pad(image), pad(other), mask=pad(mask))
    assert got == pytest.approx(padded, abs=1e-12)
    assert ev.back_face_leak(image, other, mask=mask) == ev.back_face_leak(pad(image), pad(other), mask=pad(mask))
    # Strokes, drawn lines, faceting and the painting features crop too (the metric-speed pass).
    density = np.zeros((60, 80))
    density[18:24, 8:62] = density[18:47, 8:13] = 0.9
    density += rng.random(density.shape) * 0.05  # below the ink threshold: the frame border stays paper
    assert ev.strokes(density) == ev.strokes(pad(density)) | {"stroke_length_median": ev.strokes(density)["stroke_length_median"],
                                                           "stroke_length_mean": ev.strokes(density)["stroke_length_mean"]}
    assert np.array_equal(pad(ev.drawn_lines(density, mask=mask)), ev.drawn_lines(pad(density), mask=pad(mask)))
    face_id = np.where(mask, (np.arange(80)[None, :] // 7) + 3 * (np.arange(60)[:, None] // 9), -1)
    assert ev.faceting_index(image, face_id) == pytest.approx(
        ev.faceting_index(pad(image), np.pad(face_id, [(30, 25), (40, 35)], constant_values=-1)), abs=1e-12)
    from toolkit.evaluation.likeness import style_features

    valid = np.ones(density.shape, bool)
    grey = ev.grey(image)
    paper = np.pad(grey, [(30, 25), (40, 35)], constant_values=1.0)
    got = style_features(density, valid, grey)
    wide = style_features(pad(density), pad(valid) | True, paper)
    for key in ("stroke_width_median", "stroke_width_spread", "width_variation", "edge_softness", "lbp_nonuniform",
                "lbp_entropy", "ink_tone_p50"):
        assert got[key] == pytest.approx(wide[key], abs=1e-12), key


def test_metrics_of_a_frame_with_nothing_to_crop_are_their_empty_values():
    # A style that draws no line, a blank image or an object out of view leaves the masks that
    # the metrics crop to empty: the crop is then the whole frame (an empty crop made OpenCV's
    # filters and the stroke counts raise), and each metric gives its value for no ink.
    from toolkit.evaluation import metrics as ev
    from toolkit.evaluation.likeness import style_features
    from toolkit.evaluation.references import describe_tone

    blank = np.full((60, 80, 3), 235, np.uint8)
    none = np.zeros((60, 80), bool)
    paper = np.zeros((60, 80), np.float32)
    assert ev.strokes(paper) == {"stroke_count": 0.0, "stroke_length_median": 0.0, "stroke_length_mean": 0.0,
                                 "endpoints_per_100px": 0.0, "junctions_per_100px": 0.0, "skeleton_px": 0.0}
    assert not ev.drawn_lines(paper + 0.9, mask=none).any()
    assert ev.shading_fidelity(blank, blank // 2, mask=none) == {"ssim": 1.0, "psnr_db": 100.0}
    assert ev.faceting_index(blank, np.full((60, 80), -1)) == 1.0
    features = style_features(paper, ~none, ev.grey(blank))
    assert {k: features[k] for k in ("coverage", "stroke_width_median", "width_variation", "edge_softness")} == {
        "coverage": 0.0, "stroke_width_median": 0.0, "width_variation": 0.0, "edge_softness": 0.0}
    assert describe_tone(blank)[0]["features"]["edge_softness"] == 0.0


def test_within_a_radius_is_the_distance_transform_thresholded():
    # edge_accuracy's dilation by a disc must pick exactly the pixels the distance transform did.
    from toolkit.evaluation import metrics as ev

    from scipy import ndimage

    rng = np.random.default_rng(11)
    for radius in (1.0, 1.5, 2.0, 2.9, 5.625):
        pixels = rng.random((70, 90)) > 0.985
        pixels[0, 5] = pixels[-1, -1] = True  # at the frame's border
        assert np.array_equal(ev.within(pixels, radius), ndimage.distance_transform_edt(~pixels) <= radius), radius


def test_faceting_index_does_not_wrap_across_the_frame():
    # np.roll compared the top row with the bottom row: an object touching both frame edges
    # counted its first row as a face boundary. Cropping to the object then changed the value.
    from toolkit.evaluation import metrics as ev

    face_id = np.repeat(np.arange(6)[:, None] // 3, 8, axis=1).repeat(4, axis=0)  # faces 0, 1 in horizontal bands
    image = np.zeros((24, 8, 3), np.uint8)
    image[0] = 255  # a bright row along the frame's top edge
    image[12:] = 60  # a shading step on the face boundary
    padded_ids = np.pad(face_id, [(3, 3), (0, 0)], constant_values=-1)
    padded = np.pad(image, [(3, 3), (0, 0), (0, 0)], mode="edge")
    assert ev.faceting_index(image, face_id) == pytest.approx(ev.faceting_index(padded, padded_ids), abs=1e-12)


def test_components_are_scikit_images_8_connected_partition():
    # components (OpenCV) replaced skimage's measure.label (connectivity 2) in strokes and the
    # contour metrics: the same components, numbered in another order (3 of 4 random images).
    from skimage import measure

    rng = np.random.default_rng(7)
    for _ in range(60):
        mask = rng.random(tuple(rng.integers(1, 120, 2))) < rng.uniform(0.05, 0.7)
        labels, n = ev.components(mask)
        theirs = measure.label(mask, connectivity=2)
        assert n == theirs.max() and labels.dtype == np.int32
        assert np.array_equal(labels > 0, mask)
        pairs = np.unique(np.stack([labels[mask], theirs[mask]]), axis=1)
        assert pairs.shape[1] == n  # one skimage component for each of ours, and no more
    for shape in ((0, 0), (0, 7), (7, 0)):
        labels, n = ev.components(np.zeros(shape, bool))
        assert n == 0 and labels.shape == shape


def test_stroke_and_contour_metrics_do_not_depend_on_how_components_are_numbered(monkeypatch):
    # The same values with the components numbered in reverse order (label k -> n + 1 - k).
    import cv2

    rng = np.random.default_rng(3)
    cases = []
    for _ in range(12):
        lines, contour = (np.zeros((160, 200), np.uint8) for _ in range(2))
        for canvas, count in ((lines, 14), (contour, 9)):
            for _ in range(count):
                a, b = rng.integers(0, (200, 160), 2), rng.integers(0, (200, 160), 2)
                cv2.line(canvas, tuple(map(int, a)), tuple(map(int, b)), 1, 1)
        cases.append((lines.astype(bool), contour.astype(bool), rng.random((160, 200))))
    real = ev.components

    def values() -> list[dict]:
        return [{**ev.strokes(density, threshold=0.5), **ev.contour_continuity(lines, contour, tolerance=2.0)}
                for lines, contour, density in cases]

    expected = values()

    def reversed_numbering(mask):
        labels, n = real(mask)
        return np.where(labels > 0, n + 1 - labels, 0).astype(np.int32), n

    monkeypatch.setattr(ev, "components", reversed_numbering)
    assert values() == expected


def test_a_truth_cache_serves_the_same_truth_to_later_cells(gl, small_renderer, monkeypatch):
    # The cells of a sweep judge renders against one truth mesh from one camera. With its cache a
    # later call draws no truth buffers and traces no line truth; every value is that of a call
    # without it; another crease angle traces again, another camera or frame size draws again.
    from toolkit.camera import Camera, Light
    from toolkit.evaluation import measure
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.style import Style

    gpu, truth = small_renderer.upload(get_mesh("bunny-2503")), small_renderer.upload(get_mesh("bunny"))
    cache, drawn, traced = measure.TruthCache(), [], []
    real_gbuffer, real_lines = small_renderer.gbuffer, measure.image_lines
    monkeypatch.setattr(small_renderer, "gbuffer",
                        lambda mesh, *a, **k: (drawn.append(mesh), real_gbuffer(mesh, *a, **k))[1])
    monkeypatch.setattr(measure, "image_lines",
                        lambda *a, **k: (traced.append(k["crease_angle"]), real_lines(*a, **k))[1])
    views = [(Style(wobble=0.0), Camera()), (Style(wobble=0.6), Camera()),  # two cells of a sweep
             (Style(wobble=0.6, crease_angle=40.0), Camera()), (Style(), Camera(yaw=50.0))]
    expected = [(1, [60.0]), (0, []), (0, [40.0]), (1, [60.0])]  # truth buffers drawn, line truths traced
    for (style, camera), (draws, traces) in zip(views, expected):
        image = small_renderer.render(gpu, style, camera)
        uncached = measure.measure_render(small_renderer, gpu, truth, image, style, camera, Light())
        drawn.clear()
        traced.clear()
        cached = measure.measure_render(small_renderer, gpu, truth, image, style, camera, Light(), truth_cache=cache)
        assert cached == uncached
        assert (drawn.count(truth), traced) == (draws, traces), (style, camera)
    kept = cache.get(("buffers", Camera(), small_renderer.width, small_renderer.height))
    assert kept is not None and not kept.face_id.flags.writeable  # later cells read the same arrays
    for mesh in (gpu, truth):
        mesh.release()


def test_a_truth_cache_keeps_the_recently_used_entries_within_its_budget():
    from toolkit.evaluation.linetruth import LineTruth
    from toolkit.evaluation.measure import TruthCache

    def entry() -> LineTruth:  # 8,000 bytes
        return LineTruth(np.zeros((40, 100), bool), np.zeros((40, 100), bool))

    cache = TruthCache(max_bytes=16_000)
    first, second, third = entry(), entry(), entry()
    cache.put("a", first)
    cache.put("b", second)
    assert cache.get("a") is first  # now the most recently used
    cache.put("c", third)
    assert cache.get("a") is first and cache.get("b") is None and cache.get("c") is third
    assert not third.contour.flags.writeable
    tight = TruthCache(max_bytes=0)  # the newest is kept even alone over the budget
    tight.put("a", entry())
    tight.put("b", second)
    assert tight.get("a") is None and tight.get("b") is second


def _scan(references_dir, tmp_path, size: tuple[int, int]) -> tuple[object, np.ndarray]:
    """A reference painting enlarged to `size` (w, h) and saved as a JPEG: a museum scan."""
    import cv2

    files = sorted(references_dir.glob("*.jpg"))
    if not files:
        pytest.skip("reference paintings not present")
    path = tmp_path / "scan.jpg"
    cv2.imwrite(str(path), cv2.resize(cv2.imread(str(files[4])), size, interpolation=cv2.INTER_CUBIC),
                [cv2.IMWRITE_JPEG_QUALITY, 95])
    return path, cv2.imread(str(path))[..., ::-1]


def test_a_large_scan_is_decoded_at_a_reduced_scale_with_the_same_statistics(references_dir, tmp_path):
    # A 192-megapixel scan took 1.4 s and 600 MB to decode before being scaled to 512 px; now
    # libjpeg decodes it at 1/8. Here 4608x3456 at 1/4: every feature within 2% of its range.
    from toolkit.evaluation.likeness import at_feature_scale
    from toolkit.evaluation.references import describe
    from toolkit.images import read_rgb

    path, full = _scan(references_dir, tmp_path, (4608, 3456))
    reduced = read_rgb(path, longest=512)
    assert reduced.shape == (864, 1152, 3)  # 1/4, still twice 512
    a, b = describe(at_feature_scale(full)), describe(read_image(path))
    for key, value in a["features"].items():
        assert abs(b["features"][key] - value) <= 0.02 * max(abs(value), 1.0), key
    assert np.abs(np.array(a["hist"]) - np.array(b["hist"])).sum() <= 0.05  # the tone histogram's L1


def test_a_whole_handscroll_is_refused_as_too_narrow_at_the_feature_scale(references_dir, tmp_path):
    # 12000x400 px became a 512x17 strip when scaled to the feature side, and was profiled as a painting.
    from toolkit.errors import ToolkitError
    from toolkit.evaluation.references import painting_tone

    path, _ = _scan(references_dir, tmp_path, (12000, 400))
    with pytest.raises(ToolkitError, match=r"512x17 px at the feature scale .*too small or too narrow .*crop a section"):
        painting_tone(path)
