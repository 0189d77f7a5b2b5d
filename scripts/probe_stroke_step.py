"""Probe: what the ink preset's stroke tessellation step (paths.STEP_PX) costs and changes.
Per mesh and step, in one process: the stroke triangles, the frame (draw + finish, median of 6
frames a round, rounds interleaved across the steps), the pixels that move against the finest
step, and the tone metrics that judge the look (painting likeness, inside the references).
1024x768, framed as `toolkit.render` frames the preset. Prints a Markdown table; writes nothing.

Usage: .venv/bin/python scripts/probe_stroke_step.py [MESH ...]  (default: bunny bamboo
cartoon-airplane-855k; steps 0.5, 1 and 2 px)
"""

from __future__ import annotations

import statistics
import sys

import numpy as np

import toolkit.rendering.paths as paths
from toolkit.camera import Camera, Light, framed
from toolkit.evaluation.references import describe_tone, load_profile, score
from toolkit.mesh.catalog import get_mesh
from toolkit.rendering.bench import median_frame_ms
from toolkit.rendering.gl import create_context
from toolkit.rendering.presets import preset_style
from toolkit.rendering.renderer import Renderer, SceneObject

STEPS = (0.5, 1.0, 2.0)
ROUNDS = 4


def main(meshes: list[str]) -> None:
    renderer, profile, style, light = Renderer(create_context(), 1024, 768), load_profile(None), preset_style("ink"), Light()
    print("| mesh | step px | triangles | frame ms | x finest | pixels > 8 levels | pixels > 24 levels "
          "| painting likeness | inside references |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for mesh in meshes:
        gpu = renderer.upload(get_mesh(mesh))
        camera = framed(Camera(), gpu.radius, style.frame_fill)
        frames: dict[float, list[float]] = {step: [] for step in STEPS}
        for _ in range(ROUNDS):
            for step in STEPS:
                paths.STEP_PX = step
                frames[step].append(median_frame_ms(renderer, gpu, style, camera, light, frames=6, warmup=1))
        images, rows = {}, {}
        for step in STEPS:
            paths.STEP_PX = step
            images[step] = renderer.render(gpu, style, camera, light)
            triangles = len(renderer._stroke_vertices([SceneObject(gpu, style, np.eye(4))], camera, light, style)[1]) // 3
            rows[step] = (triangles, score(describe_tone(images[step])[0], profile))
        finest = statistics.median(frames[STEPS[0]])
        for step in STEPS:
            moved = np.abs(images[step].astype(np.int16) - images[STEPS[0]]).max(axis=2)
            triangles, tone = rows[step]
            ms = statistics.median(frames[step])
            print(f"| {mesh} | {step:g} | {triangles} | {ms:.1f} | {ms / finest:.3f} | {np.mean(moved > 8):.3%} | "
                  f"{np.mean(moved > 24):.3%} | {tone['painting_likeness']:.4f} | {tone['inside_references']:.0f} |")
        gpu.release()


if __name__ == "__main__":
    main(sys.argv[1:] or ["bunny", "bamboo", "cartoon-airplane-855k"])
