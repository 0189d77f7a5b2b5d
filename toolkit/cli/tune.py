"""`sumie tune MESH|SCENE --reference IMG|DIR --trials N`: a style tuned towards a painting."""

from __future__ import annotations

import argparse
import shlex
import sys
import time
import warnings
from pathlib import Path


def cmd_tune(args: argparse.Namespace) -> None:
    from tqdm import tqdm

    from toolkit.cli.args import engine_from_args
    from toolkit.errors import ToolkitError
    from toolkit.experiment.engines import open_engine
    from toolkit.experiment.runner import write_manifest
    from toolkit.experiment.tuning import TuneSettings, run_tune, tune_experiment, write_outputs
    from toolkit.files import run_lock
    from toolkit.rendering.style import parse_value, style_from_pairs

    if not Path(args.reference).exists():
        raise ToolkitError(args.reference, "reference painting not found (an image, or a folder of them)")
    style_from_pairs(args.set)  # validates every pair (keys, types, ranges) with one-line errors
    fixed = {key.strip(): parse_value(key.strip(), text) for key, _, text in (p.partition("=") for p in args.set)}
    both = [k for k in args.keys if k in fixed]
    if both:  # the trials would overwrite the fixed value: a study of something other than was asked
        raise ToolkitError(f"--set {both[0]}", "also in --keys: a key is either fixed or tuned")
    settings = TuneSettings(args.mesh, args.reference, args.trials, tuple(args.keys), fixed, args.width, args.height,
                            args.frames, args.seed, args.min_edge_f1, args.preset)
    experiment = tune_experiment(settings)  # checks the settings: nothing is written for bad ones
    out = Path(args.out or Path("results") / f"tune_{settings.name}")
    engine = engine_from_args(args)
    start = time.perf_counter()
    # The session reads the target paintings: one that describes no painting fails before `out` is made.
    with open_engine(engine, experiment) as session:
        out.mkdir(parents=True, exist_ok=True)
        with run_lock(out), tqdm(total=settings.trials, unit="trial", file=sys.stderr,
                                 disable=True if args.quiet else None) as bar:
            study, min_f1 = run_tune(settings, experiment, out, session, bar)
        gl_workers = session.gl_renderers()
    write_manifest(experiment, out, {"trials": settings.trials, "run_s": time.perf_counter() - start}, engine,
                   gl_workers)
    command = "sumie " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    summary = write_outputs(study, experiment, settings, out, min_f1, command=command, engine=engine.kind)
    if not summary["best"]["feasible"]:
        warnings.warn(f"{out}: no trial met edge F1 >= {min_f1:.3f}: best.toml is the most alike of all "
                      f"{summary['trials']} trials, below the constraint", stacklevel=1)
    print(f"{out}: {summary['trials']} trials; likeness to {summary['reference']} "
          f"{summary['start']['target_likeness']} -> {summary['best']['target_likeness']} "
          f"(distance {summary['start']['target_distance']} -> {summary['best']['target_distance']}); best.toml")


def register(sub) -> None:
    from toolkit.cli.args import add_engine, count, fraction, timed_frames
    from toolkit.rendering.style import LOOK_KEYS

    p = sub.add_parser("tune", help="tune style parameters towards a reference painting (Optuna)")
    p.add_argument("mesh", help="catalogue name, mesh file or scene .toml (the scene's own styles refine each trial's)")
    p.add_argument("--reference", required=True, metavar="IMG|DIR", help="the painting (or folder) to look like")
    p.add_argument("--trials", type=count(2), default=40)
    p.add_argument("--keys", type=lambda t: [k.strip() for k in t.split(",") if k.strip()], default=list(LOOK_KEYS),
                   help=f"style keys to tune, comma-separated (default: {','.join(LOOK_KEYS)})")
    p.add_argument("--preset", choices=("faithful", "ink"), default="faithful",
                   help="the style trials start from (default faithful, as the committed studies)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a fixed style value")
    p.add_argument("--min-edge-f1", type=fraction, help="edge F1 constraint, 0..1 (default: the starting style's)")
    p.add_argument("--width", type=count(512), default=1024)
    p.add_argument("--height", type=count(16), default=768)
    p.add_argument("--frames", type=timed_frames(), default=5, help="timed frames per trial")
    p.add_argument("--seed", type=count(0), default=0)
    p.add_argument("-o", "--out", help="default: results/tune_<mesh>-<reference>")
    p.add_argument("--quiet", action="store_true")
    add_engine(p)
    p.set_defaults(func=cmd_tune)
