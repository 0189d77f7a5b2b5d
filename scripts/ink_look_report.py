"""Issue 13's targets from the ink_look runs: results/ink_look/targets.md and the contact sheet of
ink renders beside reference paintings at the same size (sheet_vs_paintings.jpg).

Usage: .venv/bin/python scripts/ink_look_report.py REFERENCES_DIR
Reads results/ink_look, results/ink_look_4k, results/ink_look_turntable and results/ink_look_seeds
(scripts/run_ink_look.sh).
Stroke width variation is measured on the 512-px renders the runs keep (the likeness feature
scale) and on the paintings by the same function (toolkit.evaluation.likeness.style_features).
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import cv2
import numpy as np

from toolkit.evaluation import references as refs
from toolkit.images import read_rgb

RESULTS = Path("results")


def rows(run: str) -> list[dict]:
    with open(RESULTS / run / "metrics.csv") as f:
        return [r for r in csv.DictReader(f) if not r.get("error")]


def features(run: str, row: dict) -> dict:
    return refs.describe_tone(read_rgb(RESULTS / run / "renders" / f"{row['key']}.png"))[0]["features"]


def share(values: list[bool]) -> str:
    return f"{sum(values)}/{len(values)} ({100 * np.mean(values):.0f}%)"


def summarise(run: str, ref_features: list[dict]) -> list[str]:
    lo_cov, hi_cov = (f([r["coverage"] for r in ref_features]) for f in (min, max))
    ref_wv = float(np.median([r["width_variation"] for r in ref_features]))
    table = ["| preset | renders | inside references | likeness median | coverage in paintings' range "
             f"[{lo_cov:.2f}, {hi_cov:.2f}] | tone EMD median | edge F1 >= 0.90 | one stroke >= 0.8 of each contour | "
             f"one line >= 0.8 of the whole contour | width variation >= paintings' median {ref_wv:.3f} | "
             "frame ms median |", "|" + "---|" * 11]
    by_part = {}
    for row in rows(run):
        by_part.setdefault(row["part"], []).append(row)
    medians = {}
    for part, group in sorted(by_part.items()):
        feats = [features(run, r) for r in group]

        def num(key: str, group: list[dict] = group) -> list[float]:
            return [float(r[key]) for r in group]

        medians[part] = float(np.median(num("frame_ms")))
        table.append(
            f"| {part} | {len(group)} | {share([v >= 0.5 for v in num('inside_references')])} | "
            f"{np.median(num('painting_likeness')):.3f} | "
            f"{share([lo_cov <= f['coverage'] <= hi_cov for f in feats])} | "
            f"{np.median(num('tone_emd_median')):.3f} | {share([v >= 0.9 for v in num('edge_f1')])} "
            f"(median {np.median(num('edge_f1')):.3f}) | {share([v >= 0.8 for v in num('contour_covered_each')])} "
            f"(median {np.median(num('contour_covered_each')):.3f}) | "
            f"{share([v >= 0.8 for v in num('contour_covered_by_one')])} "
            f"(median {np.median(num('contour_covered_by_one')):.3f}) | "
            f"{share([f['width_variation'] >= ref_wv for f in feats])} (median "
            f"{np.median([f['width_variation'] for f in feats]):.3f}) | {medians[part]:.1f} |")
    if {"ink", "faithful"} <= set(medians):
        per_mesh = {p: {r["mesh"]: float(r["frame_ms"]) for r in by_part[p]} for p in ("ink", "faithful")}
        ratios = [per_mesh["ink"][m] / per_mesh["faithful"][m] for m in per_mesh["ink"] if m in per_mesh["faithful"]]
        table.append("")
        table.append(f"Frame time ink / faithful, same run, per subject: median {np.median(ratios):.2f}x "
                     f"(range {min(ratios):.2f}-{max(ratios):.2f}x).")
    return table


def turntable() -> list[str]:
    path = RESULTS / "ink_look_turntable" / "temporal.json"
    if not path.exists():
        return ["(no turntable run)"]
    lines = ["| preset | mesh | temporal_ratio (target <= 1.5) | flicker_ratio |", "|---|---|---|---|"]
    for r in json.loads(path.read_text()):
        lines.append(f"| {r['part']} | {r['mesh']} | {r['temporal_ratio']:.2f} | {r['flicker_ratio']:.2f} |")
    return lines


def seeds() -> list[str]:
    """The ink preset's numbers at 1024x768 for seed 0 (results/ink_look) and each run of
    results/ink_look_seeds: the seed draws the paper, the brushes and the strokes' jitter."""
    runs = [("0", "ink_look")] + [(p.name.removeprefix("seed"), f"ink_look_seeds/{p.name}")
                                  for p in sorted((RESULTS / "ink_look_seeds").glob("seed*"))]
    lines = ["| seed | inside references | likeness median | tone EMD median | edge F1 median | one stroke of each contour, median |",
             "|---|---|---|---|---|---|"]
    for seed, run in runs:
        ink = [r for r in rows(run) if r["part"] == "ink"]

        def median(key: str, ink: list[dict] = ink) -> float:
            return float(np.median([float(r[key]) for r in ink]))

        lines.append(f"| {seed} | {share([float(r['inside_references']) >= 0.5 for r in ink])} | "
                     f"{median('painting_likeness'):.3f} | {median('tone_emd_median'):.3f} | {median('edge_f1'):.3f} | "
                     f"{median('contour_covered_each'):.3f} |")
    return lines


SHEET_SUBJECTS = ("bunny", "cow", "bone", "sphere-482", "cartoon-airplane", "airplane", "bamboo",
                  "meshes/scene_ink_grove.toml", "meshes/scene_ink_pair.toml", "meshes/scene_ink_still_life.toml")


def sheet(ref_dir: Path, out: Path) -> None:
    """Ink renders (top two rows) and ten paintings (bottom two), all as 384 x 288 tiles, 5 a row
    (JPEG: a PNG of it is 6 MB)."""
    ink = {r["mesh"]: r for r in rows("ink_look") if r["part"] == "ink"}
    images = [read_rgb(RESULTS / "ink_look" / "renders" / f"{ink[m]['key']}.png") for m in SHEET_SUBJECTS if m in ink]
    images += [read_rgb(p) for p in sorted(ref_dir.glob("*.jpg"))[:10]]
    tiles = [cv2.resize(im, (384, 288), interpolation=cv2.INTER_AREA) for im in images]
    while len(tiles) % 5:
        tiles.append(np.full((288, 384, 3), 255, np.uint8))
    grid = np.vstack([np.hstack(tiles[i:i + 5]) for i in range(0, len(tiles), 5)])
    cv2.imwrite(str(out), np.ascontiguousarray(grid[..., ::-1]), [cv2.IMWRITE_JPEG_QUALITY, 90])


def main(ref_dir: Path) -> None:
    ref_features = [refs.describe_tone(read_rgb(p), border=0.03)[0]["features"] for p in sorted(ref_dir.glob("*.jpg"))]
    text = ["# Ink look: issue 13's targets", "",
            "Command: `bash scripts/run_ink_look.sh` (the three runs, then this report: "
            "`.venv/bin/python scripts/ink_look_report.py ../shared/references`).", ""]
    for run, title in (("ink_look", "1024x768"), ("ink_look_4k", "3840x2160")):
        if (RESULTS / run / "metrics.csv").exists():
            text += [f"## {title} (results/{run})", "", *summarise(run, ref_features), ""]
    text += ["## Turntables, 1024x768 (results/ink_look_turntable)", "", *turntable(), ""]
    if (RESULTS / "ink_look_seeds").is_dir():
        text += ["## The ink preset over seeds, 1024x768 (results/ink_look, results/ink_look_seeds)", "", *seeds(), ""]
    (RESULTS / "ink_look" / "targets.md").write_text("\n".join(text))
    sheet(ref_dir, RESULTS / "ink_look" / "sheet_vs_paintings.jpg")
    print("\n".join(text))


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "../shared/references"))
