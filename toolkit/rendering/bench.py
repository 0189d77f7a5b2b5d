"""Frame-time benchmark: the render path exactly, GPU-synchronised, no readback in the loop."""

from __future__ import annotations

import statistics
import time

from toolkit.camera import Camera, Light
from toolkit.mesh.catalog import get_mesh
from toolkit.rendering.gl import create_context, renderer_info
from toolkit.rendering.renderer import GpuMesh, Renderer
from toolkit.rendering.style import Style


def time_frames(renderer: Renderer, gpu: GpuMesh, style: Style, camera: Camera, light: Light,
                *, frames: int, warmup: int) -> list[float]:
    """Per-frame wall times in ms of draw + glFinish, after `warmup` untimed frames."""
    for _ in range(warmup):
        renderer.draw(gpu, style, camera, light)
    renderer.finish()
    times = []
    for _ in range(frames):
        start = time.perf_counter()
        renderer.draw(gpu, style, camera, light)
        renderer.finish()
        times.append((time.perf_counter() - start) * 1e3)
    return times


def median_frame_ms(renderer: Renderer, gpu: GpuMesh, style: Style, camera: Camera, light: Light,
                    *, frames: int, warmup: int) -> float:
    """The reported frame time: median of `frames` GPU-synchronised frames after the warm-up."""
    return statistics.median(time_frames(renderer, gpu, style, camera, light, frames=frames, warmup=warmup))


def bench_meshes(names: list[str], style: Style, camera: Camera, light: Light,
                 width: int, height: int, *, frames: int = 60, warmup: int = 5,
                 texture_set: dict | None = None) -> list[dict]:
    """One row per mesh: vertex count and median frame time over `frames` frames."""
    ctx = create_context()
    renderer = Renderer(ctx, width, height, texture_set=texture_set)
    info = renderer_info(ctx)
    rows = []
    for name in names:
        mesh = get_mesh(name)
        gpu = renderer.upload(mesh)
        median = median_frame_ms(renderer, gpu, style, camera, light, frames=frames, warmup=warmup)
        rows.append({"mesh": mesh.name, "vertices": mesh.position_count, "faces": mesh.face_count,
                     "median_ms": median, "fps": 1e3 / median, "frames": frames,
                     "renderer": info["GL_RENDERER"]})
        gpu.release()
    return rows
