"""Simple animation: turntable, camera orbit path or moving light, exported as GIF or MP4
(imageio; MP4 through its ffmpeg plugin)."""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Iterator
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


GIF_MEMORY_SHARE = 0.5  # of physical memory that a GIF's frames may hold while it is encoded


GIF_MAX_FPS = 50  # a GIF's delays are whole 1/100 s, and viewers slow 1/100 s (or none) to 1/10 s


def check_frames(path: Path, frames: int, width: int, height: int, fps: int) -> None:
    """Refuse, before any frame is drawn, a GIF faster than GIF_MAX_FPS (60 fps was stored as
    1/100 s a frame, which browsers play at 10 fps) or whose frames cannot fit in memory: its
    encoder takes them all at once (imageio stacks the list into one array beside it, two
    copies). An MP4's frames are streamed to the encoder, any number of them in constant memory,
    but H.264's 4:2:0 colour halves both sides: an odd one would be resized (imageio's own
    warning line)."""
    if path.suffix.lower() == ".mp4" and (width % 2 or height % 2):
        raise ToolkitError("--width/--height", f"an MP4 (H.264, 4:2:0 colour) needs even sides, got {width}x{height}")
    if path.suffix.lower() != ".gif":
        return
    if fps > GIF_MAX_FPS:
        raise ToolkitError("--fps", f"a GIF plays at most {GIF_MAX_FPS} fps (its frame delays are whole 1/100 s, "
                           f"and viewers slow shorter ones to 1/10 s), got {fps}: use .mp4 for more")
    if not hasattr(os, "sysconf"):
        return
    per_frame = 2 * width * height * 3
    allowed = int(GIF_MEMORY_SHARE * os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")) // per_frame
    if frames > allowed:
        raise ToolkitError("--frames", f"a GIF of {frames:,} frames at {width}x{height} holds "
                           f"{frames * per_frame / 2**30:.1f} GiB while it is encoded: at most {allowed:,} frames "
                           "at this size here (an .mp4 streams its frames)")


def write_video(path: Path, frames: Iterable[np.ndarray], fps: int) -> int:
    """GIF or MP4 by extension, written to a temporary name and renamed; the number of frames.
    MP4 frames go to the encoder as they come; a GIF's are gathered first (check_frames)."""
    import imageio.v2 as imageio

    suffix = path.suffix.lower()
    if suffix not in {".gif", ".mp4"}:
        raise ToolkitError(str(path), "animation output must be .gif or .mp4")
    with atomic_path(path) as tmp:
        if suffix == ".gif":
            frames = list(frames)
            # Whole 1/100 s, rounded (Pillow floors: 30 fps's 33.3 ms would be 30 ms, 33 fps)
            imageio.mimsave(tmp, frames, duration=10 * round(100 / fps), loop=0)
            return len(frames)
        count = 0
        # Blocks of 2: an even-sided frame (check_frames) is encoded at its own size, never resized.
        with imageio.get_writer(tmp, fps=fps, macro_block_size=2, codec="libx264", quality=7) as writer:
            for frame in frames:
                writer.append_data(frame)
                count += 1
        return count
