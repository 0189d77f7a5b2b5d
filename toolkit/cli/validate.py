"""`sumie validate-likeness`: painting_likeness on a reference folder and on every render style."""

from __future__ import annotations

import argparse
from pathlib import Path


def cmd_validate(args: argparse.Namespace) -> None:
    from toolkit.cli.args import check_size
    from toolkit.evaluation.references import load_profile
    from toolkit.evaluation.validation import reference_rows, render_rows, write_outputs

    check_size(args.width, args.height)  # before the references are read, not after
    folder = Path(args.references)
    profile = load_profile(str(folder))  # at least MIN_REFERENCES distinct paintings, or one error
    rows = reference_rows(folder, profile) + render_rows(profile, args.width, args.height)
    command = f"sumie validate-likeness --references {args.references} --out {args.out}"
    summary = write_outputs(Path(args.out), rows, command)
    print(f"{args.out}: AUC {summary['auc']:.3f}; paintings inside {summary['paintings_inside']:.2f}, "
          f"renders inside {summary['renders_inside']:.2f}")


def register(sub) -> None:
    from toolkit.cli.args import count

    p = sub.add_parser("validate-likeness", help="leave-one-out and render-vs-painting AUC of painting_likeness")
    p.add_argument("--references", required=True, help="folder of reference paintings")
    p.add_argument("-o", "--out", required=True)
    p.add_argument("--width", type=count(1), default=1024)
    p.add_argument("--height", type=count(1), default=768)
    p.set_defaults(func=cmd_validate)
