"""What every command shares: the one-line error parser, argument types, view and light
arguments, texture overrides and logging."""

from __future__ import annotations

import argparse
from pathlib import Path
import warnings

from toolkit.errors import ToolkitError
from toolkit.rendering.presets import DEFAULT as DEFAULT_PRESET
from toolkit.rendering.presets import PRESETS


class Parser(argparse.ArgumentParser):
    """argparse with the toolkit's error form: one line `sumie: error: WHERE: PROBLEM`, exit 2."""

    def error(self, message: str) -> None:  # argparse's own prints the usage block first
        self.exit(2, f"sumie: error: {message}\n")


def count(minimum: int, most: int | None = None):
    """An argparse type: an int of at least `minimum` (and at most `most`)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        if most is not None and value > most:
            raise argparse.ArgumentTypeError(f"must be <= {most:,}, got {value:,}")
        return value
    return parse


def timed_frames(minimum: int = 1):
    """An argparse type: how many frames to time (or warm up), minimum..MAX_TIMED_FRAMES (the
    limit imported only when the option is given: the parser is built at every start)."""
    def parse(text: str) -> int:
        from toolkit.limits import MAX_TIMED_FRAMES

        return count(minimum, MAX_TIMED_FRAMES)(text)
    return parse


def fraction(text: str) -> float:
    """An argparse type: a number in [0, 1] (a score such as edge F1)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0.0 <= value <= 1.0:  # NaN fails too
        raise argparse.ArgumentTypeError(f"must be in 0..1, got {text}")
    return value


def indices(text: str) -> tuple[int, ...]:
    """An argparse type: comma-separated device indices, e.g. 0,1,2,3."""
    try:
        values = tuple(int(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected indices like 0,1, got {text!r}") from None
    if any(v < 0 for v in values) or len(set(values)) != len(values):
        raise argparse.ArgumentTypeError(f"expected distinct indices >= 0, got {text!r}")
    return values


def add_engine(p: argparse.ArgumentParser) -> None:
    """--engine, --workers, --address, --egl-devices: where cells run."""
    p.add_argument("--engine", choices=("local", "dask"), default="local",
                   help="local: this machine's processes; dask: a Dask cluster (local unless --address)")
    p.add_argument("--workers", type=count(1), default=1, help="processes (local) or local-cluster workers (dask)")
    p.add_argument("--address", help="a running Dask scheduler to join, e.g. tcp://head:8786")
    p.add_argument("--egl-devices", type=indices, default=(), metavar="I,J,...",
                   help="dask local cluster: one worker per EGL device (GPU), e.g. 0,1,2,3")


def engine_from_args(args: argparse.Namespace):
    from toolkit.experiment.engines import Engine

    return Engine(args.engine, args.workers, args.address, args.egl_devices)


def vec3(text: str) -> tuple[float, float, float]:
    try:
        x, y, z = (float(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected x,y,z, got {text!r}") from None
    return x, y, z


def add_view_args(p: argparse.ArgumentParser) -> None:
    from toolkit.camera import Camera, Light

    cam, light = Camera(), Light()
    p.add_argument("--width", type=count(1), default=1024)
    p.add_argument("--height", type=count(1), default=768)
    p.add_argument("--yaw", type=float, default=cam.yaw, help="degrees about the vertical axis")
    p.add_argument("--pitch", type=float, default=cam.pitch, help="degrees above the horizon")
    p.add_argument("--distance", type=float, default=None,
                   help=f"in unit-box sizes (default: framed by the style's frame_fill, else {cam.distance:g})")
    p.add_argument("--fov", type=float, default=cam.fov, help="vertical field of view, degrees")
    p.add_argument("--light", type=vec3, default=light.position, help="world position x,y,z")
    p.add_argument("--preset", choices=tuple(PRESETS), default=None,
                   help=f"the style's base (default: the --config's preset, else {DEFAULT_PRESET}; "
                        "faithful = the dissertation)")
    p.add_argument("--config", metavar="TOML", help="start from the [style] table of a config (e.g. a tune's best.toml)")
    p.add_argument("--seed", type=seed_arg, default=None,
                   help="the paper's and brushes' seed (default: the --config's seed, else 0)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="style parameter (over --config)")
    p.add_argument("--texture", action="append", default=[], metavar="NAME=PNG",
                   help="replace a procedural texture (paper, tone, brush-0..2) with an image file")


def style_from_args(args: argparse.Namespace):
    """The preset (--preset, else --config's, else the default), --config's [style] table on
    it, then --set pairs on top."""
    from toolkit.files import read_toml
    from toolkit.rendering.presets import preset_style
    from toolkit.rendering.style import style_from_dict, style_from_pairs

    if not args.config:
        return style_from_pairs(args.set, preset_style(args.preset or DEFAULT_PRESET))
    data = read_toml(Path(args.config), "config")
    table = data.get("style", {})
    if not isinstance(table, dict):
        raise ToolkitError(f"{args.config}: style", "expected a table of style keys")
    preset = args.preset or data.get("preset", DEFAULT_PRESET)
    try:
        style_from_dict(table)  # one line naming an unknown or bad key
        base = preset_style(preset if isinstance(preset, str) else repr(preset), **table)
    except ToolkitError as exc:
        raise ToolkitError(f"{args.config}: {exc.where}", exc.problem) from None
    return style_from_pairs(args.set, base)


def seed_arg(text: str) -> int:
    """An argparse type: a seed as the texture generators take it."""
    from toolkit.mesh.textures import check_seed

    try:
        return check_seed(int(text))
    except (ValueError, ToolkitError):
        raise argparse.ArgumentTypeError(f"expected an int in 0..2^32-1, got {text!r}") from None


def seed_from_args(args: argparse.Namespace) -> int:
    """--seed, else the --config's seed (a tune's best.toml renders as its trial did), else 0."""
    from toolkit.files import read_toml
    from toolkit.mesh.textures import check_seed

    if args.seed is not None:
        return args.seed
    if not args.config:
        return 0
    try:
        return check_seed(read_toml(Path(args.config), "config").get("seed", 0))
    except ToolkitError as exc:
        raise ToolkitError(f"{args.config}: {exc.where}", exc.problem) from None


def texture_overrides(pairs: list[str]) -> dict:
    """`--texture NAME=PATH` pairs as {name: RGB array}; unknown names and unreadable files fail."""
    from toolkit.mesh import textures

    known = set(textures.RENDERER_TEXTURES)
    out = {}
    for pair in pairs:
        name, _, path = pair.partition("=")
        if name not in known or not path:
            raise ToolkitError(f"--texture {pair}", f"expected NAME=PATH with NAME one of {', '.join(sorted(known))}")
        out[name] = textures.load_texture(path)
    return out


def camera_from_args(args: argparse.Namespace, style=None, radius: float | None = None, points=None):
    """The view and light of the arguments; without --distance, a style with frame_fill frames a
    sphere of `radius` (a unit-box mesh's by default) or, given world `points`, their view."""
    from toolkit.camera import UNIT_RADIUS, Camera, Light, framed, framed_view

    check_size(args.width, args.height)
    try:
        camera = Camera(yaw=args.yaw, pitch=args.pitch, fov=args.fov,
                        **({} if args.distance is None else {"distance": args.distance}))
        light = Light(args.light)
    except ToolkitError as exc:
        raise ToolkitError("--" + exc.where.split(".")[-1].replace("position", "light"), exc.problem) from None
    if args.distance is None and style is not None and style.frame_fill > 0:
        camera = (framed_view(camera, points, style.frame_fill, args.width / args.height, args.mesh) if points is not None
                  else framed(camera, UNIT_RADIUS if radius is None else radius, style.frame_fill))
    return camera, light


def check_size(width: int, height: int) -> None:
    """Framebuffer sizes every command accepts (the GL limit of the drivers we run on)."""
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise ToolkitError("--width/--height", f"{width}x{height} not within 16..8192")


def configure_logging(verbose: int, quiet: bool) -> None:
    """The toolkit's loggers ("sumie.*") to stderr: warnings by default, -v info, -vv debug, -q errors."""
    from toolkit import log

    log.configure(verbose, quiet)
    if quiet:
        warnings.simplefilter("ignore")
