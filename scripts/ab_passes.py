"""Per-pass times of two code versions side by side: `sumie bench --passes` of the full style
(performance.FULL) for each mesh and frame size, base and head alternating, each in a fresh
process from its own tree; the medians of each pass over the runs as a Markdown table.

Usage: .venv/bin/python scripts/ab_passes.py BASE_COMMIT [--runs 2] [--out results/performance/same_vm]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from ab_speed import base_worktree, head_commit
from performance import FULL, installed_env

ROOT = Path(__file__).resolve().parents[1]
CASES = (("bunny", 1024, 768), ("bunny", 2048, 1536), ("bamboo", 1024, 768), ("bamboo", 2048, 1536))


def bench(tree: Path, mesh: str, width: int, height: int, record: Path) -> dict:
    """One `sumie bench --passes` row of `mesh` at width x height, run from `tree`."""
    sets = [arg for key, value in FULL.items() for arg in ("--set", f"{key}={str(value).lower()}")]
    subprocess.run([sys.executable, "-m", "toolkit", "bench", mesh, "--preset", "faithful", *sets, "--passes",
                    "--frames", "10", "--width", str(width), "--height", str(height), "--record", str(record)],
                   check=True, capture_output=True, cwd=tree, env=installed_env(tree))
    return json.loads(record.read_text())[0]


def cell(ms: float | None) -> str:
    """A table cell: milliseconds, or - for a pass the version does not run."""
    return "-" if ms is None else f"{ms:.2f}"


def table(runs: dict[str, list[dict]]) -> list[str]:
    """Markdown rows: per case, the frame and each pass, base and head medians and their ratio."""
    lines = ["| mesh | size | pass | base ms | head ms | head / base |", "|---|---|---|---:|---:|---:|"]
    for mesh, width, height in CASES:
        key = f"{mesh} {width}x{height}"
        base, head = ([r for r in runs[v] if r["case"] == key] for v in ("base", "head"))
        names = ["frame"] + list(dict.fromkeys(p for r in base + head for p in r["passes"]))
        for name in names:
            def median(rows: list[dict]) -> float | None:
                values = [r["median_ms"] if name == "frame" else r["passes"].get(name) for r in rows]
                values = [v for v in values if v is not None]
                return statistics.median(values) if values else None
            b, h = median(base), median(head)
            ratio = f"{h / b:.3f}" if b and h else ""
            lines.append(f"| {mesh} | {width}x{height} | {name} | {cell(b)} | {cell(h)} | {ratio} |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base")
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "performance" / "same_vm")
    args = parser.parse_args()
    head = head_commit()
    runs: dict[str, list[dict]] = {"base": [], "head": []}
    with tempfile.TemporaryDirectory() as tmp, base_worktree(args.base, tmp) as base_tree:
        for run in range(args.runs):
            for version, tree in (("base", base_tree), ("head", ROOT)):
                for mesh, width, height in CASES:
                    row = bench(tree, mesh, width, height, Path(tmp) / "row.json")
                    runs[version].append({"case": f"{mesh} {width}x{height}", "run": run,
                                          "median_ms": row["median_ms"], "passes": row["passes"]})
    stem = args.out / f"passes_{args.base[:7]}_{head}"
    args.out.mkdir(parents=True, exist_ok=True)
    stem.with_suffix(".json").write_text(json.dumps({"base": args.base, "head": head, "runs": runs}, indent=1))
    lines = [f"# Per pass, {head} against {args.base[:7]}, {args.runs} alternating runs "
             f"(`.venv/bin/python scripts/ab_passes.py {args.base[:7]} --runs {args.runs}`; the full style, "
             "`sumie bench --passes`, glFinish-bracketed medians of 10 frames)", "", *table(runs)]
    stem.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print(stem.with_suffix(".md"))


if __name__ == "__main__":
    main()
