"""Golden images at 128x96, compared only on llvmpipe.

Tolerance: at most 0.5% of pixels may differ by more than 8 levels in any channel (llvmpipe
JIT-compiles for the host CPU, so low bits vary between machines). Regenerate with
`pytest --regen-golden`; a failure writes a x8 magnified diff to tests/_failures/.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from toolkit.camera import Camera
from toolkit.images import write_png
from toolkit.mesh.catalog import get_mesh
from toolkit.rendering.presets import preset_style
from toolkit.rendering.renderer import Renderer
from toolkit.rendering.style import Style

GOLDEN = Path(__file__).parent / "golden"
FAILURES = Path(__file__).parent / "_failures"
CASES = {
    "bunny-cel": ("bunny", Style()),
    "bunny-tone-alpha": ("bunny", Style(cel_shader=False, alpha=True, alpha_threshold=0.9, alpha_skip=0.05)),
    "sphere482-texture": ("sphere-482", Style(cel_shader=False, model_texture=True, texture_luminance=2.0)),
    "airplane-listing8-wobble": ("cartoon-airplane", Style(listing8=True, wobble=0.6, brush=2)),
    "bamboo-solid-min": ("bamboo", Style(outline_texture=False, solid_outline_color=0.3, cel_shader=False,
                                         tone_form="min")),
    # The screen-space passes (ink.frag and strokes.frag drawn once per pixel class; world and object paper),
    # made with the code before the pixel classes (934dd61).
    "bunny-full": ("bunny", Style(depth_prepass=True, screen_edges=True, bleed=2.0, granulation=0.5)),
    "bamboo-ink": ("bamboo", preset_style("ink")),
    "cow-ink-world-paper": ("cow", preset_style("ink", paper_space="world", screen_edges=True)),
    # Lines alone (no ink pass): the brush's draw only, and with contour strokes the draw without it too.
    "airplane-lines": ("cartoon-airplane", Style(depth_prepass=True, screen_edges=True)),
    "cow-lines-strokes": ("cow", Style(depth_prepass=True, screen_edges=True, contour_strokes=True)),
}


@pytest.fixture(scope="module")
def golden_renderer(ctx):
    return Renderer(ctx, 128, 96)


@pytest.mark.parametrize("case", list(CASES))
def test_golden(gl, golden_renderer, is_llvmpipe, request, case):
    if not is_llvmpipe:
        pytest.skip("golden images are compared on llvmpipe only")
    name, style = CASES[case]
    image = golden_renderer.render(golden_renderer.upload(get_mesh(name)), style, Camera())
    path = GOLDEN / f"{case}.png"
    if request.config.getoption("--regen-golden"):
        write_png(path, image)
    expected = cv2.imread(str(path))[:, :, ::-1]
    diff = np.abs(image.astype(int) - expected.astype(int)).max(-1)
    bad = float((diff > 8).mean())
    if bad > 0.005:
        write_png(FAILURES / f"{case}-diff.png", np.clip(diff * 8, 0, 255).astype(np.uint8)[..., None].repeat(3, 2))
        write_png(FAILURES / f"{case}-actual.png", image)
    assert bad <= 0.005, f"{bad:.2%} of pixels differ by > 8 levels (see tests/_failures/)"
