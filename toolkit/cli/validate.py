"""`sumie validate-likeness`: painting_likeness on a reference folder and on every render style."""

from __future__ import annotations

import argparse
from pathlib import Path

from toolkit.errors import ToolkitError


def cmd_validate(args: argparse.Namespace) -> None:
    from toolkit.evaluation.references import load_profile
    from toolkit.evaluation.validation import reference_rows, render_rows, write_outputs

    folder = Path(args.references)
    profile = load_profile(str(folder))
    if len(profile["images"]) < 5:
        raise ToolkitError(str(folder), "at least 5 reference paintings are needed to validate")
    rows = reference_rows(folder, profile) + render_rows(profile, args.width, args.height)
    command = f"sumie validate-likeness --references {args.references} --out {args.out}"
    summary = write_outputs(Path(args.out), rows, command)
    print(f"{args.out}: AUC {summary['auc']:.3f}; paintings inside {summary['paintings_inside']:.2f}, "
          f"renders inside {summary['renders_inside']:.2f}")


def register(sub) -> None:
    p = sub.add_parser("validate-likeness", help="leave-one-out and render-vs-painting AUC of painting_likeness")
    p.add_argument("--references", required=True, help="folder of reference paintings")
    p.add_argument("--out", required=True)
    p.add_argument("--width", type=int, default=1024)
    p.add_argument("--height", type=int, default=768)
    p.set_defaults(func=cmd_validate)
