"""`sumie animate`: a turntable, camera orbit or moving light to GIF/MP4."""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from pathlib import Path

from toolkit.errors import ToolkitError


def cmd_animate(args: argparse.Namespace) -> None:
    import numpy as np

    from toolkit.cli.args import camera_from_args, seed_from_args, style_from_args, texture_overrides
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.animation import check_frames, frame_params, write_video
    from toolkit.rendering.gl import create_context
    from toolkit.rendering.renderer import Renderer, SceneObject
    from toolkit.rendering.scene import framing_radius, load_scene

    if args.frames < 2:
        raise ToolkitError("--frames", "an animation needs at least 2 frames")
    if Path(args.output).suffix.lower() not in {".gif", ".mp4"}:
        raise ToolkitError(args.output, "animation output must be .gif or .mp4")
    base = style_from_args(args)
    camera, light = camera_from_args(args, base)
    check_frames(Path(args.output), args.frames, args.width, args.height, args.fps)
    renderer = Renderer(create_context(), args.width, args.height, texture_set=texture_overrides(args.texture),
                        seed=seed_from_args(args))
    if args.mesh.endswith(".toml"):
        placements, effects = load_scene(args.mesh, base)
    else:
        from toolkit.rendering.scene import Placement

        placements, effects = [Placement(args.mesh, np.eye(4), base)], base
    gpus = [renderer.upload(get_mesh(p.mesh)) for p in placements]
    camera, light = camera_from_args(args, effects, framing_radius([p.model for p in placements],
                                                                  [g.radius for g in gpus]))

    def frames() -> Iterator[np.ndarray]:
        for cam, lit, spin in frame_params(args.mode, args.frames, camera, light):
            objects = [SceneObject(g, p.style, spin @ p.model) for g, p in zip(gpus, placements)]
            renderer.draw_scene(objects, cam, lit, effects)
            yield renderer.read()

    count = write_video(Path(args.output), frames(), args.fps)
    print(f"{args.output}: {count} frames, {args.width}x{args.height}, {args.mode}")


def register(sub) -> None:
    from toolkit.cli.args import add_view_args, count
    from toolkit.rendering.animation import MODES

    p = sub.add_parser("animate", help="render a turntable, camera path or moving light to GIF/MP4")
    p.add_argument("mesh", help="catalogue name, mesh file or scene .toml")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--mode", default="turntable", choices=MODES)
    p.add_argument("--frames", type=count(2), default=36)
    p.add_argument("--fps", type=count(1), default=12)
    add_view_args(p)
    p.set_defaults(func=cmd_animate, width=480, height=360)
