"""Simple animation: turntable, camera orbit path or moving light, exported as GIF or MP4
(imageio; MP4 through its ffmpeg plugin)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np

from toolkit.camera import Camera, Light, rotation_y
from toolkit.errors import ToolkitError
from toolkit.files import atomic_path

MODES = ("turntable", "orbit", "light")


def frame_params(mode: str, n: int, camera: Camera, light: Light) -> Iterator[tuple[Camera, Light, np.ndarray]]:
    """Camera, light and model rotation for each of `n` frames of one full cycle."""
    if mode not in MODES:
        raise ToolkitError("--mode", f"{mode!r} not one of {', '.join(MODES)}")
    for i in range(n):
        t = i / n
        if mode == "turntable":
            yield camera, light, rotation_y(360.0 * t)
        elif mode == "orbit":  # a path: once round, rising and falling, moving in and out
            yield (replace(camera, yaw=camera.yaw + 360.0 * t, pitch=camera.pitch + 15.0 * math.sin(2 * math.pi * t),
                           distance=camera.distance * (1 + 0.15 * math.sin(4 * math.pi * t))), light, np.eye(4))
        else:
            p = (rotation_y(360.0 * t) @ [*light.position, 1.0])[:3]
            yield camera, Light(tuple(map(float, p))), np.eye(4)


def write_video(path: Path, frames: list[np.ndarray], fps: int) -> None:
    """GIF or MP4 by extension, written to a temporary name and renamed."""
    import imageio.v2 as imageio

    suffix = path.suffix.lower()
    if suffix not in {".gif", ".mp4"}:
        raise ToolkitError(str(path), "animation output must be .gif or .mp4")
    with atomic_path(path) as tmp:
        if suffix == ".gif":
            imageio.mimsave(tmp, frames, duration=1000 / fps, loop=0)
        else:
            imageio.mimsave(tmp, frames, fps=fps, macro_block_size=8, codec="libx264", quality=7)


def cmd_animate(args: argparse.Namespace) -> None:
    from toolkit.catalog import get_mesh
    from toolkit.cli import _camera, texture_overrides
    from toolkit.gl import create_context
    from toolkit.renderer import Renderer, SceneObject
    from toolkit.scene import load_scene
    from toolkit.style import style_from_pairs

    if args.frames < 2:
        raise ToolkitError("--frames", "an animation needs at least 2 frames")
    if Path(args.output).suffix.lower() not in {".gif", ".mp4"}:
        raise ToolkitError(args.output, "animation output must be .gif or .mp4")
    camera, light = _camera(args)
    base = style_from_pairs(args.set)
    renderer = Renderer(create_context(), args.width, args.height, texture_set=texture_overrides(args.texture))
    if args.mesh.endswith(".toml"):
        placements, effects = load_scene(args.mesh, base)
    else:
        from toolkit.scene import Placement

        placements, effects = [Placement(args.mesh, np.eye(4), base)], base
    gpus = [renderer.upload(get_mesh(p.mesh)) for p in placements]
    frames = []
    for cam, lit, spin in frame_params(args.mode, args.frames, camera, light):
        objects = [SceneObject(g, p.style, spin @ p.model) for g, p in zip(gpus, placements)]
        renderer.draw_scene(objects, cam, lit, effects)
        frames.append(renderer.read())
    write_video(Path(args.output), frames, args.fps)
    print(f"{args.output}: {len(frames)} frames, {args.width}x{args.height}, {args.mode}")


def register(sub) -> None:
    from toolkit.cli import _add_view_args, count

    p = sub.add_parser("animate", help="render a turntable, camera path or moving light to GIF/MP4")
    p.add_argument("mesh", help="catalogue name, mesh file or scene .toml")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--mode", default="turntable", choices=MODES)
    p.add_argument("--frames", type=count(2), default=36)
    p.add_argument("--fps", type=count(1), default=12)
    _add_view_args(p)
    p.set_defaults(func=cmd_animate, width=480, height=360)
