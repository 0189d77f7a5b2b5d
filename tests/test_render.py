"""The faithful renderer: shader switches, uniform sync and numeric checks of the dissertation's claims."""

from __future__ import annotations

import itertools
import math
import re

import numpy as np
import pytest

from toolkit.camera import Camera, Light
from toolkit.errors import ToolkitError
from toolkit.mesh.catalog import get_mesh
from toolkit.rendering.paths import StrokeStyle
from toolkit.rendering.renderer import style_defines
from toolkit.rendering.shaders import SHADER_DIR, switches_of, with_defines
from toolkit.rendering.style import STYLE_FIELDS, Style

TABLE_3_1 = [(0.6, 1.0), (0.525, 0.89), (0.475, 0.8), (0.4, 0.737), (0.325, 0.6235), (0.275, 0.43),
             (0.2, 0.321), (0.125, 0.2313), (0.075, 0.098), (-math.inf, 0.0)]
SWITCHES = list(style_defines(Style(), True, True))


@pytest.mark.parametrize("bits", list(itertools.product((0, 1), repeat=len(SWITCHES))))
def test_every_switch_combination_compiles(gl, small_renderer, bits):
    switches = dict(zip(SWITCHES, bits))
    program = small_renderer.programs.compile("sumie.vert", "sumie.frag", switches)
    assert "frag_color" not in program  # outputs are not uniforms; the program linked
    # The light sets outline thickness and shading: without either (edges alone, no N.V band)
    # the compiler drops it.
    assert "view" in program and ("light_pos" in program) == bool(switches["OUTLINE"] or switches["INTERIOR"])
    program.release()


@pytest.mark.parametrize("vert, frag", [("post.vert", "strokes.frag"), ("post.vert", "ink.frag"),
                                        ("skybox.vert", "skybox.frag")])
def test_every_post_pass_switch_combination_compiles(gl, small_renderer, vert, frag):
    # The passes' style switches are defines (llvmpipe runs both sides of a uniform branch):
    # each of their combinations must build, whichever a style picks.
    names = sorted(switches_of((SHADER_DIR / frag).read_text()))
    assert names
    for bits in itertools.product((0, 1), repeat=len(names)):
        small_renderer.programs.compile(vert, frag, dict(zip(names, bits))).release()


def test_missing_define_is_a_compile_error(gl, small_renderer):
    with pytest.raises(ToolkitError, match="OUTLINE_TEXTURE must be defined"):
        small_renderer.programs.compile("sumie.vert", "sumie.frag", {"CEL_SHADER": 1})


def test_unknown_define_is_an_error():
    src = (SHADER_DIR / "sumie.frag").read_text()
    with pytest.raises(ToolkitError, match="unknown define"):
        with_defines(src, {"NO_SUCH_SWITCH": 1}, SHADER_DIR / "sumie.frag")


def test_style_keys_and_shader_uniforms_stay_in_sync(small_renderer):
    src = (SHADER_DIR / "sumie.vert").read_text() + (SHADER_DIR / "sumie.frag").read_text()
    declared = set(re.findall(r"^uniform\s+\w+\s+(\w+);", src, re.MULTILINE))
    provided = set(small_renderer.frame_uniforms(Style(), Camera(), Light(), np.eye(4)))
    assert declared == provided
    post_src = "".join((SHADER_DIR / f).read_text() for f in ("edges.frag", "strokes.frag", "ink.frag", "path.frag"))
    post_declared = set(re.findall(r"^uniform\s+\w+\s+(\w+);", post_src, re.MULTILINE))
    post_styles = {"line_width": "line_width", "crease_angle": "crease_cos", "taper": "taper",
                   "pressure": "pressure", "bleed": "bleed", "granulation": "granulation", "grain_cover": "grain_cover",
                   "atmosphere": "atmosphere", "ink_max": "ink_max", "paper_age": "paper_age",
                   "dry_brush": "dry"}
    assert set(post_styles.values()) <= post_declared
    # Post-pass switches are defines (llvmpipe runs both sides of a uniform branch).
    post_switches = {"paper_space": "PAPER_SCREEN", "stroke_brush": "STROKE_BRUSH", "screen_edges": "SCREEN_EDGES"}
    assert set(post_switches.values()) <= switches_of(post_src)
    post_styles.update(post_switches)
    # Stroke geometry is built on the CPU (paths.StrokeStyle); framing moves the camera.
    cpu_styles = {"stroke_jitter": "jitter", "stroke_length": "length", "stroke_gaps": "gaps"}
    assert set(cpu_styles.values()) <= set(StrokeStyle.__dataclass_fields__)
    numeric_styles = ({k for k, f in STYLE_FIELDS.items() if f.type == "float"} - set(post_styles) - set(cpu_styles)
                      - {"frame_fill"})
    assert numeric_styles <= declared
    switch_styles = {"outline_texture", "cel_shader", "tone_form", "model_texture", "nongdam", "listing8", "interior",
                     "washes"}
    gl_state_styles = {"alpha", "culling", "brush", "depth_prepass", "contour_strokes", "paper_tone", "thin_strokes"}
    assert set(STYLE_FIELDS) == (numeric_styles | switch_styles | gl_state_styles | set(post_styles) | set(cpu_styles)
                                 | {"frame_fill"})


def _sphere_intensity(camera: Camera, light: Light, w: int, h: int, radius: float = 0.5):
    """Analytic n.l and n.v per pixel for the unit-box sphere, NaN off the sphere."""
    ys, xs = np.mgrid[0:h, 0:w]
    t = math.tan(math.radians(camera.fov) / 2)
    d_view = np.stack([((xs + 0.5) / w * 2 - 1) * t * w / h, (1 - (ys + 0.5) / h * 2) * t, -np.ones_like(xs, float)], -1)
    rot = camera.view()[:3, :3]
    d = d_view @ rot  # rows: R^T d
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    eye = camera.eye()
    b = d @ eye
    disc = b * b - (eye @ eye - radius * radius)
    hit = disc > 0
    s = -b - np.sqrt(np.where(hit, disc, 0))
    p = eye + s[..., None] * d
    n = p / radius
    lvec = np.asarray(light.position) - p
    lvec /= np.linalg.norm(lvec, axis=-1, keepdims=True)
    n_dot_l = np.where(hit, (n * lvec).sum(-1), np.nan)
    n_dot_v = np.where(hit, -(n * d).sum(-1), np.nan)
    return n_dot_l, n_dot_v


def _expected_cel(intensity: np.ndarray) -> np.ndarray:
    out = np.zeros_like(intensity)
    for threshold, grey in reversed(TABLE_3_1):
        out = np.where(intensity > threshold, grey, out)
    return out


def test_cel_sphere_shows_table_3_1_greys_in_their_bands(gl, small_renderer):
    cam, light = Camera(yaw=0, pitch=0, distance=1.6), Light((1.0, 1.0, 1.2))
    style = Style(unlit_outline=0.0, lit_outline=0.0)  # no edges: interior only
    image = small_renderer.render(small_renderer.upload(get_mesh("sphere-58082")), style, cam, light)
    n_dot_l, n_dot_v = _sphere_intensity(cam, light, small_renderer.width, small_renderer.height)
    grey = image[..., 0].astype(float) / 255
    thresholds = np.array([t for t, _ in TABLE_3_1[:-1]])
    near_boundary = np.abs(n_dot_l[..., None] - thresholds).min(-1) < 0.02
    inside = ~np.isnan(n_dot_l) & (n_dot_v > 0.1) & ~near_boundary
    levels = np.array([g for _, g in TABLE_3_1])
    # Only table 3.1's ten greys appear on the sphere (within 1/255 rounding).
    on_sphere = ~np.isnan(n_dot_l) & (n_dot_v > 0.1)
    assert (np.abs(grey[on_sphere][:, None] - levels).min(-1) <= 1.5 / 255).all()
    # And each pixel's grey is the one table 3.1 gives for its analytic intensity: >= 99%.
    match = np.abs(grey[inside] - _expected_cel(n_dot_l[inside])) <= 1.5 / 255
    assert match.mean() >= 0.99
    assert len(np.unique(np.round(grey[inside] * 255))) >= 8  # the view spans most of the bands


def test_edges_widen_as_threshold_grows(gl, small_renderer):
    # Figure 3.2: epsilon 0.2, 0.5, 0.7, 1.0; edges drawn solid 0.5 grey (no table 3.1 grey is near it).
    gpu = small_renderer.upload(get_mesh("bunny"))
    mask = small_renderer.gbuffer(gpu, Camera()).mask
    fractions = []
    for eps in (0.2, 0.5, 0.7, 1.0):
        style = Style(unlit_outline=eps, lit_outline=eps, outline_texture=False, solid_outline_color=0.5)
        img = small_renderer.render(gpu, style, Camera())
        fractions.append((np.abs(img[..., 0].astype(int) - 128) <= 1)[mask].mean())
    assert all(a < b for a, b in zip(fractions, fractions[1:]))
    assert fractions[0] > 0.02 and fractions[-1] > 0.97  # at 1.0 the whole image darkens


def test_min_tone_form_is_lighter_than_clamp_in_dark_regions(gl, small_renderer):
    gpu = small_renderer.upload(get_mesh("bunny"))
    cam = Camera()
    mask = small_renderer.gbuffer(gpu, cam).mask
    clamp = small_renderer.render(gpu, Style(cel_shader=False, tone_form="clamp"), cam)[..., 0].astype(float)
    minf = small_renderer.render(gpu, Style(cel_shader=False, tone_form="min"), cam)[..., 0].astype(float)
    dark = mask & (clamp < 20)
    assert dark.sum() > 100
    assert minf[dark].mean() - clamp[dark].mean() > 60  # negative intensities wrap to light tones


def _leak(renderer, gpu, style, cam) -> float:
    mask = renderer.gbuffer(gpu, cam).mask
    shown = renderer.render(gpu, style, cam).astype(int)
    front = renderer.render(gpu, style, cam, front_only=True).astype(int)
    return float((np.abs(shown - front).max(-1) > 8)[mask].mean())


def test_back_faces_show_through_alpha_without_culling(gl, small_renderer):
    gpu = small_renderer.upload(get_mesh("bunny"))
    cam = Camera(yaw=60)
    alpha = Style(alpha=True, alpha_threshold=0.95, alpha_skip=0.1, culling=False)
    leak_off = _leak(small_renderer, gpu, alpha, cam)
    leak_on = _leak(small_renderer, gpu, alpha.updated(culling=True), cam)
    assert leak_off > 0.02
    assert leak_on < leak_off


def test_a_cameras_view_is_made_once_and_not_shared():
    """The view matrix is kept per camera (a frame asks for it five times): each call returns
    it afresh, so a caller that edits its copy (ray_matrix drops the translation) changes no
    other's, and it is the orbit's look-at matrix: the eye maps to the origin, the origin
    onto the -z axis at the orbit distance."""
    from toolkit.camera import Camera

    camera = Camera(yaw=40.0, pitch=25.0, distance=2.0)
    first = camera.view()
    first[:3, 3] = 0.0
    view = camera.view()
    assert not np.array_equal(first, view) and np.array_equal(view, Camera(yaw=40.0, pitch=25.0, distance=2.0).view())
    assert np.allclose(view @ [*camera.eye(), 1.0], [0, 0, 0, 1], atol=1e-12)
    assert np.allclose(view @ [0, 0, 0, 1.0], [0, 0, -2.0, 1], atol=1e-12)
    assert np.allclose(view[:3, :3] @ view[:3, :3].T, np.eye(3), atol=1e-12)
