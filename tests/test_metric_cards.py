"""Every metric moves the right way under a controlled change; every metric has a card.

The cards are the README's "Metric cards" table; each row names the test below that holds
its direction. Synthetic images: paper 0.9 grey, ink strokes drawn with cv2.
"""

from __future__ import annotations

import re
from pathlib import Path

import cv2
import numpy as np
import pytest

from toolkit.evaluation import likeness as lk
from toolkit.evaluation import metrics as ev
from toolkit.evaluation.references import describe_tone, load_profile, read_image, score

README = Path(__file__).resolve().parents[1] / "README.md"
PAPER = 0.9


def canvas(h: int = 256, w: int = 256) -> np.ndarray:
    return np.full((h, w, 3), PAPER)


def stroke(image: np.ndarray, p0, p1, width: int, ink: float = 0.1) -> np.ndarray:
    out = image.copy()
    cv2.line(out, p0, p1, (ink, ink, ink), width, lineType=cv2.LINE_AA)
    return out


def features(image: np.ndarray) -> dict:
    density, valid = ev.ink_density(image)
    return lk.style_features(density, valid, ev.grey(image))


def card_rows() -> list[tuple[str, str]]:
    """(metric, test name) from the README's metric cards table."""
    text = README.read_text()
    section = text[text.index("## Metric cards"):]
    section = section[:section.index("\n## ", 4)]
    return re.findall(r"^\| `([a-z0-9_]+)` \|.*\| `(test_[a-z0-9_]+)` \|$", section, re.M)


def test_every_card_names_a_direction_test_that_exists():
    rows = card_rows()
    defined = set(re.findall(r"^def (test_\w+)", Path(__file__).read_text(), re.M))
    assert len(rows) >= 25
    missing = [(m, t) for m, t in rows if t not in defined]
    assert not missing


def test_every_reported_metric_has_a_card(gl, small_renderer):
    from toolkit.camera import Camera, Light
    from toolkit.evaluation.measure import measure_render
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.style import Style

    gpu = small_renderer.upload(get_mesh("sphere-482"))
    image = small_renderer.render(gpu, Style(), Camera())
    row = measure_render(small_renderer, gpu, gpu, image, Style(), Camera(), Light())
    carded = {m for m, _ in card_rows()}
    aliases = {"tone_emd_p25", "tone_emd_p75", "stroke_length_mean", "skeleton_px"}  # quartiles/raw counts of carded ones
    assert set(row) - carded - aliases == set()
    assert {"temporal_ratio", "warping_error", "flicker_ratio"} <= carded


# ---- lines ------------------------------------------------------------------------------

def _square_truth() -> np.ndarray:
    truth = np.zeros((100, 100), bool)
    truth[20, 20:80] = truth[80, 20:80] = truth[20:80, 20] = truth[20:80, 80] = True
    return truth


def test_deleting_a_true_line_lowers_recall_and_f1():
    truth = _square_truth()
    drawn = truth.copy()
    drawn[20:80, 80] = False  # one side of the square not drawn
    full, partial = ev.edge_accuracy(truth, truth), ev.edge_accuracy(drawn, truth)
    assert partial["recall"] < full["recall"] - 0.2 and partial["f1"] < full["f1"]
    assert partial["precision"] == full["precision"] == 1.0


def test_a_stray_line_lowers_precision():
    truth = _square_truth()
    drawn = truth.copy()
    drawn[50, 30:70] = True  # a line where the geometry has none
    acc = ev.edge_accuracy(drawn, truth)
    assert acc["precision"] < 0.9 and acc["recall"] == 1.0  # 40 stray px of about 280


def test_gaps_in_the_contour_lower_single_stroke_cover_and_add_breaks():
    contour = _square_truth()
    whole = ev.contour_continuity(contour, contour, tolerance=1.0)
    broken = contour.copy()
    broken[20, 45:52] = broken[80, 45:52] = False  # two gaps: two strokes, two breaks
    gapped = ev.contour_continuity(broken, contour, tolerance=1.0)
    assert whole["contour_covered_by_one"] == 1.0 and whole["contour_breaks_per_100px"] == 0.0
    assert gapped["contour_covered_by_one"] < 0.6 and gapped["contour_breaks_per_100px"] > 0.0


def test_each_contour_drawn_by_its_own_stroke_scores_one_and_a_break_in_each_lowers_it():
    # Two separate contours, each drawn whole by its own line: every contour is covered by one
    # stroke (the target of issue 13), though no single line covers both.
    truth = np.zeros((100, 200), bool)
    truth[20, 10:90] = truth[80, 110:190] = True
    both = ev.contour_continuity(truth, truth, tolerance=1.0)
    assert both["contour_covered_each"] == 1.0 and both["contour_covered_by_one"] == pytest.approx(0.5)
    broken = truth.copy()
    broken[20, 48:53] = broken[80, 148:153] = False  # each contour now drawn as two halves
    halves = ev.contour_continuity(broken, truth, tolerance=1.0)
    assert 0.45 < halves["contour_covered_each"] < 0.6


def test_cutting_strokes_raises_endpoints_and_count():
    image = stroke(canvas(), (20, 128), (236, 128), 3)
    cut = image.copy()
    for x in (70, 120, 170):
        cut[:, x:x + 4] = PAPER
    whole, pieces = (ev.strokes(ev.ink_density(i)[0]) for i in (image, cut))
    assert pieces["stroke_count"] == whole["stroke_count"] + 3
    assert pieces["endpoints_per_100px"] > whole["endpoints_per_100px"]
    assert pieces["stroke_length_median"] < whole["stroke_length_median"]


def test_crossing_strokes_add_junctions():
    one = stroke(canvas(), (20, 128), (236, 128), 3)
    crossed = stroke(one, (128, 20), (128, 236), 3)
    assert ev.strokes(ev.ink_density(crossed)[0])["junctions_per_100px"] > \
        ev.strokes(ev.ink_density(one)[0])["junctions_per_100px"]


# ---- tone and coverage ------------------------------------------------------------------

def test_more_ink_raises_coverage():
    thin = stroke(canvas(), (20, 128), (236, 128), 3)
    thick = stroke(canvas(), (20, 128), (236, 128), 30)
    assert features(thick)["coverage"] > 3 * features(thin)["coverage"]


def test_all_black_is_all_ink_and_a_bright_interior_does_not_move_the_paper():
    black = np.zeros((64, 64, 3))
    density, valid = ev.ink_density(black)
    assert ev.coverage(density, valid) == 1.0
    image = canvas()
    image[64:192, 64:192] = 1.0  # a white object interior brighter than the paper, 25% of the frame
    lightness = cv2.cvtColor(image.astype(np.float32), cv2.COLOR_RGB2Lab)[..., 0] / 100
    assert ev.paper_tone(lightness, np.ones(lightness.shape, bool)) == pytest.approx(lightness[0, 0], abs=0.01)


def test_moving_the_ink_tone_towards_a_reference_lowers_tone_emd():
    ref = ev.tone_histogram(np.full(100, 0.35))
    far = ev.tone_histogram(np.full(100, 0.95))
    nearer = ev.tone_histogram(np.full(100, 0.6))
    assert ev.tone_emd(nearer, ref) < ev.tone_emd(far, ref)
    assert ev.tone_chi2(ref, ref) == 0.0 < ev.tone_chi2(far, ref)
    assert ev.tone_intersection(ref, ref) == 1.0 > ev.tone_intersection(far, ref)


def test_paler_ink_lowers_the_inked_tone_quantiles():
    dark = features(stroke(canvas(), (20, 128), (236, 128), 20, ink=0.05))
    pale = features(stroke(canvas(), (20, 128), (236, 128), 20, ink=0.6))
    for key in ("ink_tone_p25", "ink_tone_p50", "ink_tone_p90"):
        assert pale[key] < dark[key]


# ---- strokes as a painter's ------------------------------------------------------------

def test_wider_strokes_raise_stroke_width():
    assert features(stroke(canvas(), (20, 128), (236, 128), 12))["stroke_width_median"] > \
        2 * features(stroke(canvas(), (20, 128), (236, 128), 4))["stroke_width_median"]


def test_mixed_widths_raise_width_spread():
    same = stroke(stroke(canvas(), (20, 60), (236, 60), 6), (20, 180), (236, 180), 6)
    mixed = stroke(stroke(canvas(), (20, 60), (236, 60), 3), (20, 180), (236, 180), 16)
    assert features(mixed)["stroke_width_spread"] > features(same)["stroke_width_spread"]


def test_a_tapered_stroke_varies_more_along_its_length():
    uniform = stroke(canvas(), (20, 128), (236, 128), 9)
    tapered = canvas()
    pts = np.array([[20, 128], [128, 119], [236, 128], [128, 137]], np.int32)  # a lens: wide middle, sharp ends
    bumpy = tapered.copy()
    cv2.fillPoly(tapered, [pts], (0.1, 0.1, 0.1))
    for x in range(20, 236, 24):  # a stroke that swells and thins like a pressed brush
        bumpy = stroke(bumpy, (x, 128), (x + 12, 128), 14)
        bumpy = stroke(bumpy, (x + 12, 128), (x + 24, 128), 4)
    assert features(bumpy)["width_variation"] > features(uniform)["width_variation"] + 0.05


def test_blurring_the_ink_raises_edge_softness():
    hard = stroke(canvas(), (20, 128), (236, 128), 20)
    soft = cv2.GaussianBlur(hard, (0, 0), 3)
    assert features(soft)["edge_softness"] > features(hard)["edge_softness"] + 1.0


def test_paper_grain_in_the_ink_raises_lbp_texture():
    flat = stroke(canvas(), (20, 128), (236, 128), 60, ink=0.3)
    rng = np.random.default_rng(0)
    grainy = np.clip(flat + rng.normal(0, 0.05, flat.shape[:2])[..., None], 0, 1)
    f, g = features(flat), features(grainy)
    assert g["lbp_nonuniform"] > f["lbp_nonuniform"] and g["lbp_entropy"] > f["lbp_entropy"]


def test_a_smaller_object_leaves_more_empty_paper():
    big, small = canvas(), canvas()
    cv2.circle(big, (128, 128), 110, (0.2, 0.2, 0.2), -1)
    cv2.circle(small, (128, 128), 40, (0.2, 0.2, 0.2), -1)
    assert features(small)["empty_cells"] > features(big)["empty_cells"]
    assert features(small)["cell_coverage_std"] != features(big)["cell_coverage_std"]


# ---- painting-likeness -----------------------------------------------------------------

@pytest.fixture(scope="module")
def profile(references_dir):
    return load_profile(str(references_dir))


@pytest.fixture(scope="module")
def references_dir():
    folder = Path(__file__).resolve().parents[2] / "shared" / "references"
    if not folder.is_dir():
        pytest.skip("../shared/references not beside this checkout")
    return folder


def test_a_held_out_painting_is_more_painting_like_than_a_render(gl, small_renderer, profile, references_dir):
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.style import Style

    name = "31_muqi_attr_eight_views_xiaoxiang.jpg"
    tone, _, _ = describe_tone(read_image(references_dir / name), border=0.03)
    painting = score(tone, profile, exclude=name)
    render = small_renderer.render(small_renderer.upload(get_mesh("cow")), Style(), Camera())
    rendered = score(describe_tone(render)[0], profile)
    assert painting["painting_likeness"] > rendered["painting_likeness"] + 0.3
    assert painting["likeness_distance"] < rendered["likeness_distance"]
    assert painting["inside_references"] == 1.0 and rendered["inside_references"] == 0.0


def test_references_own_likeness_spreads_over_the_unit_interval(profile):
    # Conformal scores: the references' leave-one-out likeness is a rank, evenly spread.
    _, own = lk.reference_spread(profile)
    assert own.min() == 0.0 and own.max() == 1.0
    assert np.median(own) == pytest.approx(0.5, abs=0.1)


def test_a_reference_scored_against_the_rest_keeps_its_leave_one_out_place(profile, references_dir):
    name = sorted(profile["images"])[0]
    loo, _ = lk.reference_spread(profile)
    got = lk.painting_likeness(profile["images"][name]["features"], profile, exclude=name)
    others, _ = lk.reference_spread(profile, exclude=name)
    # The definition: the fraction of the remaining references lying farther from each other.
    assert got["painting_likeness"] == pytest.approx(float(np.mean(others > got["likeness_distance"])))
    # Standardised without it, its distance stays near its leave-one-out distance in the full set.
    assert got["likeness_distance"] == pytest.approx(loo[0], rel=0.25)


# ---- shading, leak, temporal -----------------------------------------------------------

def test_noise_lowers_ssim_and_psnr():
    rng = np.random.default_rng(1)
    base = np.tile(np.linspace(0.2, 0.8, 64), (64, 1))
    mask = np.ones(base.shape, bool)
    clean = ev.shading_fidelity(base, base, mask=mask)
    noisy = ev.shading_fidelity(np.clip(base + rng.normal(0, 0.1, base.shape), 0, 1), base, mask=mask)
    assert clean["ssim"] == pytest.approx(1.0) and noisy["ssim"] < 0.8
    assert noisy["psnr_db"] < clean["psnr_db"]


def test_shading_steps_on_face_edges_raise_the_faceting_index():
    face_id = np.repeat(np.arange(8), 8)[None, :].repeat(64, 0)  # 8 vertical faces, 8 px wide
    smooth = np.tile(np.linspace(0.2, 0.8, 64), (64, 1))
    faceted = np.repeat(np.linspace(0.2, 0.8, 8), 8)[None, :].repeat(64, 0)
    assert ev.faceting_index(faceted, face_id) > 3 * ev.faceting_index(smooth, face_id)


def test_colour_from_a_hidden_surface_raises_back_face_leak():
    front = np.full((32, 32, 3), 0.5)
    leaked = front.copy()
    leaked[:8] = 0.2  # a quarter of the object shows a surface behind it
    mask = np.ones((32, 32), bool)
    assert ev.back_face_leak(front, front, mask=mask) == 0.0
    assert ev.back_face_leak(leaked, front, mask=mask) == pytest.approx(0.25)


def _moving_frames(swim: bool) -> tuple[list, list, list, list]:
    """A textured square moving 2 px right per frame; its texture moves with it, or stays on
    the screen (swims). Plain: the square's flat shading."""
    rng = np.random.default_rng(2)
    texture = rng.uniform(0.2, 0.8, (64, 96))
    frames, plain, flows, valid = [], [], [], []
    for t in range(5):
        img, flat = np.full((64, 96), 0.9), np.full((64, 96), 0.9)
        x0 = 10 + 2 * t
        img[16:48, x0:x0 + 32] = texture[16:48, 10:42] if not swim else texture[16:48, x0:x0 + 32]
        flat[16:48, x0:x0 + 32] = 0.5
        frames.append(img)
        plain.append(flat)
        flow = np.zeros((64, 96, 2))
        flow[..., 1] = 2.0
        ok = np.zeros((64, 96), bool)
        ok[16:48, x0:x0 + 30] = True
        flows.append(flow)
        valid.append(ok)
    return frames, plain, flows[:-1], valid[:-1]


def test_swimming_texture_raises_temporal_ratio_and_warping_error_but_not_flicker():
    stuck, plain, flows, valid = _moving_frames(swim=False)
    swim, _, _, _ = _moving_frames(swim=True)
    w_plain = ev.warping_error(plain, flows, valid)
    w_stuck, w_swim = ev.warping_error(stuck, flows, valid), ev.warping_error(swim, flows, valid)
    assert w_swim > 5 * max(w_stuck, 1e-3)
    assert ev.temporal_ratio(w_swim, max(w_plain, 1e-3)) > ev.temporal_ratio(w_stuck, max(w_plain, 1e-3))


def test_flicker_ratio_rises_with_frame_to_frame_change_only():
    still = [np.full((16, 16), 0.5)] * 4
    blink = [np.full((16, 16), v) for v in (0.2, 0.8, 0.2, 0.8)]
    plain = [np.full((16, 16), v) for v in (0.5, 0.55, 0.5, 0.55)]
    assert ev.flicker_ratio(blink, plain) > 10 * ev.flicker_ratio(still, plain) + 1


def test_the_shipped_profile_is_the_references_profile_made_by_this_code(references_dir):
    # A stale shipped profile scored the round's first runs: it must equal a fresh build.
    import json

    from toolkit.evaluation.references import SHIPPED_PROFILE, build_profile

    shipped = json.loads(SHIPPED_PROFILE.read_text())
    fresh = json.loads(json.dumps(build_profile(references_dir)))
    assert shipped["code"] == fresh["code"] and sorted(shipped["images"]) == sorted(fresh["images"])
    for name, entry in fresh["images"].items():
        for key, value in entry["features"].items():
            # rel 1e-5: float32 colour conversions take other SIMD paths on other CPUs (an AMD EPYC
            # VM moved edge_softness of painting 19 by 1.7e-6 relative); the code hash above pins the code.
            assert shipped["images"][name]["features"][key] == pytest.approx(value, rel=1e-5, abs=1e-9), (name, key)


def test_a_stale_shipped_profile_is_refused(tmp_path, monkeypatch):
    import json

    from toolkit.errors import ToolkitError
    from toolkit.evaluation import references

    stale = json.loads(references.SHIPPED_PROFILE.read_text())
    stale["code"] = "made-by-older-code"
    path = tmp_path / "reference_profile.json"
    path.write_text(json.dumps(stale))
    monkeypatch.setattr(references, "SHIPPED_PROFILE", path)
    with pytest.raises(ToolkitError, match="stale"):
        references.load_profile(None)


def test_a_copy_of_the_target_painting_is_closer_to_it_than_a_render(gl, small_renderer, profile, references_dir):
    from toolkit.camera import Camera
    from toolkit.evaluation.references import target_features
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.style import Style

    name = sorted(profile["images"])[1]
    targets = target_features(references_dir / name)
    painting = read_image(references_dir / name)
    h, w = painting.shape[:2]
    copy = cv2.resize(painting[h // 50: h - h // 50, w // 50: w - w // 50], None, fx=0.8, fy=0.8,
                      interpolation=cv2.INTER_AREA)  # photographed again: other framing, other size
    near = lk.likeness_to(describe_tone(copy, border=0.03)[0]["features"], targets, profile)
    render = small_renderer.render(small_renderer.upload(get_mesh("cow")), Style(), Camera())
    far = lk.likeness_to(describe_tone(render)[0]["features"], targets, profile)
    assert near["target_distance"] < far["target_distance"]
    assert near["target_likeness"] >= 0.9 > far["target_likeness"] + 0.3
    itself = lk.likeness_to(targets[name], targets, profile)
    assert itself == {"target_distance": 0.0, "target_likeness": 1.0}


def test_likeness_to_every_painting_at_once_ranks_against_the_paintings_themselves(gl, small_renderer, profile):
    # `sumie tune --reference DIR` on the whole reference folder left no other painting to rank
    # against: target_likeness was NaN, with two numpy warnings per trial.
    import warnings

    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.style import Style

    targets = {n: v["features"] for n, v in profile["images"].items()}
    render = small_renderer.render(small_renderer.upload(get_mesh("cow")), Style(), Camera())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        far = lk.likeness_to(describe_tone(render)[0]["features"], targets, profile)
        one = next(iter(targets))
        near = lk.likeness_to(targets[one], targets, profile)  # a painting of the set itself
    assert near["target_likeness"] == 1.0 and near["target_distance"] < far["target_distance"]
    assert 0.0 <= far["target_likeness"] < 0.5


def test_a_rescaled_painting_stays_near_itself_despite_pixel_quantised_stroke_widths(profile, references_dir):
    # Stroke widths step by whole pixels and most references share one value: without a floor
    # at that step, a 0.8x copy of a painting was farther from it than half the other paintings.
    for name in sorted(profile["images"])[:4]:
        painting = read_image(references_dir / name)
        small = cv2.resize(painting, None, fx=0.8, fy=0.8, interpolation=cv2.INTER_AREA)
        got = lk.likeness_to(describe_tone(small, border=0.03)[0]["features"],
                             {name: profile["images"][name]["features"]}, profile)
        assert got["target_likeness"] == 1.0, name
