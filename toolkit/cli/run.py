"""`sumie run CONFIG` and `sumie report DIR`."""

from __future__ import annotations

import argparse
from pathlib import Path


def cmd_run(args: argparse.Namespace) -> None:
    from toolkit.cli.args import engine_from_args
    from toolkit.experiment.config import load_experiment
    from toolkit.experiment.runner import run_experiment

    experiment = load_experiment(args.config, args.set)
    out = Path(args.out or Path("results") / experiment.name)
    rows = run_experiment(experiment, out, engine=engine_from_args(args), quiet=args.quiet, limit=args.limit)
    made = "metrics.csv, summary.md, charts/, sheets/" if rows else "no cell finished yet, so no tables"
    print(f"{out}: {len(rows)}/{sum(p.cell_count() for p in experiment.parts)} cells; {made}")


def cmd_report(args: argparse.Namespace) -> None:
    from toolkit.experiment.config import load_experiment
    from toolkit.experiment.runner import report_for

    report_for(load_experiment(Path(args.dir) / "config.toml"), Path(args.dir))
    print(f"{args.dir}: summary.md, charts/ and sheets/ rebuilt from metrics.csv")


def register(sub) -> None:
    from toolkit.cli.args import add_engine, count

    p = sub.add_parser("run", help="run an experiment config")
    p.add_argument("config")
    p.add_argument("--set", action="append", default=[], metavar="DOTTED.KEY=VALUE")
    p.add_argument("-o", "--out")
    add_engine(p)
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--limit", type=count(0), help="run at most this many unfinished cells, then stop")
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("report", help="rebuild tables and charts from DIR/metrics.csv")
    p.add_argument("dir")
    p.set_defaults(func=cmd_report)
