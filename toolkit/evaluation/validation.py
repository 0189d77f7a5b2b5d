"""Does painting_likeness separate renders from paintings? (`sumie validate-likeness`)

Leave-one-out on a reference folder (each painting scored against the others), every catalogue
mesh rendered in the faithful style and with each upgrade, and the AUC of paintings against
renders (Mann-Whitney U / n1 n2: the chance a random painting scores above a random render)."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from toolkit.files import atomic_path, write_text_atomic

STYLES = {  # the faithful pipeline and every upgrade the renderer has, alone and together
    "faithful": {},
    "depth_prepass": {"depth_prepass": True},
    "screen_edges": {"screen_edges": True, "depth_prepass": True},
    "bleed": {"bleed": 2.0},
    "granulation": {"granulation": 0.6},
    "atmosphere": {"atmosphere": 1.0},
    "full": {"depth_prepass": True, "screen_edges": True, "bleed": 2.0, "granulation": 0.6},
}


def auc(positive: list[float], negative: list[float]) -> float:
    """Area under the ROC curve: P(positive > negative) + P(tie) / 2."""
    from scipy.stats import mannwhitneyu

    return float(mannwhitneyu(positive, negative).statistic / (len(positive) * len(negative)))


def reference_rows(folder: Path, profile: dict) -> list[dict]:
    from toolkit.evaluation.references import BORDER, describe_tone, read_image, score

    rows = []
    for name in sorted(profile["images"]):
        tone, _, _ = describe_tone(read_image(folder / name), border=BORDER)
        rows.append({"kind": "painting", "name": name, "style": "", **score(tone, profile, exclude=name),
                     **tone["features"]})
    return rows


def render_rows(profile: dict, width: int, height: int) -> list[dict]:
    from toolkit.camera import Camera
    from toolkit.evaluation.references import describe_tone, score
    from toolkit.mesh.catalog import ENTRIES, get_mesh
    from toolkit.rendering.gl import create_context
    from toolkit.rendering.renderer import Renderer
    from toolkit.rendering.style import Style

    renderer = Renderer(create_context(), width, height)
    rows = []
    for mesh in ENTRIES:
        gpu = renderer.upload(get_mesh(mesh))
        for style_name, keys in STYLES.items():
            tone, _, _ = describe_tone(renderer.render(gpu, Style(**keys), Camera()))
            rows.append({"kind": "render", "name": mesh, "style": style_name, **score(tone, profile),
                         **tone["features"]})
        gpu.release()
    return rows


def write_outputs(out: Path, rows: list[dict], command: str) -> dict:
    paint = [r["painting_likeness"] for r in rows if r["kind"] == "painting"]
    renders = [r for r in rows if r["kind"] == "render"]
    summary = {"auc": auc(paint, [r["painting_likeness"] for r in renders]),
               "paintings_inside": float(np.mean([r["inside_references"] for r in rows if r["kind"] == "painting"])),
               "renders_inside": float(np.mean([r["inside_references"] for r in renders]))}
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows({k: f"{v:.6g}" if isinstance(v, float) else v for k, v in r.items()} for r in rows)
    write_text_atomic(out / "likeness.csv", buf.getvalue())
    by_style = {s: [r for r in renders if r["style"] == s] for s in STYLES}
    lines = ["# Painting-likeness validation", "", f"Produced by `{command}`.", "",
             f"- AUC, paintings (leave-one-out) against every render: **{summary['auc']:.3f}**",
             f"- paintings inside the references: {summary['paintings_inside']:.2f}; "
             f"renders inside: {summary['renders_inside']:.2f}",
             f"- painting likeness, paintings: median {np.median(paint):.2f} "
             f"(range {min(paint):.2f}..{max(paint):.2f})", "",
             "| style | renders | likeness median | max | inside | AUC vs paintings |", "|---|---:|---:|---:|---:|---:|"]
    for style, group in by_style.items():
        scores = [r["painting_likeness"] for r in group]
        lines.append(f"| {style} | {len(group)} | {np.median(scores):.2f} | {max(scores):.2f} | "
                     f"{np.mean([r['inside_references'] for r in group]):.2f} | {auc(paint, scores):.3f} |")
    lines += ["", "`likeness.csv`: one row per image with its score, distance and twelve features; "
              "`likeness.png`: the scores, paintings beside each render style."]
    write_text_atomic(out / "README.md", "\n".join(lines) + "\n")
    _chart(out / "likeness.png", paint, by_style)
    return summary


def _chart(path: Path, paint: list[float], by_style: dict[str, list[dict]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = [("paintings\n(leave-one-out)", paint)] + [(s, [r["painting_likeness"] for r in g]) for s, g in by_style.items()]
    fig, ax = plt.subplots(figsize=(8, 3.6))
    rng = np.random.default_rng(0)
    for i, (label, values) in enumerate(groups):
        ax.scatter(i + rng.uniform(-0.15, 0.15, len(values)), values, s=14, color="k" if i == 0 else "tab:red")
    ax.set_xticks(range(len(groups)), [g[0] for g in groups], fontsize=8)
    ax.set_ylabel("painting likeness (0..1, higher = more typical)")
    ax.set_ylim(-0.05, 1.05)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
