"""Exact screen-space motion between two views of a static scene, from depth and the cameras.

A renderer knows its geometry, so temporal metrics need no optical flow: unproject each pixel
with its linear depth, project it with the next camera, and keep it where the next depth buffer
agrees (the point is still visible).
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.camera import Camera


def pixel_flow(depth0: np.ndarray, depth1: np.ndarray, cam0: Camera, cam1: Camera, *,
               rel_tolerance: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """(flow (H, W, 2) in (row, col) pixels from frame 0 to 1, valid (H, W) bool).

    depth arrays are linear view depth (inf off the object), top row first.
    """
    h, w = depth0.shape
    rows, cols = np.mgrid[0:h, 0:w].astype(np.float64)
    t0 = math.tan(math.radians(cam0.fov) / 2)
    x = ((cols + 0.5) / w * 2 - 1) * t0 * w / h
    y = (1 - (rows + 0.5) / h * 2) * t0
    finite = np.isfinite(depth0)
    d = np.where(finite, depth0, 0.0)
    p_view = np.stack([x * d, y * d, -d, np.ones_like(d)], -1)
    world = p_view @ np.linalg.inv(cam0.view()).T
    v1 = world @ cam1.view().T
    clip = v1 @ cam1.projection(w / h).T
    ndc = clip[..., :3] / np.where(np.abs(clip[..., 3:4]) > 1e-12, clip[..., 3:4], 1e-12)
    col1 = (ndc[..., 0] + 1) / 2 * w - 0.5
    row1 = (1 - ndc[..., 1]) / 2 * h - 0.5
    r, c = np.rint(row1).astype(int), np.rint(col1).astype(int)
    inside = finite & (r >= 0) & (r < h) & (c >= 0) & (c < w)
    target = np.full((h, w), np.inf)
    target[inside] = depth1[r[inside], c[inside]]
    valid = inside & (np.abs(target - (-v1[..., 2])) <= rel_tolerance * np.abs(v1[..., 2]))
    return np.stack([row1 - rows, col1 - cols], -1), valid
