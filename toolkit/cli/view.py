"""`sumie view`: the interactive viewer (needs the `viewer` extra and a display)."""

from __future__ import annotations

import argparse

from toolkit.errors import ToolkitError


def cmd_view(args: argparse.Namespace) -> None:
    from toolkit.cli.args import camera_from_args, seed_from_args, style_from_args, texture_overrides

    if (args.screenshot is None) != (args.after is None):
        raise ToolkitError("--screenshot/--after", "give both or neither")
    if args.after is not None and args.after < 1:
        raise ToolkitError("--after", "must be >= 1")
    from toolkit.mesh.catalog import get_mesh
    from toolkit.preprocessing.recipes import recipe_steps

    args.style, args.seed = style_from_args(args), seed_from_args(args)
    args.camera, args.light = camera_from_args(args, args.style)
    args.textures = texture_overrides(args.texture)
    if args.recipe is not None:
        recipe_steps(args.recipe)
    args.loaded = get_mesh(args.mesh)  # a bad mesh or recipe fails here, before a window opens
    try:  # the optional extra: imported only when a window is asked for
        from toolkit.viewer.app import run_viewer
    except ImportError:
        raise ToolkitError("sumie view", "the viewer needs the 'viewer' extra: pip install -e '.[viewer]'") from None
    run_viewer(args)


def register(sub) -> None:
    from toolkit.cli.args import add_view_args

    p = sub.add_parser("view", help="interactive viewer with live controls (needs the viewer extra)")
    p.add_argument("mesh")
    p.add_argument("--recipe")
    p.add_argument("--screenshot", help="with --after N: write the window's image here and exit")
    p.add_argument("--after", type=int, help="frames to render before the screenshot")
    p.add_argument("--no-panel", action="store_true", help="hide the control panel")
    add_view_args(p)
    p.set_defaults(func=cmd_view)
