"""Frame-time benchmark: the render path exactly, GPU-synchronised, no readback in the loop."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

from toolkit.camera import Camera, Light
from toolkit.mesh.catalog import get_mesh
from toolkit.rendering.gl import create_context, renderer_info
from toolkit.rendering.passes import PassTimer
from toolkit.rendering.renderer import GpuMesh, Renderer, SceneObject
from toolkit.rendering.style import Style


def time_draws(renderer: Renderer, draw: Callable[[], None], *, frames: int, warmup: int) -> list[float]:
    """Per-frame wall times in ms of `draw()` + glFinish, after `warmup` untimed frames."""
    for _ in range(warmup):
        draw()
    renderer.finish()
    times = []
    for _ in range(frames):
        start = time.perf_counter()
        draw()
        renderer.finish()
        times.append((time.perf_counter() - start) * 1e3)
    return times


def median_frame_ms(renderer: Renderer, gpu: GpuMesh, style: Style, camera: Camera, light: Light,
                    *, frames: int, warmup: int) -> float:
    """The reported frame time: median of `frames` GPU-synchronised frames after the warm-up."""
    return statistics.median(time_draws(renderer, lambda: renderer.draw(gpu, style, camera, light),
                                        frames=frames, warmup=warmup))


def median_scene_ms(renderer: Renderer, objects: list[SceneObject], camera: Camera, light: Light, effects: Style,
                    *, frames: int, warmup: int) -> float:
    """The same for a scene: median frame time of drawing all its objects."""
    return statistics.median(time_draws(renderer, lambda: renderer.draw_scene(objects, camera, light, effects),
                                        frames=frames, warmup=warmup))


def pass_breakdown(renderer: Renderer, gpu: GpuMesh, style: Style, camera: Camera, light: Light, *,
                   frames: int) -> tuple[dict[str, float], str]:
    """Median ms of each pass over `frames` frames, and how they were measured (timer queries
    or glFinish brackets). Timed separately from the frame time: the brackets add syncs."""
    renderer.timer = PassTimer(renderer.ctx)
    try:
        for _ in range(frames):
            renderer.draw(gpu, style, camera, light)
        renderer.finish()
        return renderer.timer.medians(), renderer.timer.method
    finally:
        renderer.timer = None


def bench_meshes(names: list[str], style: Style, camera: Camera, light: Light,
                 width: int, height: int, *, frames: int = 60, warmup: int = 5,
                 texture_set: dict | None = None, passes: bool = False, seed: int = 0) -> list[dict]:
    """One row per mesh: vertex count and median frame time over `frames` frames (and, with
    `passes`, the median time of each pass); `seed`: the paper's and brushes'."""
    ctx = create_context()
    renderer = Renderer(ctx, width, height, texture_set=texture_set, seed=seed)
    info = renderer_info(ctx)
    rows = []
    for name in names:
        mesh = get_mesh(name)
        gpu = renderer.upload(mesh)
        median = median_frame_ms(renderer, gpu, style, camera, light, frames=frames, warmup=warmup)
        rows.append({"mesh": mesh.name, "vertices": mesh.position_count, "faces": mesh.face_count,
                     "median_ms": median, "fps": 1e3 / median, "frames": frames,
                     "renderer": info["GL_RENDERER"], "width": width, "height": height})
        if passes:
            rows[-1]["passes"], rows[-1]["pass_method"] = pass_breakdown(renderer, gpu, style, camera, light,
                                                                         frames=frames)
        gpu.release()
    return rows
