"""Cells per second against worker count: experiments/scaling.toml run fresh on the local
engine (one process: the baseline) and on a local Dask cluster of 1, 2, ... workers, each
`--repeats` times, interleaved, each a fresh `sumie run` process; writes results/scaling/ (scaling.csv, scaling.png/.pdf, README.md).

Usage: .venv/bin/python scripts/scaling.py [--workers 1,2 | --gpus N] [--repeats 2] [--out results/scaling]
(--gpus N: 1..N workers, worker i on EGL device i; scripts/gpu_bench.sh uses it.)
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from toolkit.experiment.engines import Engine
from toolkit.files import write_text_atomic

CONFIG = Path(__file__).resolve().parents[1] / "experiments" / "scaling.toml"


def timed_run(engine: Engine) -> tuple[float, int]:
    """(wall seconds, cells) of `sumie run` of the scaling config on `engine`, in a fresh process
    into a fresh folder: what a user waits for, start-up, cluster and workers' imports included."""
    flags = ["--engine", engine.kind, "--workers", str(engine.workers)]
    if engine.egl_devices:
        flags += ["--egl-devices", ",".join(map(str, engine.egl_devices))]
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "toolkit", "run", str(CONFIG), "--out", f"{tmp}/out", "--quiet", *flags],
                       check=True, capture_output=True)
        wall = time.perf_counter() - start
        return wall, len(list(Path(tmp, "out", "cells").glob("*.json")))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", default="1,2")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--gpus", type=int, default=0, help="instead of --workers: 1..N workers, one per EGL device")
    parser.add_argument("--out", default="results/scaling")
    args = parser.parse_args()
    if args.gpus:
        args.workers = ",".join(str(n) for n in range(1, args.gpus + 1))
        dask = [(f"dask x{n} GPU", Engine("dask", egl_devices=tuple(range(n)))) for n in range(1, args.gpus + 1)]
    else:
        dask = [(f"dask x{n}", Engine("dask", workers=int(n))) for n in args.workers.split(",")]
    engines = [("local", Engine())] + dask
    timed_run(Engine())  # warm the mesh and texture caches, so every timed run starts equal
    seconds: dict[str, list[float]] = {name: [] for name, _ in engines}
    cells = 0
    for _ in range(args.repeats):
        for name, engine in engines:
            wall, cells = timed_run(engine)
            seconds[name].append(wall)
    base = statistics.median(seconds["local"])
    rows = [{"engine": name, "workers": engine.size, "median_s": statistics.median(seconds[name]),
             "cells_per_s": cells / statistics.median(seconds[name]), "speedup": base / statistics.median(seconds[name]),
             "runs_s": " ".join(f"{s:.1f}" for s in seconds[name])} for name, engine in engines]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_outputs(out, rows, cells, args)


def write_outputs(out: Path, rows: list[dict], cells: int, args: argparse.Namespace) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    from toolkit.report.build import save_figure
    from toolkit.report.tables import markdown_table

    table = pd.DataFrame(rows)
    write_text_atomic(out / "scaling.csv", table.to_csv(index=False, float_format="%.4g"))
    dask = [r for r in rows if r["engine"].startswith("dask")]
    fig, ax = plt.subplots(figsize=(5, 3.6), dpi=120)
    ax.plot([r["workers"] for r in dask], [r["cells_per_s"] for r in dask], "o-", label="Dask local cluster")
    ax.axhline(rows[0]["cells_per_s"], color="grey", ls="--", lw=0.8, label="local engine, one process")
    ax.plot([r["workers"] for r in dask], [dask[0]["cells_per_s"] * r["workers"] for r in dask], ":", c="k", lw=0.8,
            label="linear from 1 worker")
    ax.set_xlabel("workers")
    ax.set_ylabel("cells per second \u2191")
    ax.set_xticks([r["workers"] for r in dask])
    ax.set_title(f"{cells} cells of experiments/scaling.toml on {os.cpu_count()} CPU cores", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, out / "scaling")
    plt.close(fig)
    shown = [{**r, "median_s": f"{r['median_s']:.1f}", "cells_per_s": f"{r['cells_per_s']:.2f}",
              "speedup": f"{r['speedup']:.2f}x"} for r in rows]
    write_text_atomic(out / "README.md", "\n".join([
        "# Scaling: cells per second against workers", "",
        f"Command: `.venv/bin/python scripts/scaling.py --workers {args.workers} --repeats {args.repeats}` "
        f"({cells} cells, each a fresh `sumie run` process including start-up and the cluster's start; medians of {args.repeats} interleaved runs; "
        f"machine: {os.cpu_count()} CPU cores, llvmpipe).", "",
        markdown_table(shown, ["engine", "workers", "median_s", "cells_per_s", "speedup", "runs_s"]), "",
        "`speedup` is against the local engine (one process, no cluster). Chart: `scaling.png`/`.pdf`.", ""]))


if __name__ == "__main__":
    main()
