"""Tables, charts and contact sheets rebuilt from metrics.csv alone (`sumie report DIR`)."""

from __future__ import annotations

import csv
import json
import warnings
from pathlib import Path

import numpy as np

from toolkit.errors import ToolkitError
from toolkit.files import write_text_atomic
from toolkit.report.labels import label
from toolkit.report.tables import fmt, markdown_table, write_csv_and_latex

KEY_METRICS = ["edge_f1", "contour_covered_by_one", "contour_covered_each", "contour_breaks_per_100px", "ssim",
               "psnr_db", "faceting_index", "back_face_leak", "painting_likeness", "tone_emd_median", "coverage",
               "endpoints_per_100px"]
BASE = ["mesh", "recipe", "vertices", "thesis_vertices", "faces", "preprocess_s", "frame_ms", "thesis_fps"]
FILES_README = """# {name}

Produced by `sumie run {config}`; rebuild the tables and charts with `sumie report {out}`.

- `config.toml`: the config as run. `manifest.json`: commit, package versions, GL renderer,
  seed, machine, wall time. `metrics.csv`: raw tidy rows, one per cell (never edited).
- `summary.md`: the tables derived from metrics.csv (per part, stability and temporal sections);
  `summary.csv` and `summary.tex` (booktabs) hold the same per-part tables.
- `charts/`: one chart per `x:y` pair in the config's report.charts, Pareto charts for face sweeps
  (PNG and PDF).
- `sheets/`: contact sheets, one per part, each image labelled with its metrics.
- `renders/`: thumbnails named by cell key (the `key` column). `cells/`: per-cell results
  (what resuming reads).
"""


LEAD_COLUMNS = ("key", "part", "mesh", "recipe")  # metrics.csv's first columns, in every row


def read_metrics(path: Path) -> list[dict]:
    """metrics.csv's rows, numbers as floats; a file that is no such table (cut short, edited,
    another file of that name) is one ToolkitError, not a failure deep in the tables."""
    if not path.is_file():
        raise ToolkitError(str(path), "metrics.csv not found (run the experiment first)")
    try:
        with path.open(newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            rows, columns = list(reader), reader.fieldnames or []
    except (UnicodeDecodeError, csv.Error) as exc:
        raise ToolkitError(str(path), f"not a metrics table ({exc})") from None
    missing = [c for c in LEAD_COLUMNS if c not in columns]
    if missing:
        raise ToolkitError(str(path), f"not a metrics table: no {', '.join(missing)} column (run the experiment "
                           "again to rewrite it from its cells)")
    if not rows:
        raise ToolkitError(str(path), "has no rows (run the experiment first)")
    ragged = next((line for line, row in enumerate(rows, 2) if None in row or None in row.values()), None)
    if ragged is not None:
        raise ToolkitError(str(path), f"line {ragged}: not as many values as columns (the file was cut short or "
                           "edited; run the experiment again to rewrite it from its cells)")
    for row in rows:
        for k, v in row.items():
            try:
                row[k] = float(v)
            except (TypeError, ValueError):
                pass
    return rows


def stability(rows: list[dict], sweep: str, metrics: list[str]) -> list[str]:
    """Variance of each metric along a one-key sweep and its cliffs: steps whose change is more
    than 3x the median step, more than 10% of the metric's range over the sweep and more than
    2% of its mean (so a flat metric's noise is not called a cliff)."""
    lines = []
    for (mesh, recipe), group in _groups(rows, ("mesh", "recipe")).items():
        group = sorted(group, key=lambda r: r[sweep] if isinstance(r[sweep], float) else str(r[sweep]))
        for m in metrics:
            values = np.array([r[m] for r in group if isinstance(r.get(m), float)])
            if len(values) < 3:
                continue
            steps = np.abs(np.diff(values))
            span = max(np.ptp(values), 1e-12)
            cliffs = [f"{fmt(group[i][sweep])}->{fmt(group[i + 1][sweep])}" for i in np.flatnonzero(
                (steps > 3 * max(np.median(steps), 1e-12)) & (steps > 0.1 * span)
                & (steps > 0.02 * abs(values.mean())))]
            lines.append(f"| {mesh} | {recipe} | {sweep.replace('sweep:', '')} | {m} | {values.var():.4g} | "
                         f"{values.min():.4g}..{values.max():.4g} | {', '.join(cliffs) or 'none'} |")
    return lines


def _groups(rows: list[dict], keys: tuple[str, ...]) -> dict:
    out: dict = {}
    for r in rows:
        out.setdefault(tuple(r[k] for k in keys), []).append(r)
    return out


def means(rows: list[dict]) -> list[dict]:
    """One row per (mesh, recipe): the mean of every numeric column, in first-seen order."""
    out = []
    for (mesh, recipe), group in _groups(rows, ("mesh", "recipe")).items():
        row = {"mesh": mesh, "recipe": recipe}
        for key in group[0]:
            values = [r[key] for r in group if isinstance(r.get(key), float)]
            if values and key not in row:
                row[key] = float(np.mean(values))
        out.append(row)
    return out


def write_summary(out: Path, rows: list[dict]) -> None:
    sweeps = [c for c in rows[0] if c.startswith("sweep:")] if rows else []
    text = [f"# Summary: {out.name}", "", "Arrows: which way is better (README, metric cards). The same tables: "
            "`summary.csv`, `summary.tex` (booktabs).", ""]
    tables = []
    for part, group in _groups(rows, ("part",)).items():
        tables.append((part[0], group, BASE[:2] + sweeps + BASE[2:] + KEY_METRICS))
        text += [f"## Part `{part[0]}` ({len(group)} cells)", "",
                 markdown_table(group, BASE[:2] + sweeps + BASE[2:] + KEY_METRICS), ""]
        if len(group) > len(_groups(group, ("mesh", "recipe"))):
            text += ["### Means per mesh and recipe (over sweep points and views)", "",
                     markdown_table(means(group), BASE[:2] + BASE[2:] + KEY_METRICS), ""]
        part_sweeps = [s for s in sweeps if any(r.get(s, "") != "" for r in group)]
        points = {tuple(str(r[s]) for s in part_sweeps) for r in group}
        one_axis = part_sweeps and len({str(r[part_sweeps[0]]) for r in group}) == len(points)  # one key, or zipped
        if one_axis and len(points) >= 3:
            text += ["### Stability along the sweep", "",
                     "| mesh | recipe | sweep | metric | variance | range | cliffs |", "|---|---|---|---|---|---|---|",
                     *stability(group, part_sweeps[0], ["edge_f1", "contour_covered_by_one", "ssim",
                                                        "back_face_leak", "tone_emd_median", "endpoints_per_100px"]), ""]
    temporal = out / "temporal.json"
    if temporal.is_file():
        t = json.loads(temporal.read_text())
        text += ["## Turntable temporal stability", "",
                 markdown_table([{**r, "point": json.dumps(r["point"])} for r in t],
                                ["part", "mesh", "recipe", "point", "frames", "temporal_ratio", "flicker_ratio", "warping_error",
                                 "warping_error_plain"]), ""]
    write_text_atomic(out / "summary.md", "\n".join(text))
    write_csv_and_latex(out, tables)


def _warn_no_chart(out: Path, pair: str, rows: list[dict]) -> None:
    """Why a chart of the config is not drawn: a column metrics.csv lacks (a typo), or no row
    with numbers in both (the metric group was off)."""
    columns = {k for r in rows for k in r}
    missing = [c for c in pair.rsplit(":", 1) if c not in columns]
    why = (f"no column {', '.join(map(repr, missing))} in metrics.csv (it has: {', '.join(sorted(columns))})"
           if missing else "no row has numbers in both columns")
    warnings.warn(f"{out}: chart {pair!r} not drawn: {why}", stacklevel=2)


def write_charts(out: Path, rows: list[dict], pairs: tuple[str, ...]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (out / "charts").mkdir(exist_ok=True)
    for pair in pairs:
        x, y = pair.rsplit(":", 1)
        if not any(isinstance(r.get(x), float) and isinstance(r.get(y), float) for r in rows):
            _warn_no_chart(out, pair, rows)
            continue
        fig, ax = plt.subplots(figsize=(6, 4), dpi=110)
        usable = [r for r in rows if isinstance(r.get(x), float) and isinstance(r.get(y), float)]
        for (mesh, recipe), group in sorted(_groups(usable, ("mesh", "recipe")).items()):
            ax.scatter([r[x] for r in group], [r[y] for r in group], label=f"{mesh} / {recipe}", s=18)
        ax.set_xlabel(label(x))
        ax.set_ylabel(label(y))
        if x == "faces":
            ax.set_xscale("log")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
        fig.tight_layout()
        save_figure(fig, out / "charts" / f"{_file(x)}-vs-{_file(y)}")
        plt.close(fig)
    if any("sweep:preprocess.faces" in r and r["sweep:preprocess.faces"] != "" for r in rows):
        write_pareto(out, rows, plt)


def _file(name: str) -> str:
    """A column or mesh name as a file-name part (no ':' or '/')."""
    return name.replace("sweep:", "").replace(":", "-").replace("/", "-")


def save_figure(fig, stem: Path) -> None:
    """PNG for reading and PDF for print, beside each other."""
    from toolkit.files import atomic_path

    for suffix in (".png", ".pdf"):
        with atomic_path(stem.with_suffix(suffix)) as tmp:
            fig.savefig(tmp)


def write_pareto(out: Path, rows: list[dict], plt) -> None:
    """Per mesh: accuracy against frame time over the face sweep, the Pareto front, and the
    budget step's choice (the `budget_faces` column the runner records) marked."""
    for (mesh,), group in _groups([r for r in rows if r.get("sweep:preprocess.faces", "") != ""], ("mesh",)).items():
        group = sorted(group, key=lambda r: r["faces"])
        fig, axes = plt.subplots(1, 2, figsize=(10, 4), dpi=110)
        for metric, ax in zip(("edge_f1", "ssim"), axes):
            xs, ys = np.array([r["frame_ms"] for r in group]), np.array([r.get(metric, np.nan) for r in group])
            ax.scatter(xs, ys, c=np.log10([r["faces"] for r in group]), cmap="viridis", s=25)
            for r, xv, yv in zip(group, xs, ys):
                ax.annotate(f"{int(r['faces'])}", (xv, yv), fontsize=6)
            order = np.argsort(xs)
            front, best = [], -np.inf
            for i in order:
                if ys[i] > best:
                    front.append(i)
                    best = ys[i]
            ax.plot(xs[front], ys[front], "k--", lw=0.8, label="Pareto front")
            budget = int(group[0]["budget_faces"])
            pick = int(np.argmin([abs(np.log(r["faces"] / budget)) for r in group]))
            ax.scatter([xs[pick]], [ys[pick]], marker="*", s=180, c="red", label=f"budget choice (~{budget} faces)")
            ax.set_xlabel(label("frame_ms"))
            ax.set_ylabel(label(metric))
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        fig.suptitle(f"{mesh}: accuracy vs frame time over face budgets")
        fig.tight_layout()
        save_figure(fig, out / "charts" / f"pareto-{_file(mesh)}")
        plt.close(fig)


def write_sheets(out: Path, rows: list[dict]) -> None:
    """One contact sheet per part: thumbnails in cell order, each labelled with its metrics."""
    import cv2

    from toolkit.images import read_rgb, write_png

    for (part,), group in _groups(rows, ("part",)).items():
        tiles = []
        for r in group:
            path = out / "renders" / f"{r['key']}.png"
            if not path.is_file():
                continue
            img = read_rgb(path)
            label = [f"{r['mesh']} {r['recipe']}"[:34]]
            label += [f"{k.replace('sweep:', '').split('.')[-1]}={fmt(v)}" for k, v in r.items()
                      if k.startswith("sweep:") and v != ""][:3]
            label.append(" ".join(f"{n}={fmt(r[k])}" for n, k in (("F1", "edge_f1"), ("leak", "back_face_leak"),
                                                                 ("emd", "tone_emd_median")) if isinstance(r.get(k), float)))
            band = np.full((14 * len(label) + 4, img.shape[1], 3), 255, np.uint8)
            for i, line in enumerate(label):
                cv2.putText(band, line, (3, 13 + 14 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.36, (0, 0, 0), 1, cv2.LINE_AA)
            tiles.append(np.vstack([img, band]))
        if not tiles:
            continue
        h = max(t.shape[0] for t in tiles)
        tiles = [np.pad(t, ((0, h - t.shape[0]), (0, 0), (0, 0)), constant_values=255) for t in tiles]
        cols = min(6, len(tiles))
        while len(tiles) % cols:
            tiles.append(np.full_like(tiles[0], 255))
        grid = np.vstack([np.hstack(tiles[i:i + cols]) for i in range(0, len(tiles), cols)])
        write_png(out / "sheets" / f"{part}.png", grid)


def build_report(out: Path, *, name: str, charts: tuple[str, ...], sheets: bool) -> None:
    """Rebuild summary.md, charts/ and sheets/ from metrics.csv (no rendering); `name`, `charts`
    and `sheets` are the experiment's report settings."""
    rows = read_metrics(out / "metrics.csv")
    write_summary(out, rows)
    write_charts(out, rows, charts)
    if sheets:
        write_sheets(out, rows)
    write_text_atomic(out / "README.md", FILES_README.format(name=name, out=out, config=f"experiments/{name}.toml"))
