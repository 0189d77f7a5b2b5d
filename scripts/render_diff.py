"""How much a code change moves the images and the numbers: this checkout's renders and metric
values against a base commit's, made by the same script in each version's tree.

Renders: every catalogue mesh in the faithful, full and ink styles at 320x240, framed as
`toolkit.render` frames each style (33 frames), and the ink preset at 1024x768 on four meshes.
Per frame: the share of pixels that differ, that differ by more than 2 levels, the largest
difference. Metric values: every group of `measure_render` on the four 1024x768 ink frames, the
largest relative change per metric.

Usage: .venv/bin/python scripts/render_diff.py BASE_COMMIT [--out results/performance/same_vm]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from ab_speed import FRONT_END, base_worktree, head_commit
from performance import FULL, installed_env

ROOT = Path(__file__).resolve().parents[1]
LARGE = ("bunny", "sphere-482", "bamboo", "cow")  # the 1024x768 ink frames, with their metric values

# Run inside each version's tree: only APIs both versions have.
RENDER = FRONT_END + f"""import json, sys
import numpy as np
from toolkit.camera import Camera, Light, framed
from toolkit.evaluation.measure import measure_render
from toolkit.evaluation.references import load_profile
from toolkit.mesh.catalog import ENTRIES, get_mesh
from toolkit.rendering.gl import create_context
from toolkit.rendering.presets import preset_style
from toolkit.rendering.renderer import Renderer
from toolkit.rendering.style import Style
styles = {{"faithful": Style(), "full": Style(**{FULL!r}), "ink": preset_style("ink")}}
frames, values = {{}}, {{}}
small, large = Renderer(create_context(), 320, 240), Renderer(create_context(), 1024, 768)
for name in ENTRIES:
    gpu = small.upload(get_mesh(name))
    for label, style in styles.items():
        frames[f"{{name}} {{label}} 320x240"] = small.render(gpu, style, framed(Camera(), gpu.radius, style.frame_fill))
    gpu.release()
profile = load_profile(None)
for name in {list(LARGE)!r}:
    gpu, style = large.upload(get_mesh(name)), styles["ink"]
    camera = framed(Camera(), gpu.radius, style.frame_fill)
    image = frames[f"{{name}} ink 1024x768"] = large.render(gpu, style, camera)
    values[name] = measure_render(large, gpu, gpu, image, style, camera, Light(), profile=profile)
np.savez_compressed(sys.argv[1], **frames)
print("RESULT " + json.dumps(values))"""


def renders(tree: Path, into: Path) -> tuple[dict[str, np.ndarray], dict[str, dict[str, float]]]:
    """The frames and metric values RENDER makes in `tree`."""
    proc = subprocess.run([sys.executable, "-c", RENDER, str(into)], capture_output=True, text=True, cwd=tree,
                          env=installed_env(tree))
    if proc.returncode:
        raise SystemExit(f"render_diff: the renders in {tree} failed:\n{proc.stderr[-2000:]}")
    values = json.loads(next(x for x in proc.stdout.splitlines() if x.startswith("RESULT ")).split(" ", 1)[1])
    with np.load(into) as frames:
        return {k: frames[k] for k in frames.files}, values


def frame_rows(base: dict[str, np.ndarray], head: dict[str, np.ndarray]) -> list[str]:
    """A Markdown row per frame: the shares of pixels that differ (at all, by more than 2 levels), the largest difference."""
    rows = []
    for key in base:
        diff = np.abs(base[key].astype(int) - head[key].astype(int)).max(axis=2)
        rows.append(f"| {key} | {100 * (diff > 0).mean():.3f} | {100 * (diff > 2).mean():.3f} | {int(diff.max())} |")
    return rows


def metric_rows(base: dict[str, dict[str, float]], head: dict[str, dict[str, float]]) -> list[str]:
    """A Markdown row per metric: its largest change over the frames, absolute and relative to the
    base value, and that frame's two values."""
    rows = []
    for metric in base[next(iter(base))]:
        frame = max(base, key=lambda m: abs(head[m][metric] - base[m][metric]))
        before, after = base[frame][metric], head[frame][metric]
        relative = abs(after - before) / abs(before) if before else float(after != before)
        rows.append(f"| {metric} | {abs(after - before):.3g} | {100 * relative:.3g} | {frame}: {before:.4g} -> {after:.4g} |")
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "performance" / "same_vm")
    args = parser.parse_args()
    head = head_commit()
    with tempfile.TemporaryDirectory() as tmp, base_worktree(args.base, tmp) as base_tree:
        base_frames, base_values = renders(base_tree, Path(tmp) / "base.npz")
        head_frames, head_values = renders(ROOT, Path(tmp) / "head.npz")
    lines = [f"# Renders and metric values of {head} against {args.base[:7]} "
             f"(`.venv/bin/python scripts/render_diff.py {args.base[:7]}`)", "",
             "| frame | % pixels differ | % by > 2 levels | largest difference (levels) |", "|---|---:|---:|---:|",
             *frame_rows(base_frames, head_frames), "",
             f"Metric values (every group) of the 1024x768 ink frames of {', '.join(LARGE)}: the largest change.", "",
             "| metric | largest change | relative (%) | frame: base -> head |", "|---|---:|---:|---|", *metric_rows(base_values, head_values)]
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / f"render_diff_{args.base[:7]}_{head}.md"
    path.write_text("\n".join(lines) + "\n")
    print(path)


if __name__ == "__main__":
    main()
