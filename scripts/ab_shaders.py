"""Shader changes side by side in one process: this checkout's shaders/ against a base commit's,
two renderers on one context, alternating round by round (a shader-only change needs no second
toolkit tree, and one process removes the start-to-start noise that ab_speed.py averages out).

Per mesh (a style at 1024x768: the ink preset unless --preset/--set say otherwise, framed as
`toolkit.render` frames it: by its bounding sphere and the style's frame_fill): the frame (draw +
finish, median of 6 a round) and each pass (`sumie bench --passes`' glFinish brackets, median
of 4 a round); reported: both versions' medians and the median of the rounds' head/base ratios.
It first checks that both versions give the same image (printed: the pixels that differ).

Usage: .venv/bin/python scripts/ab_shaders.py BASE_COMMIT [MESH ...] [--rounds 8] [--out FILE.md]
       [--preset faithful|ink] [--set KEY=VALUE ...]  (e.g. the full style: --preset faithful
       --set depth_prepass=true --set screen_edges=true --set bleed=2 --set granulation=0.5)
"""

from __future__ import annotations

import argparse
import functools
import io
import statistics
import subprocess
import tarfile
import tempfile
from pathlib import Path

from toolkit.camera import Camera, Light, framed
from toolkit.mesh.catalog import get_mesh
from toolkit.rendering.bench import pass_breakdown, time_draws
from toolkit.rendering.gl import create_context
from toolkit.rendering.presets import preset_style
from toolkit.rendering.renderer import Renderer
from toolkit.rendering.style import Style, style_from_pairs

ROOT = Path(__file__).resolve().parents[1]


def base_shaders(commit: str, into: Path) -> Path:
    """`commit`'s shaders/ folder extracted under `into` (git archive: no worktree needed)."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit, "shaders"], check=True,
                             capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(into, filter="data")
    return into / "shaders"


def compare(renderers: dict[str, Renderer], mesh: str, style: Style, rounds: int) -> list[str]:
    """Markdown rows for one mesh: its frame and passes, base and head alternating."""
    gpus = {k: r.upload(get_mesh(mesh)) for k, r in renderers.items()}
    camera = framed(Camera(), gpus["head"].radius, style.frame_fill)
    images = {k: r.render(gpus[k], style, camera) for k, r in renderers.items()}
    differ = int((images["base"] != images["head"]).any(axis=2).sum())
    times: dict[str, dict[str, list[float]]] = {k: {} for k in renderers}
    for n in range(rounds):
        for k in ("base", "head") if n % 2 else ("head", "base"):
            draw = functools.partial(renderers[k].draw, gpus[k], style, camera)
            times[k].setdefault("frame", []).append(statistics.median(time_draws(renderers[k], draw, frames=6, warmup=0)))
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
    parser.add_argument("--preset", choices=("faithful", "ink"), default="ink")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="style parameter")
    args = parser.parse_args()
    style = style_from_pairs(args.set, preset_style(args.preset))
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], check=True,
                          capture_output=True, text=True).stdout.strip()
    if subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "shaders"], check=True,
                      capture_output=True, text=True).stdout.strip():
        head += " + uncommitted shaders/ changes"  # the table then names no commit that holds them
    with tempfile.TemporaryDirectory() as tmp:
        ctx = create_context()
        renderers = {"base": Renderer(ctx, 1024, 768, shader_dir=base_shaders(args.base, Path(tmp))),
                     "head": Renderer(ctx, 1024, 768)}
        options = " ".join([f"--preset {args.preset}", *(f"--set {pair}" for pair in args.set)])
        lines = [f"# Shaders side by side: {args.base} (base) against {head}'s checkout (head)", "",
                 f"`.venv/bin/python scripts/ab_shaders.py {args.base} {' '.join(args.meshes)} --rounds {args.rounds} "
                 f"{options}`: at 1024x768, framed as `toolkit.render` frames the style; ms are medians over rounds, the ratio is the median "
                 "of the rounds' head/base ratios.", "",
                 "| mesh | measure | base ms | head ms | head/base |", "|---|---|---:|---:|---:|"]
        for mesh in args.meshes:
            lines += compare(renderers, mesh, style, args.rounds)
    emit(lines, args.out)


def emit(lines: list[str], out: str | None) -> None:
    """Print a Markdown table's lines, and write them to `out` (atomically) when given."""
    text = "\n".join(lines) + "\n"
    print(text)
    if out:
        from toolkit.files import write_text_atomic

        write_text_atomic(Path(out), text)


if __name__ == "__main__":
    main()
