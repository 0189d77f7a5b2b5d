"""The experiment runner: cells -> preprocess (cached) -> render and time -> evaluate -> one row.

Each finished cell is written atomically to cells/<key>.json, so an interrupted run resumes
without redoing or losing a cell; metrics.csv is rebuilt from them. `--workers N` runs cells
in N processes, each with its own EGL context."""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from tqdm import tqdm

from toolkit.errors import ToolkitError
from toolkit.experiment.config import Cell, Experiment, expand
from toolkit.experiment.worker import _WORKER, profile_for, renderer_for, resident
from toolkit.files import run_lock, write_text_atomic


def lod_budget(mesh) -> int:
    """Faces the `lod` recipe's budget step chooses for this mesh at its own settings."""
    from toolkit.preprocessing.recipes import RECIPES, budget_faces

    params = next(s.params for s in RECIPES["lod"] if s.op == "budget")
    view = {k: params[k] for k in ("height", "distance", "fov") if k in params}
    return budget_faces(mesh, edge_px=float(params["edge_px"]), **view)[0]


def run_cell(experiment: Experiment, cell: Cell, out: Path) -> dict:
    """Preprocess, render, time and evaluate one cell; returns its row."""
    from toolkit.images import write_png
    from toolkit.mesh.catalog import TABLE_4_1
    from toolkit.rendering.bench import median_frame_ms

    renderer = renderer_for(experiment)
    camera, light = cell.camera(), cell.lamp()
    mesh, reports, gpu = resident(renderer, cell.mesh, cell.steps())
    frame_ms = median_frame_ms(renderer, gpu, cell.style, camera, light,
                               frames=experiment.render.frames, warmup=experiment.render.warmup)
    image = renderer.render(gpu, cell.style, camera, light)
    start = time.perf_counter()
    metrics = evaluate_cell(experiment, cell, renderer, gpu, image, camera, light)
    eval_s = time.perf_counter() - start
    if experiment.report.thumbnail:
        import cv2

        scale = experiment.report.thumbnail / image.shape[1]
        write_png(out / "renders" / f"{cell.key}.png",
                  cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA))
    if "faces" in cell.preprocess:  # a face sweep: record what the lod recipe's budget would pick
        metrics["budget_faces"] = float(lod_budget(resident(renderer, cell.mesh, [])[0]))
    as_thesis = cell.mesh in TABLE_4_1 and cell.recipe == "none" and not cell.preprocess
    thesis = {"thesis_vertices": TABLE_4_1[cell.mesh], "thesis_fps": 144} if as_thesis else {}
    return {"key": cell.key, "part": cell.part, "mesh": cell.mesh, "recipe": cell.recipe, **thesis,
            **{f"sweep:{k}": v for k, v in cell.point.items()},
            "vertices": mesh.position_count, "faces": mesh.face_count,
            "preprocess_s": sum(r.seconds for r in reports),
            "hausdorff_max_pct": max((r.hausdorff_max_pct for r in reports), default=0.0),
            "frame_ms": frame_ms, "eval_s": eval_s, **metrics}


def evaluate_cell(experiment: Experiment, cell: Cell, renderer, gpu, image, camera, light) -> dict:
    """The configured metric groups for one render (ground truth from the reference pass)."""
    from toolkit.evaluation.measure import measure_render

    cfg = experiment.evaluation
    _, _, truth_gpu = resident(renderer, cfg.ground_truth.get(cell.mesh, cell.mesh), [])
    return measure_render(renderer, gpu, truth_gpu, image, cell.style, camera, light, metrics=cfg.metrics,
                          profile=profile_for(experiment), tolerance_px=cfg.tolerance_px,
                          line_threshold=cfg.line_threshold)


def _worker_run(args: tuple[Experiment, Cell, str]) -> dict:
    experiment, cell, out = args
    try:
        return run_cell(experiment, cell, Path(out))
    except ToolkitError as exc:
        return {"key": cell.key, "error": str(exc)}


def cell_file(out: Path, key: str) -> Path:
    """Where the finished cell with this key keeps its row (resuming skips cells that have one)."""
    return out / "cells" / f"{key}.json"


def _in_processes(jobs: list[tuple[Experiment, Cell, str]], workers: int):
    """Rows of `jobs` from `workers` spawned processes, as they finish. A worker that dies
    (killed, out of memory) is one error naming its cell: rows finished before it are kept."""
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
        pending = {pool.submit(_worker_run, job): job[1] for job in jobs}
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                cell = pending.pop(future)
                try:
                    yield future.result()
                except BrokenProcessPool:
                    for other in pending:
                        other.cancel()
                    raise ToolkitError(f"cell {cell.key} ({cell.mesh}, {cell.part})",
                                       "a worker process died (killed or out of memory); finished cells are "
                                       "kept, run again to resume") from None


def _write_json(path: Path, data: Any) -> None:
    write_text_atomic(path, json.dumps(data, indent=1, sort_keys=True, default=str))


def run_experiment(experiment: Experiment, out: Path, *, workers: int = 1, quiet: bool = False,
                   limit: int | None = None) -> list[dict]:
    """Run every unfinished cell (at most `limit` this call), then rebuild the tables and charts.
    One run at a time writes into `out` (a lock file refuses a second)."""
    if out.exists() and not out.is_dir():
        raise ToolkitError(str(out), "--out is a file, not a folder")
    cells = expand(experiment)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ToolkitError(str(out), f"cannot create the output folder ({exc.strerror or exc})") from None
    with run_lock(out):
        return _run_locked(experiment, cells, out, workers=workers, quiet=quiet, limit=limit)


def _run_locked(experiment: Experiment, cells: list[Cell], out: Path, *, workers: int, quiet: bool,
                limit: int | None) -> list[dict]:
    write_text_atomic(out / "config.toml", experiment.source)
    unfinished = [c for c in cells if not cell_file(out, c.key).is_file()]
    todo = unfinished if limit is None else unfinished[:limit]
    start, stage = time.perf_counter(), {"cells_run": len(todo), "cells_total": len(cells)}
    jobs = [(experiment, c, str(out)) for c in todo]
    # tqdm: elapsed and ETA on a terminal; silent in a log file (disable=None) or with --quiet.
    with tqdm(total=len(cells), initial=len(cells) - len(unfinished), unit="cell", file=sys.stderr,
              disable=True if quiet else None) as progress:
        _collect(_in_processes(jobs, workers) if workers > 1 and len(jobs) > 1 else map(_worker_run, jobs), out,
                 progress)
    stage["run_s"] = time.perf_counter() - start
    stage["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # this process
    rows = [json.loads(cell_file(out, c.key).read_text()) for c in cells if cell_file(out, c.key).is_file()]
    if experiment.report.turntable and len(rows) == len(cells):
        from toolkit.experiment.temporal import turntable_metrics

        _write_json(out / "temporal.json", turntable_metrics(experiment))
    write_metrics_csv(out / "metrics.csv", rows)
    write_manifest(experiment, out, stage, workers)
    report_for(experiment, out)
    return rows


def report_for(experiment: Experiment, out: Path) -> None:
    """Rebuild `out`'s tables, charts and sheets with the experiment's report settings."""
    from toolkit.report.build import build_report

    build_report(out, name=experiment.name, charts=experiment.report.charts, sheets=experiment.report.sheets)


def write_metrics_csv(path: Path, rows: list[dict]) -> None:
    """The raw tidy table, one row per cell in cell order, floats as %.6g, written atomically."""
    import csv
    import io

    lead = ["key", "part", "mesh", "recipe"]
    tail = ["vertices", "faces", "preprocess_s", "hausdorff_max_pct", "frame_ms", "eval_s"]
    seen = sorted({k for row in rows for k in row})
    sweeps = [k for k in seen if k.startswith("sweep:")]
    columns = lead + sweeps + tail + [k for k in seen if k not in lead + sweeps + tail]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    write_text_atomic(path, buf.getvalue())


def _collect(results, out: Path, progress) -> None:
    """Write each finished row as its cell file (what resuming reads) as it arrives."""
    for row in results:
        if "error" in row:
            raise ToolkitError(row["key"], row["error"])
        _write_json(cell_file(out, row["key"]), row)
        progress.update(1)


def write_manifest(experiment: Experiment, out: Path, stage: dict, workers: int) -> None:
    """Versions, commit, GL renderer, seed, machine and wall times, for reproducibility."""
    from importlib import metadata

    from toolkit.rendering.gl import create_context, renderer_info

    def commit() -> str:
        checkout = Path(__file__).resolve().parents[2]
        if not (checkout / ".git").exists():
            return "installed package (not a git checkout)"
        try:
            return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                                  cwd=checkout, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return "unknown"

    info = _WORKER.get("info") or renderer_info(create_context())
    packages = {p: metadata.version(p) for p in ("numpy", "moderngl", "open3d", "pymeshlab", "fast-simplification",
                                                 "scikit-image", "opencv-contrib-python-headless", "matplotlib")}
    _write_json(out / "manifest.json", {
        "experiment": experiment.name, "seed": experiment.seed, "commit": commit(), "gl": info,
        "packages": packages, "python": platform.python_version(),
        "machine": {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
                    "cpus": os.cpu_count()},
        "workers": workers, "wall": stage,
        "timing_note": "frame_ms: median of render.frames draw+glFinish after render.warmup; "
                       "with workers > 1 cells share the CPU, so compare timings only within a serial run"})
