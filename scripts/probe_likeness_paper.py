"""Probe: which seeded part moves the ink preset's painting likeness between seeds? The seed draws
the paper and its stains, the brushes and the strokes' jitter; here the paper and stains of one
seed are rendered with everything else of another (a texture override), so each pair of rows
separates the two. Prints a Markdown table; writes nothing.

Usage: .venv/bin/python scripts/probe_likeness_paper.py [MESH ...]  (default: bunny cow; seeds 2 and 3,
the extremes of results/ink_look_seeds)
"""

from __future__ import annotations

import sys

from toolkit.camera import Camera, Light, framed
from toolkit.evaluation.references import describe_tone, load_profile, score
from toolkit.mesh import textures
from toolkit.mesh.catalog import get_mesh
from toolkit.rendering.gl import create_context
from toolkit.rendering.presets import preset_style
from toolkit.rendering.renderer import Renderer

SEEDS = (2, 3)


def main(meshes: list[str]) -> None:
    ctx, profile, style = create_context(), load_profile(None), preset_style("ink")
    print("| mesh | seed | paper and stains of seed | painting likeness | style distance | inside the references |")
    print("|---|---:|---:|---:|---:|---:|")
    for mesh in meshes:
        for seed in SEEDS:
            for paper_seed in SEEDS:
                overrides = {name: textures.built(name, paper_seed) for name in ("paper", "stains")}
                renderer = Renderer(ctx, 1024, 768, texture_set=overrides, seed=seed)
                gpu = renderer.upload(get_mesh(mesh))
                image = renderer.render(gpu, style, framed(Camera(), gpu.radius, style.frame_fill), Light())
                row = score(describe_tone(image)[0], profile)
                print(f"| {mesh} | {seed} | {paper_seed} | {row['painting_likeness']:.3f} | "
                      f"{row['likeness_distance']:.3f} | {row['inside_references']:.0f} |")
                gpu.release()
                renderer.release()


if __name__ == "__main__":
    main(sys.argv[1:] or ["bunny", "cow"])
