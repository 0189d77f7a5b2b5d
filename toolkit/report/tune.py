"""A tuning study's outputs: the trials table, the Pareto chart, the sheet of the reference
beside the starting and best renders, and its README (numbers only from the study's rows)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from toolkit.files import write_text_atomic
from toolkit.report.labels import label
from toolkit.report.tables import fmt, markdown_table

SCORES = ["target_likeness", "target_distance", "painting_likeness", "edge_f1", "frame_ms"]


def pareto_front(points: np.ndarray) -> np.ndarray:
    """Indices of the points (rows of objectives, all minimised) no other point dominates."""
    keep = [i for i, p in enumerate(points)
            if not np.any(np.all(points <= p, axis=1) & np.any(points < p, axis=1))]
    return np.array(keep, int)


def write_trials(out: Path, trials: list[dict], params: list[str]) -> None:
    """trials.csv: one row per complete trial, its values, scores, feasibility and front."""
    import pandas as pd

    from toolkit.files import atomic_path

    with atomic_path(out / "trials.csv") as tmp:
        pd.DataFrame(trials, columns=["number", *params, *SCORES, "feasible", "pareto", "key"]).to_csv(
            tmp, index=False, float_format="%.6g")


def write_pareto_chart(out: Path, trials: list[dict], title: str) -> None:
    """Likeness to the painting (left) and the style distance it ranks (right) against frame
    time: every trial, feasible ones filled, the feasible Pareto front joined, the starting
    style and the chosen best marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from toolkit.report.build import save_figure

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), dpi=120)
    feasible = np.array([t["feasible"] for t in trials])
    front = sorted((t for t in trials if t["pareto"]), key=lambda t: t["frame_ms"])
    start = next(t for t in trials if t["number"] == 0)
    best = next(t for t in trials if t.get("best"))
    x = np.array([t["frame_ms"] for t in trials])
    for ax, metric in zip(axes, ("target_likeness", "target_distance")):
        y = np.array([t[metric] for t in trials])
        ax.scatter(x[~feasible], y[~feasible], facecolors="none", edgecolors="grey", s=22,
                   label="edge F1 below the bound")
        ax.scatter(x[feasible], y[feasible], c="tab:blue", s=22, label="feasible trial")
        ax.plot([t["frame_ms"] for t in front], [t[metric] for t in front], "k--", lw=0.9, label="Pareto front")
        ax.scatter([start["frame_ms"]], [start[metric]], marker="s", s=70, c="orange", label="starting style")
        ax.scatter([best["frame_ms"]], [best[metric]], marker="*", s=180, c="red", label="best (most alike)")
        ax.set_xlabel(label("frame_ms"))
        ax.set_ylabel(label(metric))
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    save_figure(fig, out / "pareto")
    plt.close(fig)


def write_sheet(out: Path, reference: np.ndarray, start: np.ndarray, best: np.ndarray, height: int = 384) -> None:
    """best.png: the reference painting, the starting render and the best render, same height."""
    import cv2

    from toolkit.images import write_png

    def fit(image: np.ndarray) -> np.ndarray:
        scale = height / image.shape[0]
        return cv2.resize(image, (max(1, round(image.shape[1] * scale)), height), interpolation=cv2.INTER_AREA)

    panels = [fit(i) for i in (reference, start, best)]
    gap = np.full((height, 8, 3), 255, np.uint8)
    write_png(out / "best.png", np.hstack([panels[0], gap, panels[1], gap, panels[2]]))


def write_readme(out: Path, summary: dict) -> None:
    """README.md: what was tuned towards what, before and after, and on the other paintings."""
    s = summary
    rows = [{"": "starting style", **s["start"]}, {"": "best trial", **s["best"]}]
    general = [{"": name, **values} for name, values in s["other_references"].items()]
    text = [f"# Tuning {s['mesh']} towards {s['reference']}", "",
            f"Produced by `{s['command']}` ({s['trials']} complete trials, {s['engine']} engine).",
            "Objectives (both minimised): style distance to the painting and frame time; constraint: "
            f"edge F1 >= {s['min_edge_f1']:.3f} (the starting style's unless set). Optuna TPE, seed {s['seed']}; "
            "study in `study.journal` (re-running the command resumes it)."
            + ("" if s["best"].get("feasible", True) else
               " **No trial met the constraint: the best trial is the most alike of all, below it.**"), "",
            markdown_table(rows, ["", *SCORES]), "",
            "On the other reference paintings (each alone as the target; higher is more alike):", "",
            markdown_table(general, ["", "start", "best"]), "",
            f"Other paintings the best style is more alike than the start: {s['generalises']}.", "",
            "Files: `manifest.json` (commit, versions, GL renderers), `trials.csv` (every complete trial), "
            "`pareto.png`/`.pdf` (the front), `best.png` "
            "(reference | start | best), `best.toml` (the best style as an experiment config; "
            "`sumie render MESH --config best.toml` renders with it).", ""]
    write_text_atomic(out / "README.md", "\n".join(text))


def scores_row(trial: dict) -> dict:
    return {k: fmt(trial[k], k) for k in SCORES}
