"""The `sumie` command: one subcommand per stage; user errors print one line and exit 2."""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from pathlib import Path

from toolkit.errors import ToolkitError


class Parser(argparse.ArgumentParser):
    """argparse with the toolkit's error form: one line `sumie: error: WHERE: PROBLEM`, exit 2."""

    def error(self, message: str) -> None:  # argparse's own prints the usage block first
        self.exit(2, f"sumie: error: {message}\n")


def count(minimum: int):
    """An argparse type: an int of at least `minimum`."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        return value
    return parse


def _vec3(text: str) -> tuple[float, float, float]:
    try:
        x, y, z = (float(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected x,y,z, got {text!r}") from None
    return x, y, z


def _add_view_args(p: argparse.ArgumentParser) -> None:
    from toolkit.camera import Camera, Light

    cam, light = Camera(), Light()
    p.add_argument("--width", type=count(1), default=1024)
    p.add_argument("--height", type=count(1), default=768)
    p.add_argument("--yaw", type=float, default=cam.yaw, help="degrees about the vertical axis")
    p.add_argument("--pitch", type=float, default=cam.pitch, help="degrees above the horizon")
    p.add_argument("--distance", type=float, default=cam.distance, help="in unit-box sizes")
    p.add_argument("--fov", type=float, default=cam.fov, help="vertical field of view, degrees")
    p.add_argument("--light", type=_vec3, default=light.position, help="world position x,y,z")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="style parameter")
    p.add_argument("--texture", action="append", default=[], metavar="NAME=PNG",
                   help="replace a procedural texture (paper, tone, brush-0..2) with an image file")


def texture_overrides(pairs: list[str]) -> dict:
    """`--texture NAME=PATH` pairs as {name: RGB array}; unknown names and unreadable files fail."""
    from toolkit import textures

    known = set(textures.RENDERER_TEXTURES)
    out = {}
    for pair in pairs:
        name, _, path = pair.partition("=")
        if name not in known or not path:
            raise ToolkitError(f"--texture {pair}", f"expected NAME=PATH with NAME one of {', '.join(sorted(known))}")
        out[name] = textures.load_texture(path)
    return out


def _camera(args: argparse.Namespace):
    from toolkit.camera import Camera, Light

    check_size(args.width, args.height)
    try:
        return Camera(yaw=args.yaw, pitch=args.pitch, distance=args.distance, fov=args.fov), Light(args.light)
    except ToolkitError as exc:
        raise ToolkitError("--" + exc.where.split(".")[-1].replace("position", "light"), exc.problem) from None


def check_size(width: int, height: int) -> None:
    """Framebuffer sizes every command accepts (the GL limit of the drivers we run on)."""
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise ToolkitError("--width/--height", f"{width}x{height} not within 16..8192")


def cmd_meshes(args: argparse.Namespace) -> None:
    from toolkit.catalog import ENTRIES, get_mesh

    print(f"{'name':24} {'vertices':>9} {'gpu verts':>9} {'faces':>9}  uv  {'normals':16} source")
    for name in ENTRIES:
        m = get_mesh(name)
        print(f"{name:24} {m.position_count:9d} {m.vertex_count:9d} {m.face_count:9d}  "
              f"{'yes' if m.uvs is not None else 'no ':3} {m.normals_from:16} {m.source}")


def cmd_textures(args: argparse.Namespace) -> None:
    from toolkit import textures
    from toolkit.images import write_png

    for name, build in textures.catalogue().items():
        path = Path(args.output) / f"{name}.png"
        write_png(path, build())
        print(path)


def cmd_render(args: argparse.Namespace) -> None:
    from toolkit.catalog import get_mesh
    from toolkit.gl import create_context
    from toolkit.images import check_output, write_png
    from toolkit.renderer import Renderer, SceneObject
    from toolkit.scene import load_scene
    from toolkit.style import style_from_pairs

    check_output(args.output)
    style = style_from_pairs(args.set)
    camera, light = _camera(args)
    renderer = Renderer(create_context(), args.width, args.height, texture_set=texture_overrides(args.texture))
    if args.mesh.endswith(".toml"):
        placements, effects = load_scene(args.mesh, style)
        objects = [SceneObject(renderer.upload(get_mesh(p.mesh)), p.style, p.model) for p in placements]
        renderer.draw_scene(objects, camera, light, effects)
        write_png(args.output, renderer.read())
        print(f"{args.output}: scene of {len(objects)} objects, {args.width}x{args.height}")
        return
    mesh = get_mesh(args.mesh)
    write_png(args.output, renderer.render(renderer.upload(mesh), style, camera, light))
    print(f"{args.output}: {mesh.name}, {mesh.position_count} vertices, normals {mesh.normals_from}, "
          f"{args.width}x{args.height}")


def cmd_bench(args: argparse.Namespace) -> None:
    from toolkit.bench import bench_meshes

    style_pairs = args.set
    camera, light = _camera(args)
    for row in bench_meshes(args.meshes, style_pairs, camera, light, args.width, args.height,
                            frames=args.frames, warmup=args.warmup, texture_set=texture_overrides(args.texture)):
        print(f"{row['mesh']:24} {row['vertices']:9d} vertices  median {row['median_ms']:9.2f} ms/frame  "
              f"({row['fps']:.1f} fps, {row['frames']} frames, {row['renderer']})")


def build_parser() -> argparse.ArgumentParser:
    from toolkit import __version__

    parser = Parser(prog="sumie", description="Real-time sumi-e rendering toolkit")
    parser.add_argument("--version", action="version", version=f"sumie {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, dest="log_verbose",
                        help="more messages (-v: each step, -vv: debug)")
    parser.add_argument("-q", action="store_true", dest="log_quiet", help="errors only")
    sub = parser.add_subparsers(dest="command", required=True)

    sub.add_parser("meshes", help="list the mesh catalogue").set_defaults(func=cmd_meshes)

    p = sub.add_parser("textures", help="write the procedural textures as PNG")
    p.add_argument("-o", "--output", required=True)
    p.set_defaults(func=cmd_textures)

    p = sub.add_parser("render", help="render a catalogue mesh or a mesh file")
    p.add_argument("mesh")
    p.add_argument("-o", "--output", required=True)
    _add_view_args(p)
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("bench", help="median GPU-synchronised frame time per mesh")
    p.add_argument("meshes", nargs="+")
    p.add_argument("--frames", type=count(1), default=60)
    p.add_argument("--warmup", type=count(0), default=5)
    _add_view_args(p)
    p.set_defaults(func=cmd_bench)

    for name in COMMAND_MODULES:
        importlib.import_module(f"toolkit.{name}").register(sub)
    return parser


# Modules that add their own subcommands: each has register(subparsers), called as the parser
# is built (the viewer's window libraries load only when `sumie view` runs).
COMMAND_MODULES = ("compare", "references", "likeness_validation", "runcli", "animate", "viewer")


def configure_logging(verbose: int, quiet: bool) -> None:
    """The toolkit's loggers ("sumie.*") to stderr: warnings by default, -v info, -vv debug, -q errors."""
    import logging

    level = logging.ERROR if quiet else (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
    logger = logging.getLogger("sumie")
    logger.setLevel(level)
    if not logger.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("sumie: %(message)s"))
        logger.addHandler(handler)
    if quiet:
        warnings.simplefilter("ignore")


def main(argv: list[str] | None = None) -> int:
    """Entry point: run a subcommand; a ToolkitError is one line on stderr and exit status 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    configure_logging(args.log_verbose, args.log_quiet)
    warnings.formatwarning = lambda msg, *a, **k: f"warning: {msg}\n"
    try:
        args.func(args)
    except ToolkitError as exc:
        print(f"sumie: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sumie: interrupted", file=sys.stderr)
        return 130
    return 0
