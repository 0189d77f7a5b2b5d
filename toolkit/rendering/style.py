"""The style object: every parameter of the dissertation's pipeline, with defaults and ranges.

Defaults and ranges follow the AntTweakBar list of section 3.3; the dissertation gives no
numeric defaults, so ours are chosen to reproduce figure 4.1's look and are documented here.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Any

from toolkit.errors import ToolkitError


PAPER_TINTS = {"white": (1.0, 1.0, 1.0), "rice": (0.98, 0.94, 0.86), "silk": (0.87, 0.79, 0.64)}  # paper_tone
REFERENCE_ROWS = 768  # a style's pixel sizes (line_width, stroke_length) are at this frame height, scaled with it


def _num(default: float, lo: float, hi: float, doc: str) -> Any:
    return field(default=default, metadata={"range": (lo, hi), "doc": doc})


def _flag(default: bool, doc: str) -> Any:
    return field(default=default, metadata={"doc": doc})


def _choice(default: str, options: tuple[str, ...], doc: str) -> Any:
    return field(default=default, metadata={"choices": options, "doc": doc})


@dataclass(frozen=True)
class Style:
    """Parameters of the faithful pipeline (section 3.3 and listing 8)."""

    unlit_outline: float = _num(0.45, 0.0, 1.0, "Unlit Outline Thickness: eq. 3.1's u (edge threshold where unlit)")
    lit_outline: float = _num(0.3, 0.0, 1.0, "Lit Outline Thickness: eq. 3.1's l (edge threshold where lit)")
    outline_texture: bool = _flag(True, "Outline Selection: brush-stroke texture (true) or solid colour (false)")
    brush: int = _num(0, 0, 2, "which procedural brush texture draws edges (0 wet .. 2 dry)")
    solid_outline_color: float = _num(0.0, 0.0, 1.0, "Solid Outline Color (grey level) when outline_texture is off")
    wobble: float = _num(0.0, 0.0, 1.0, "Wobble Distortion: eq. 3.2 offset of the sphere-map UVs")
    cel_shader: bool = _flag(True, "Cel Shader Selection: table 3.1 cel shader (true) or tone texture (false)")
    tone_form: str = _choice("clamp", ("clamp", "min"), "eq. 2.9 tone lookup: listing 4's clamp fix or Kang's min (listing 3)")
    model_texture: bool = _flag(False, "Texture Selection: multiply by the model texture's luminance (listing 5)")
    texture_luminance: float = _num(1.0, 0.0, 4.0, "Texture Luminance: factor on the model texture's luminance")
    alpha: bool = _flag(False, "blending on (listing 6): alpha from average colour shows the paper through")
    alpha_threshold: float = _num(0.0, 0.0, 1.0, "Avg Color Alpha Threshold: colours with average <= it get alpha 1-avg (eq. 3.4)")
    alpha_skip: float = _num(0.0, 0.0, 1.0, "Alpha Threshold Skip: fragments with alpha below it are discarded (listing 7)")
    culling: bool = _flag(True, "back-face culling (listing 6)")
    nongdam: bool = _flag(False, "Park et al.'s Nong-Dam alpha term, eq. 2.10, multiplies alpha")
    listing8: bool = _flag(False, "reproduce listing 8 literally: r = 2(n.v)(n-v) with w=1 normals, tu = r.x/m + 0")
    interior: bool = _flag(True, "shade the interior; false draws it white as listing 1 does, to show edges alone")
    # Beyond the dissertation (all off by default: the defaults are the faithful pipeline).
    depth_prepass: bool = _flag(False, "shade only the front-most surface: no back faces through the paper")
    screen_edges: bool = _flag(False, "contours and creases from the depth and normal buffers, any tessellation")
    line_width: float = _num(2.5, 0.5, 16.0, "width in pixels (at 768 rows, scaled with the height) of screen-space lines and contour strokes")
    crease_angle: float = _num(60.0, 10.0, 150.0, "normals further apart than this (degrees) draw a crease line")
    stroke_brush: bool = _flag(True, "screen-space lines drawn with the brush texture along and across the stroke")
    taper: float = _num(0.6, 0.0, 1.0, "how much line ends thin out (0 = blunt)")
    pressure: float = _num(0.4, 0.0, 1.0, "how much lit parts of a line thin (brush pressure follows light)")
    bleed: float = _num(0.0, 0.0, 6.0, "ink diffusion radius in pixels at stroke and tone edges")
    granulation: float = _num(0.0, 0.0, 1.0, "paper grain modulating ink (ink settles in the fibres)")
    grain_cover: float = _num(0.0, 0.0, 1.0, "how far dense ink hides the grain (0: granulation acts on all ink alike)")
    paper_space: str = _choice("world", ("world", "screen", "object"),
                               "paper grain fixed to the world, to the screen, or on objects to their surface (turns with them)")
    atmosphere: float = _num(0.0, 0.0, 1.0, "distant objects lighter and their lines thinner (Kang et al.)")
    # The ink look (toolkit/rendering/presets.py's "ink" preset turns these on).
    contour_strokes: bool = _flag(False, "brush strokes along the mesh's linked contour, crease and boundary edges")
    thin_strokes: bool = _flag(False, "thin open parts (leaves, blades) painted as one tapered stroke each, not outlined")
    stroke_length: float = _num(160.0, 20.0, 2000.0, "pixels (at 768 rows) a stroke runs before the brush lifts")
    stroke_gaps: float = _num(0.0, 0.0, 1.0, "fraction of brush lifts left as a small gap (the rest overlap)")
    stroke_jitter: float = _num(0.0, 0.0, 0.8, "brush pressure jitter: relative width change along a stroke")
    dry_brush: float = _num(0.0, 0.0, 1.0, "dry-brush streaks along strokes, opening towards their ends")
    washes: bool = _flag(False, "soft ink washes (three layers) instead of the cel bands or the tone texture")
    wet_edge: float = _num(0.0, 0.0, 1.0, "pigment pooled at the borders of washes (wet-edge darkening)")
    turbulence: float = _num(0.0, 0.0, 1.0, "pigment turbulence: uneven wash density, fixed to the object")
    ink_max: float = _num(1.0, 0.3, 1.0, "density of the darkest ink (ink on paper in the references reaches ~0.75)")
    paper_tone: str = _choice("white", ("white", "rice", "silk"), "paper colour: the texture as is, warm rice paper, aged silk")
    paper_age: float = _num(0.0, 0.0, 1.0, "stains and foxing of old paper (the references are scans of it)")
    frame_fill: float = _num(0.0, 0.0, 0.95, "fraction of the frame height the object's bounding sphere fills (0: the view's distance)")

    @property
    def ink_effects(self) -> bool:
        """Whether ink is re-laid on the paper (shaders/ink.frag runs): bleed, granulation,
        atmosphere, screen-fixed paper, paler darkest ink, a paper tone or age."""
        return (self.bleed > 0 or self.granulation > 0 or self.atmosphere > 0 or self.paper_space != "world"
                or self.ink_max < 1.0 or self.paper_tone != "white" or self.paper_age > 0)

    @property
    def paper_tint(self) -> tuple[float, float, float]:
        """The paper's colour factor for `paper_tone` (1 for the texture as it is)."""
        return PAPER_TINTS[self.paper_tone]

    @property
    def shows_through(self) -> bool:
        """Whether a surface behind the front-most one can show: by blending (alpha) or where
        alpha skip discards. Without either a depth pre-pass (the front-only render) changes
        nothing, so the renderer skips it."""
        return self.alpha or self.alpha_skip > 0

    @property
    def post_effects(self) -> bool:
        """Whether the screen-space passes run (otherwise the image is the faithful pipeline's)."""
        return self.screen_edges or self.contour_strokes or self.ink_effects

    def __post_init__(self) -> None:
        for f in fields(self):
            check_value(f.name, getattr(self, f.name))

    def updated(self, **changes: Any) -> Style:
        """A copy with some values changed, each validated."""
        return replace(self, **changes)


STYLE_FIELDS = {f.name: f for f in fields(Style)}
# The look's parameters, what `sumie tune` searches by default: outline thresholds, brush and
# wobble, shading form, screen-space lines with their taper and pressure, bleed and paper grain.
LOOK_KEYS = ("unlit_outline", "lit_outline", "wobble", "brush", "cel_shader", "screen_edges", "line_width",
             "taper", "pressure", "bleed", "granulation")
# Keys the frame alone reads: the pre-pass and the screen-space passes run once a frame with the
# scene's effects style, so an object's own value of one of these has no effect (paper_space's
# left the object without paper). Keys both read (line_width, taper, pressure, atmosphere,
# crease_angle: each object's strokes and the frame's screen lines) are not among them.
FRAME_KEYS = ("depth_prepass", "screen_edges", "contour_strokes", "stroke_brush", "dry_brush", "bleed",
              "granulation", "grain_cover", "ink_max", "paper_space", "paper_tone", "paper_age")


def check_value(key: str, value: Any) -> None:
    """Raise a ToolkitError naming `key` if the value has the wrong type or is out of range."""
    f = STYLE_FIELDS[key]
    expected = f.type if isinstance(f.type, type) else {"float": float, "int": int, "bool": bool, "str": str}[f.type]
    if expected is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, expected) or (expected is not bool and isinstance(value, bool)):
        raise ToolkitError(f"style.{key}", f"expected {expected.__name__}, got {value!r}")
    if "range" in f.metadata:
        lo, hi = f.metadata["range"]
        if not lo <= value <= hi:
            raise ToolkitError(f"style.{key}", f"value {value} out of range [{lo}, {hi}]")
    if "choices" in f.metadata and value not in f.metadata["choices"]:
        raise ToolkitError(f"style.{key}", f"value {value!r} not one of {', '.join(f.metadata['choices'])}")


def parse_value(key: str, text: str) -> Any:
    """Parse a `--set key=value` string into the field's type."""
    if key not in STYLE_FIELDS:
        raise ToolkitError(f"style.{key}", f"unknown style key (known: {', '.join(STYLE_FIELDS)})")
    kind = STYLE_FIELDS[key].type
    kind = kind.__name__ if isinstance(kind, type) else kind
    try:
        if kind == "bool":
            lowered = text.strip().lower()
            if lowered not in {"true", "false", "1", "0", "on", "off"}:
                raise ValueError
            return lowered in {"true", "1", "on"}
        return {"float": float, "int": int, "str": str}[kind](text)
    except ValueError:
        raise ToolkitError(f"style.{key}", f"cannot parse {text!r} as {kind}") from None


def style_from_pairs(pairs: list[str], base: Style | None = None) -> Style:
    """Apply `key=value` strings to a style (the CLI's --set)."""
    changes: dict[str, Any] = {}
    for pair in pairs:
        if "=" not in pair:
            raise ToolkitError(f"--set {pair}", "expected key=value")
        key, text = pair.split("=", 1)
        changes[key.strip()] = parse_value(key.strip(), text)
    return replace(base or Style(), **changes)


def style_from_dict(values: dict[str, Any], where: str = "style") -> Style:
    """Build a style from a mapping (a TOML table); unknown keys are errors naming `where`."""
    unknown = [k for k in values if k not in STYLE_FIELDS]
    if unknown:
        raise ToolkitError(f"{where}.{unknown[0]}", f"unknown style key (known: {', '.join(STYLE_FIELDS)})")
    return Style(**values)
