"""Named starting points for a style: `faithful` (the dissertation's pipeline, the Style
defaults) and `ink` (strokes along contours, washes, empty paper). A preset is a base that
single keys (`--set`, a config's [style]) refine; it is never a second renderer.
"""

from __future__ import annotations

from typing import Any

from toolkit.errors import ToolkitError
from toolkit.rendering.style import Style

PRESETS: dict[str, dict[str, Any]] = {
    "faithful": {},
    "ink": {
        # No N.V band (the sphere-mapped brush read as chrome): strokes along the contours instead.
        "unlit_outline": 0.0, "lit_outline": 0.0, "depth_prepass": True,
        "contour_strokes": True, "thin_strokes": True, "line_width": 9.0, "taper": 0.8, "pressure": 0.45,
        "stroke_jitter": 0.7,
        "stroke_length": 220.0, "stroke_gaps": 0.15, "brush": 2, "dry_brush": 0.9, "crease_angle": 50.0,
        # Three soft washes with pooled edges, not ten bands; pigment unevenness; paper grain.
        "washes": True, "wet_edge": 0.6, "turbulence": 0.5, "bleed": 3.0, "granulation": 1.0, "grain_cover": 0.7,
        # Ink as scanned paintings hold it, paler with distance, on warm paper, the object small.
        "ink_max": 0.85, "atmosphere": 0.3, "paper_tone": "rice", "paper_age": 0.8, "paper_space": "object",
        "frame_fill": 0.75,
    },
}
DEFAULT = "ink"  # render, view and animate: the best look; reproductions name "faithful"


def preset_style(name: str, **changes: Any) -> Style:
    """The preset's style with `changes` on top (each validated)."""
    if name not in PRESETS:
        raise ToolkitError("preset", f"unknown preset {name!r} (known: {', '.join(PRESETS)})")
    return Style(**{**PRESETS[name], **changes})
