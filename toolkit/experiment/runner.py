"""The experiment runner: cells -> preprocess (cached) -> render and time -> evaluate -> one row.

Each finished cell is written atomically to cells/<key>.json, so an interrupted run resumes
without redoing or losing a cell; metrics.csv is rebuilt from them. Where cells run (this
process, N local processes, a Dask cluster) is the engine's business (toolkit.experiment.engines):
each worker has its own EGL context, and rows and thumbnails come back to this process."""

from __future__ import annotations

import json
import os
import platform
import resource
import subprocess
import sys
import time
import warnings
from pathlib import Path
from typing import Any

from tqdm import tqdm

from toolkit.errors import ToolkitError
from toolkit.experiment.config import Cell, Experiment, expand
from toolkit.experiment.engines import Engine, open_engine
from toolkit.experiment.worker import _WORKER
from toolkit.files import run_lock, write_text_atomic
from toolkit.report.build import LEAD_COLUMNS


def cell_file(out: Path, key: str) -> Path:
    """Where the finished cell with this key keeps its row (resuming skips cells that have one)."""
    return out / "cells" / f"{key}.json"


def finished_row(out: Path, key: str) -> dict | None:
    """The row the finished cell `key` kept, or None when it has none. A file that holds no row
    of this cell (cut short by a full disk, or edited by hand: it is written atomically) is
    warned about and the cell runs again, as resuming promises."""
    path = cell_file(out, key)
    if not path.is_file():
        return None
    try:
        row = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        problem = f"unreadable ({exc})"
    else:
        if isinstance(row, dict) and row.get("key") == key:
            return row
        problem = "not this cell's row"
    warnings.warn(f"{path}: {problem}: the cell runs again", stacklevel=2)
    return None


def _write_json(path: Path, data: Any) -> None:
    write_text_atomic(path, json.dumps(data, indent=1, sort_keys=True, default=str))


def run_experiment(experiment: Experiment, out: Path, *, engine: Engine | None = None, quiet: bool = False,
                   limit: int | None = None) -> list[dict]:
    """Run every unfinished cell (at most `limit` this call) on `engine` (default: this process),
    then rebuild the tables and charts. One run at a time writes into `out` (a lock refuses a second)."""
    engine = engine or Engine()
    if out.exists() and not out.is_dir():
        raise ToolkitError(str(out), "--out is a file, not a folder")
    cells = expand(experiment)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ToolkitError(str(out), f"cannot create the output folder ({exc.strerror or exc})") from None
    with run_lock(out):
        return _run_locked(experiment, cells, out, engine=engine, quiet=quiet, limit=limit)


def _run_locked(experiment: Experiment, cells: list[Cell], out: Path, *, engine: Engine, quiet: bool,
                limit: int | None) -> list[dict]:
    write_text_atomic(out / "config.toml", experiment.source)
    done = {c.key: finished_row(out, c.key) for c in cells}
    unfinished = [c for c in cells if done[c.key] is None]
    todo = unfinished if limit is None else unfinished[:limit]
    start, stage = time.perf_counter(), {"cells_run": len(todo), "cells_total": len(cells)}
    # tqdm: elapsed and ETA on a terminal; silent in a log file (disable=None) or with --quiet.
    with tqdm(total=len(cells), initial=len(cells) - len(unfinished), unit="cell", file=sys.stderr,
              disable=True if quiet else None) as progress:
        stage["retried_cells"], gl_workers = [], []
        if todo:
            with open_engine(engine if len(todo) > 1 or engine.kind == "dask" else Engine(), experiment) as session:
                stage["retried_cells"] = collect(session.rows(todo), out, progress)
                gl_workers = session.gl_renderers()
    stage["run_s"] = time.perf_counter() - start
    stage["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # this process
    done.update((c.key, finished_row(out, c.key)) for c in todo)
    rows = [done[c.key] for c in cells if done[c.key] is not None]
    if experiment.report.turntable and len(rows) == len(cells):
        from toolkit.experiment.temporal import turntable_metrics

        _write_json(out / "temporal.json", turntable_metrics(experiment))
    write_metrics_csv(out / "metrics.csv", rows)
    write_manifest(experiment, out, stage, engine, gl_workers)
    if rows:  # no finished cell (`--limit 0` in a new folder): no tables to make yet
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

    lead = list(LEAD_COLUMNS)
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


def collect(results, out: Path, progress=None) -> list[str]:
    """Write each finished row as its cell file (what resuming reads) and its thumbnail as it
    arrives; returns the keys of cells a cluster had to reschedule after losing a worker."""
    from toolkit.images import write_png

    retried = []
    for row in results:
        if "error" in row:
            raise ToolkitError(row["where"], row["error"])
        if row.pop("_retries", 0):
            retried.append(row["key"])
        thumbnail = row.pop("thumbnail", None)
        if thumbnail is not None:
            write_png(out / "renders" / f"{row['key']}.png", thumbnail)
        _write_json(cell_file(out, row["key"]), row)
        if progress is not None:
            progress.update(1)
    return retried


def write_manifest(experiment: Experiment, out: Path, stage: dict, engine: Engine,
                   gl_workers: list[str] | None = None) -> None:
    """Versions, commit, GL renderer (this process's, and the cluster workers' when known), seed,
    machine and wall times, for reproducibility."""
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
                                                 "meshlib", "scikit-image", "opencv-contrib-python-headless",
                                                 "matplotlib", "distributed", "optuna")}
    _write_json(out / "manifest.json", {
        "experiment": experiment.name, "seed": experiment.seed, "commit": commit(), "gl": info,
        "packages": packages, "python": platform.python_version(),
        "machine": {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
                    "cpus": os.cpu_count()},
        "engine": engine.kind, "workers": engine.size, "gl_workers": gl_workers or [], "wall": stage,
        "timing_note": "frame_ms: median of render.frames draw+glFinish after render.warmup; "
                       "with workers > 1 cells share the CPU, so compare timings only within a serial run"})
