"""`sumie preprocess` and `sumie compare`: run a recipe, report it, render before and after."""

from __future__ import annotations

import argparse
import csv
import io
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING

from toolkit.errors import ToolkitError

if TYPE_CHECKING:  # the parser is built for every command: heavy stage modules load when a command runs
    from toolkit.preprocessing.operations import Step, StepReport

COMPARE_METRICS = ["edge_f1", "contour_covered_by_one", "contour_breaks_per_100px", "ssim", "psnr_db",
                   "faceting_index", "back_face_leak", "tone_emd_median"]
REPORT_COLUMNS = ["op", "seconds", "vertices_before", "vertices_after", "faces_before", "faces_after",
                  "hausdorff_mean_pct", "hausdorff_max_pct", "min_angle_deg", "p5_angle_deg", "mean_aspect",
                  "manifold", "watertight", "note"]


def steps_from_args(args: argparse.Namespace) -> list[Step]:
    from toolkit.preprocessing.recipes import parse_step, recipe_steps

    if args.recipe and args.step:
        raise ToolkitError("--recipe/--step", "give a recipe or steps, not both")
    if args.recipe:
        return recipe_steps(args.recipe)
    if not args.step:
        raise ToolkitError("--recipe/--step", "give --recipe NAME or at least one --step op:key=value")
    return [parse_step(s) for s in args.step]


def format_report(reports: list[StepReport]) -> str:
    """The per-step report as a Markdown table."""
    from toolkit.report.tables import markdown_table

    return markdown_table([asdict(r) for r in reports], REPORT_COLUMNS)


MESH_OUTPUTS = {".obj", ".ply", ".stl", ".off"}


def check_mesh_output(path: Path) -> None:
    """A mesh path pymeshlab can write, checked before any work."""
    if path.is_dir():
        raise ToolkitError(str(path), "is a directory, not a mesh file to write")
    if path.suffix.lower() not in MESH_OUTPUTS:
        raise ToolkitError(str(path), f"unknown mesh extension '{path.suffix}' (use {', '.join(sorted(MESH_OUTPUTS))})")


def write_mesh(path: Path, mesh, frame: tuple[float, float, float, float]) -> None:
    """Write a mesh atomically with pymeshlab (the extension picks the format), in the
    coordinates `frame` leads back to (its input's, not the unit box)."""
    from toolkit.files import atomic_path
    from toolkit.mesh.core import input_positions
    from toolkit.preprocessing.bridge import to_meshset

    check_mesh_output(path)
    ms = to_meshset(mesh, positions=input_positions(mesh, frame))
    with atomic_path(path) as tmp:
        try:
            ms.save_current_mesh(str(tmp))
        except Exception as exc:  # pymeshlab raises its own exception type per format
            raise ToolkitError(str(path), f"cannot write mesh ({exc})") from None


def cmd_preprocess(args: argparse.Namespace) -> None:
    from toolkit.mesh.catalog import get_mesh
    from toolkit.preprocessing.recipes import run_steps

    output = _output(args)
    check_mesh_output(output)
    mesh = get_mesh(args.input)
    result, reports = run_steps(mesh, steps_from_args(args), use_cache=not args.no_cache)
    write_mesh(output, result, mesh.frame)
    print(format_report(reports))
    print(f"{output}: {result.position_count} vertices, {result.face_count} faces")


def _output(args: argparse.Namespace) -> Path:
    """The mesh file to write: `preprocess IN OUT`, or `-o OUT` as every other command takes it."""
    if args.output and args.output_option:
        raise ToolkitError("output", f"given twice ({args.output} and -o {args.output_option}): give one")
    if not (args.output or args.output_option):
        raise ToolkitError("output", "give the mesh file to write: sumie preprocess IN OUT (or -o OUT)")
    return Path(args.output or args.output_option)


def cmd_compare(args: argparse.Namespace) -> None:
    import numpy as np

    from toolkit.camera import Camera, Light
    from toolkit.cli.args import check_size
    from toolkit.evaluation.measure import measure_render
    from toolkit.evaluation.references import load_profile
    from toolkit.files import check_writable, write_text_atomic
    from toolkit.images import write_png
    from toolkit.mesh.catalog import get_mesh
    from toolkit.preprocessing.recipes import run_steps
    from toolkit.rendering.bench import median_frame_ms
    from toolkit.rendering.gl import create_context
    from toolkit.rendering.renderer import Renderer
    from toolkit.rendering.presets import preset_style
    from toolkit.rendering.style import style_from_pairs
    from toolkit.report.tables import markdown_table

    check_size(args.width, args.height)
    check_writable(Path(args.output) / "sheet.png")  # the folder can hold files, before the work
    style = style_from_pairs(args.set, preset_style(args.preset))
    mesh = get_mesh(args.mesh)
    truth_mesh = get_mesh(args.truth) if args.truth else mesh  # a bad truth fails before the recipe runs
    result, reports = run_steps(mesh, steps_from_args(args))
    camera, light = Camera(), Light()
    renderer = Renderer(create_context(), args.width, args.height)
    out = Path(args.output)
    truth = renderer.upload(truth_mesh)
    profile = load_profile(None)
    images, rows = [], []
    for label, m in (("before", mesh), ("after", result)):
        gpu = renderer.upload(m)
        image = renderer.render(gpu, style, camera, light)
        images.append(image)
        metrics = measure_render(renderer, gpu, truth, image, style, camera, light, profile=profile)
        rows.append({"mesh": label, "vertices": m.position_count, "faces": m.face_count,
                     "median_ms": median_frame_ms(renderer, gpu, style, camera, light, frames=args.frames, warmup=3),
                     **{k: metrics[k] for k in COMPARE_METRICS}})
        gpu.release()
    write_png(out / "sheet.png", np.hstack(images))
    columns = ["mesh", "vertices", "faces", "median_ms", *COMPARE_METRICS]
    table = markdown_table(rows, columns)
    text = (f"# {mesh.name}: {args.recipe or 'custom steps'}\n\n## Steps\n\n{format_report(reports)}\n\n"
            f"## Render and metrics ({args.width}x{args.height}, {renderer.ctx.info['GL_RENDERER']}, "
            f"median of {args.frames} frames; ground truth: {args.truth or mesh.name})\n\n{table}\n")
    write_text_atomic(out / "compare.md", text)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    write_text_atomic(out / "frames.csv", buf.getvalue())
    print(text)


def register(sub) -> None:
    """Add `preprocess` and `compare` to the sumie command."""
    from toolkit.cli.args import count, timed_frames

    p = sub.add_parser("preprocess", help="run preprocessing steps on a mesh and write it")
    p.add_argument("input")
    p.add_argument("output", nargs="?", help="the mesh file to write (or -o)")
    p.add_argument("-o", "--output", dest="output_option", metavar="OUTPUT", help="the same as OUTPUT")
    p.add_argument("--recipe")
    p.add_argument("--step", action="append", default=[], metavar="OP:KEY=VALUE,...")
    p.add_argument("--no-cache", action="store_true")
    p.set_defaults(func=cmd_preprocess)

    p = sub.add_parser("compare", help="render a mesh before and after a recipe, with its report")
    p.add_argument("mesh")
    p.add_argument("--recipe")
    p.add_argument("--step", action="append", default=[], metavar="OP:KEY=VALUE,...")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--width", type=count(1), default=1024)
    p.add_argument("--height", type=count(1), default=768)
    p.add_argument("--frames", type=timed_frames(), default=30)
    p.add_argument("--truth", help="mesh rendered as ground truth (default: the input mesh)")
    p.add_argument("--preset", choices=("faithful", "ink"), default="faithful",
                   help="the style both renders use (default faithful: compare shows the dissertation's failures)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.set_defaults(func=cmd_compare)
    register_bench_ops(sub)


def cmd_bench_ops(args: argparse.Namespace) -> None:
    """Seconds per preprocessing operation on UV spheres of about 10k, 100k and 1M faces."""
    import time

    from toolkit.mesh.core import make_mesh
    from toolkit.mesh.procedural import uv_sphere
    from toolkit.preprocessing.operations import OPS

    plan = {"repair": {}, "decimate": {"ratio": 0.5}, "smooth": {"method": "taubin", "steps": 5},
            "smooth_normals": {"steps": 5}, "normals": {"crease": 35.0}, "subdivide": {"scheme": "midpoint"}}
    print("| faces | " + " | ".join(plan) + " |\n|---:|" + "---:|" * len(plan))
    for segments in (100, 316, 1000):  # about s^2 faces: ~10k, ~100k, ~1M
        v, f, _ = uv_sphere(segments, segments // 2)
        mesh = make_mesh(f"sphere-{len(f)}", v, f)
        cells = []
        for op, params in plan.items():
            start = time.perf_counter()
            OPS[op](mesh, params)
            cells.append(f"{time.perf_counter() - start:.3f}")
        print(f"| {mesh.face_count} | " + " | ".join(cells) + " |", flush=True)


def register_bench_ops(sub) -> None:
    sub.add_parser("bench-ops", help="seconds per preprocessing operation at 10k/100k/1M faces"
                   ).set_defaults(func=cmd_bench_ops)
