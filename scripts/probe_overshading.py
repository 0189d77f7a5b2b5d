"""What a fetch in the colour pass costs on a dense mesh against a coarse one that covers the same
pixels: llvmpipe shades small triangles' partly covered pixel blocks whole, so per-pixel work in
sumie.frag costs more per visible pixel the smaller the triangles. (Moving the surface paper to
ink.frag, a full-screen pass that shades each pixel once, was tried and cost as much there:
results/README.md, "What changed this round", the sixteenth part.)

Per mesh (the ink preset at the shared view, `Camera()`, 1024x768, one process, the variants'
rounds interleaved): the colour pass's median ms with the shipped sumie.frag and with the surface
paper's three triplanar fetches replaced by a constant (a temporary copy of shaders/), and the
fragments that passed the depth test against the object's visible pixels (overdraw).

Usage: .venv/bin/python scripts/probe_overshading.py [MESH ...] [--rounds 6] [--out FILE.md]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import tempfile
from pathlib import Path

import numpy as np

from ab_shaders import emit
from toolkit.camera import Camera, Light
from toolkit.mesh.catalog import get_mesh
from toolkit.rendering.bench import pass_breakdown
from toolkit.rendering.gl import create_context
from toolkit.rendering.presets import preset_style
from toolkit.rendering.renderer import SHADER_DIR, Renderer

COLOUR = "colour (sumie.frag)"
TRIPLANAR = "gbuffer_depth = vec4(-v_view_pos.z, paper_and_stain(), 1.0);"


def without_paper(into: Path) -> Path:
    """A copy of shaders/ whose sumie.frag writes a constant where it fetched the surface paper."""
    folder = Path(shutil.copytree(SHADER_DIR, into / "shaders"))
    frag = folder / "sumie.frag"
    text = frag.read_text()
    assert TRIPLANAR in text, "sumie.frag no longer writes the surface paper as this probe expects"
    frag.write_text(text.replace(TRIPLANAR, "gbuffer_depth = vec4(-v_view_pos.z, 0.5, 0.5, 1.0);"))
    return folder


def fragments(renderer: Renderer, gpu, style) -> tuple[int, int]:
    """(fragments passing the colour pass's depth test, the object's visible pixels)."""
    query = renderer.ctx.query(samples=True)
    real = renderer._colour_pass

    def counted(*args):
        with query:
            real(*args)

    renderer._colour_pass = counted
    try:
        renderer.render(gpu, style, Camera())
    finally:
        renderer._colour_pass = real
    depth = np.frombuffer(renderer.depth.read(), np.float32)
    return query.samples, int((depth < 1.0).sum())


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("meshes", nargs="*", default=["bunny", "bunny-2503"])
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--out", help="also write the table to this Markdown file")
    args = parser.parse_args()
    style = preset_style("ink")
    lines = ["# The colour pass's surface paper on a dense and a coarse mesh "
             f"(`.venv/bin/python scripts/probe_overshading.py {' '.join(args.meshes)} --rounds {args.rounds}`)", "",
             "The ink preset at `Camera()`, 1024x768; ms: medians over rounds of the colour pass "
             "(`sumie bench --passes`' glFinish brackets, median of 4 frames a round).", "",
             "| mesh | faces | colour pass ms | without the surface paper ms | the paper's 3 fetches ms | "
             "per 1000 visible pixels, us | fragments / visible pixels |", "|---|---:|---:|---:|---:|---:|---:|"]
    with tempfile.TemporaryDirectory() as tmp:
        ctx = create_context()
        renderers = {"shipped": Renderer(ctx, 1024, 768), "no paper": Renderer(ctx, 1024, 768, shader_dir=without_paper(Path(tmp)))}
        for name in args.meshes:
            mesh = get_mesh(name)
            gpus = {k: r.upload(mesh) for k, r in renderers.items()}
            times: dict[str, list[float]] = {k: [] for k in renderers}
            for n in range(args.rounds):
                for k in sorted(renderers, reverse=bool(n % 2)):
                    times[k].append(pass_breakdown(renderers[k], gpus[k], style, Camera(), Light(), frames=4)[0][COLOUR])
            passed, visible = fragments(renderers["shipped"], gpus["shipped"], style)
            shipped, bare = statistics.median(times["shipped"]), statistics.median(times["no paper"])
            lines.append(f"| {name} | {mesh.face_count} | {shipped:.2f} | {bare:.2f} | {shipped - bare:.2f} | "
                         f"{1e6 * (shipped - bare) / visible:.1f} | {passed / visible:.3f} |")  # ms per pixel -> us per 1000
            for gpu in gpus.values():
                gpu.release()
        for renderer in renderers.values():
            renderer.release()
    emit(lines, args.out)


if __name__ == "__main__":
    main()
