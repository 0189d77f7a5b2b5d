"""Shader changes side by side in one process: this checkout's shaders/ against a base commit's,
two renderers on one context, alternating round by round (a shader-only change needs no second
toolkit tree, and one process removes the start-to-start noise that ab_speed.py averages out).

Per mesh (the ink preset at 1024x768, framed as `sumie render` frames it): the frame (draw +
finish, median of 6 a round) and each pass (`sumie bench --passes`' glFinish brackets, median
of 4 a round); reported: both versions' medians and the median of the rounds' head/base ratios.
It first checks that both versions give the same image (printed: the pixels that differ).

Usage: .venv/bin/python scripts/ab_shaders.py BASE_COMMIT [MESH ...] [--rounds 8] [--out FILE.md]
"""

from __future__ import annotations

import argparse
import io
import statistics
import subprocess
import tarfile
import tempfile
import time
from pathlib import Path

from toolkit.camera import Camera, Light, framed
from toolkit.mesh.catalog import get_mesh
from toolkit.rendering.bench import pass_breakdown
from toolkit.rendering.gl import create_context
from toolkit.rendering.presets import preset_style
from toolkit.rendering.renderer import Renderer

ROOT = Path(__file__).resolve().parents[1]


def base_shaders(commit: str, into: Path) -> Path:
    """`commit`'s shaders/ folder extracted under `into` (git archive: no worktree needed)."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit, "shaders"], check=True,
                             capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(into, filter="data")
    return into / "shaders"


def frame_ms(renderer: Renderer, gpu, style, camera: Camera, frames: int = 6) -> float:
    """Median wall ms of `frames` draws, each followed by glFinish."""
    times = []
    for _ in range(frames):
        start = time.perf_counter()
        renderer.draw(gpu, style, camera)
        renderer.finish()
        times.append(time.perf_counter() - start)
    return statistics.median(times) * 1e3


def compare(renderers: dict[str, Renderer], mesh: str, rounds: int) -> list[str]:
    """Markdown rows for one mesh: its frame and passes, base and head alternating."""
    style = preset_style("ink")
    gpus = {k: r.upload(get_mesh(mesh)) for k, r in renderers.items()}
    camera = framed(Camera(), gpus["head"].radius, style.frame_fill)
    images = {k: r.render(gpus[k], style, camera) for k, r in renderers.items()}
    differ = int((images["base"] != images["head"]).any(axis=2).sum())
    times: dict[str, dict[str, list[float]]] = {k: {} for k in renderers}
    for n in range(rounds):
        for k in ("base", "head") if n % 2 else ("head", "base"):
            times[k].setdefault("frame", []).append(frame_ms(renderers[k], gpus[k], style, camera))
            for name, ms in pass_breakdown(renderers[k], gpus[k], style, camera, Light(), frames=4)[0].items():
                times[k].setdefault(name, []).append(ms)
    for gpu in gpus.values():
        gpu.release()
    rows = []
    for name in times["head"]:
        base, head = times["base"][name], times["head"][name]
        ratio = statistics.median(h / b for h, b in zip(head, base))
        rows.append(f"| {mesh} | {name} | {statistics.median(base):.2f} | {statistics.median(head):.2f} | {ratio:.3f} |")
    rows.append(f"| {mesh} | pixels that differ | {differ} | | |")
    return rows


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("base")
    parser.add_argument("meshes", nargs="*", default=["bunny", "bamboo", "cartoon-airplane-855k"])
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--out", help="also write the table to this Markdown file")
    args = parser.parse_args()
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], check=True,
                          capture_output=True, text=True).stdout.strip()
    with tempfile.TemporaryDirectory() as tmp:
        ctx = create_context()
        renderers = {"base": Renderer(ctx, 1024, 768, shader_dir=base_shaders(args.base, Path(tmp))),
                     "head": Renderer(ctx, 1024, 768)}
        lines = [f"# Shaders side by side: {args.base} (base) against {head}'s checkout (head)", "",
                 f"`.venv/bin/python scripts/ab_shaders.py {args.base} {' '.join(args.meshes)} --rounds {args.rounds}`: "
                 "the ink preset at 1024x768, framed; ms are medians over rounds, the ratio is the median "
                 "of the rounds' head/base ratios.", "",
                 "| mesh | measure | base ms | head ms | head/base |", "|---|---|---:|---:|---:|"]
        for mesh in args.meshes:
            lines += compare(renderers, mesh, args.rounds)
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        from toolkit.files import write_text_atomic

        write_text_atomic(Path(args.out), text)


if __name__ == "__main__":
    main()
