"""Simple animation: turntable, camera orbit path or moving light, exported as GIF or MP4
(imageio; MP4 through its ffmpeg plugin)."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np

from toolkit.camera import Camera, Light, rotation_y
from toolkit.errors import ToolkitError
from toolkit.files import atomic_path

MODES = ("turntable", "orbit", "light")


def frame_params(mode: str, n: int, camera: Camera, light: Light) -> Iterator[tuple[Camera, Light, np.ndarray]]:
    """Camera, light and model rotation for each of `n` frames of one full cycle."""
    if mode not in MODES:
        raise ToolkitError("--mode", f"{mode!r} not one of {', '.join(MODES)}")
    for i in range(n):
        t = i / n
        if mode == "turntable":
            yield camera, light, rotation_y(360.0 * t)
        elif mode == "orbit":  # a path: once round, rising and falling, moving in and out
            yield (replace(camera, yaw=camera.yaw + 360.0 * t, pitch=camera.pitch + 15.0 * math.sin(2 * math.pi * t),
                           distance=camera.distance * (1 + 0.15 * math.sin(4 * math.pi * t))), light, np.eye(4))
        else:
            p = (rotation_y(360.0 * t) @ [*light.position, 1.0])[:3]
            yield camera, Light(tuple(map(float, p))), np.eye(4)


def write_video(path: Path, frames: list[np.ndarray], fps: int) -> None:
    """GIF or MP4 by extension, written to a temporary name and renamed."""
    import imageio.v2 as imageio

    suffix = path.suffix.lower()
    if suffix not in {".gif", ".mp4"}:
        raise ToolkitError(str(path), "animation output must be .gif or .mp4")
    with atomic_path(path) as tmp:
        if suffix == ".gif":
            imageio.mimsave(tmp, frames, duration=1000 / fps, loop=0)
        else:
            imageio.mimsave(tmp, frames, fps=fps, macro_block_size=8, codec="libx264", quality=7)
