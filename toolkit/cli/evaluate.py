"""`sumie evaluate` (image metrics against reference paintings) and `sumie profile-references`."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from toolkit.errors import ToolkitError


def cmd_evaluate(args: argparse.Namespace) -> None:
    from toolkit.evaluation.references import describe, load_profile, read_image, score
    from toolkit.report.tables import markdown_table

    if not 0.0 <= args.border < 0.45:
        raise ToolkitError("--border", f"{args.border:g} not in 0..0.45 (a fraction trimmed from each side)")
    for name in args.images:  # all of them before the profile is read or any is scored
        if Path(name).is_dir():
            raise ToolkitError(name, "is a directory: give its image files (e.g. DIR/*.png)")
        if not Path(name).is_file():
            raise ToolkitError(name, "image not found")
    profile = load_profile(args.references)
    rows = {}
    for name in args.images:
        path = Path(name)
        desc = describe(read_image(path), border=args.border)
        scores = score(desc, profile, exclude=path.name if args.references and path.name in profile["images"] else None)
        rows[name] = {**{k: v for k, v in desc.items() if k not in ("hist", "features")}, **desc["features"], **scores}
    if args.json:
        print(json.dumps(rows, indent=2, sort_keys=True))
        return
    keys = ["painting_likeness", "inside_references", "coverage", "tone_emd_median", "stroke_width_median",
            "edge_softness", "stroke_count", "endpoints_per_100px"]
    print(markdown_table([{"image": Path(name).name, **row} for name, row in rows.items()], ["image", *keys]))


def cmd_profile(args: argparse.Namespace) -> None:
    import numpy as np

    from toolkit.evaluation import likeness as lk
    from toolkit.evaluation.references import build_profile, leave_one_out
    from toolkit.files import write_text_atomic

    profile = build_profile(Path(args.folder))
    out = Path(args.output)
    write_text_atomic(out, json.dumps(profile, indent=1, sort_keys=True))
    loo = leave_one_out(profile)
    spread, _ = lk.reference_spread(profile)
    print(f"{out}: {len(profile['images'])} references; leave-one-out EMD median {np.median(loo):.4f}, "
          f"range {loo.min():.4f}..{loo.max():.4f}; likeness distance median {np.median(spread):.3f}")


def cmd_line_truth(args: argparse.Namespace) -> None:
    """The two line-truth computations side by side on each mesh (the check behind the README)."""
    from toolkit.camera import Camera
    from toolkit.cli.args import check_size
    from toolkit.rendering.style import check_value
    from toolkit.evaluation.linetruth import agreement
    from toolkit.mesh.catalog import ENTRIES, get_mesh
    from toolkit.rendering.gl import create_context
    from toolkit.rendering.renderer import Renderer
    from toolkit.report.tables import markdown_table

    check_size(args.width, args.height)
    try:  # the style's range: the truth is traced at a style's crease angle
        check_value("crease_angle", args.crease_angle)
    except ToolkitError as exc:
        raise ToolkitError("--crease-angle", exc.problem) from None
    renderer = Renderer(create_context(), args.width, args.height)
    rows = [{"mesh": name, **agreement(renderer, get_mesh(name), Camera(), crease_angle=args.crease_angle)}
            for name in (args.meshes or list(ENTRIES))]
    print(markdown_table(rows, ["mesh", "f1", "precision", "recall", "image_px", "object_px", "crease_px"]))


def register(sub) -> None:
    from toolkit.cli.args import count

    p = sub.add_parser("evaluate", help="tone and stroke metrics of images against reference paintings")
    p.add_argument("images", nargs="+")
    p.add_argument("--references", help="folder of reference paintings (default: the shipped profile)")
    p.add_argument("--border", type=float, default=0.0, help="fraction trimmed from each side")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_evaluate)
    p = sub.add_parser("profile-references", help="write the derived profile of a reference folder")
    p.add_argument("folder")
    p.add_argument("-o", "--output", required=True)
    p.set_defaults(func=cmd_profile)
    p = sub.add_parser("line-truth", help="agreement of the image- and object-space line truths per mesh")
    p.add_argument("meshes", nargs="*", help="catalogue names or files (default: the whole catalogue)")
    p.add_argument("--width", type=count(1), default=1024)
    p.add_argument("--height", type=count(1), default=768)
    p.add_argument("--crease-angle", type=float, default=60.0)
    p.set_defaults(func=cmd_line_truth)
