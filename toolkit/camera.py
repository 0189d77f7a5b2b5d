"""Orbit camera and point light for a mesh normalised to the unit box at the origin."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from toolkit.errors import ToolkitError

FOV_RANGE = (1.0, 170.0)
DISTANCE_RANGE = (0.06, 45.0)  # beyond the near plane, inside the far plane
VIEW_KEYS = frozenset({"yaw", "pitch", "distance", "fov"})  # what a view table or camera dict sets (near, far fixed)


@dataclass(frozen=True)
class Camera:
    """Orbit camera: yaw/pitch in degrees around the origin, distance in unit-box sizes, vertical fov.

    Every value is checked when the camera is made (one ToolkitError naming the key), so a NaN,
    an infinite distance or a 500-degree fov never reaches a render as a blank frame."""

    yaw: float = 30.0
    pitch: float = 15.0
    distance: float = 1.5
    fov: float = 45.0
    near: float = 0.05
    far: float = 50.0

    def __post_init__(self) -> None:
        for key in ("yaw", "pitch", "distance", "fov"):
            value = getattr(self, key)
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
                raise ToolkitError(f"view.{key}", f"expected a finite number, got {value!r}")
        if not FOV_RANGE[0] <= self.fov <= FOV_RANGE[1]:
            raise ToolkitError("view.fov", f"{self.fov:g} outside {FOV_RANGE[0]:g}..{FOV_RANGE[1]:g} degrees")
        if not DISTANCE_RANGE[0] <= self.distance <= DISTANCE_RANGE[1]:
            raise ToolkitError("view.distance", f"{self.distance:g} outside {DISTANCE_RANGE[0]:g}..{DISTANCE_RANGE[1]:g} "
                               "unit-box sizes")

    def eye(self) -> np.ndarray:
        y, p = math.radians(self.yaw), math.radians(self.pitch)
        return self.distance * np.array([math.cos(p) * math.sin(y), math.sin(p), math.cos(p) * math.cos(y)])

    def view(self) -> np.ndarray:
        """World-to-view matrix (right-handed, looking at the origin): made once per camera (a
        frame asks five times; on a GPU a frame's host work is its cost), a copy each call."""
        return self._view.copy()

    @cached_property
    def _view(self) -> np.ndarray:
        eye = self.eye()
        forward = -eye / np.linalg.norm(eye)
        up = np.array([0.0, 1.0, 0.0])
        if abs(forward @ up) > 0.999:
            up = np.array([0.0, 0.0, -1.0])
        side = np.cross(forward, up)
        side /= np.linalg.norm(side)
        true_up = np.cross(side, forward)
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = side, true_up, -forward
        m[:3, 3] = -m[:3, :3] @ eye
        return m

    def ray_matrix(self, aspect: float) -> np.ndarray:
        """Inverse of projection x (view without translation): NDC -> world ray direction
        (the skybox and the screen-space passes' paper lookup)."""
        rotation = self.view()
        rotation[:3, 3] = 0.0
        return np.linalg.inv(self.projection(aspect) @ rotation)

    def pixel_angle(self, height: int) -> float:
        """The angle one pixel subtends at the centre of a `height`-pixel image: 2 tan(fov/2) / height."""
        return 2 * math.tan(math.radians(self.fov) / 2) / height

    def projection(self, aspect: float) -> np.ndarray:
        f = 1.0 / math.tan(math.radians(self.fov) / 2)
        n, fa = self.near, self.far
        m = np.zeros((4, 4))
        m[0, 0], m[1, 1] = f / aspect, f
        m[2, 2], m[2, 3] = (fa + n) / (n - fa), 2 * fa * n / (n - fa)
        m[3, 2] = -1.0
        return m


UNIT_RADIUS = math.sqrt(3) / 2  # bounds any mesh normalised to the unit box, whatever its turn


def framed(camera: Camera, radius: float, fill: float) -> Camera:
    """The camera moved along its orbit so a sphere of `radius` about the origin fills `fill` of
    the frame height (composition that leaves paper empty and never crops the object); the
    camera itself for `fill` 0 (a style's frame_fill 0: the view's own distance)."""
    if fill <= 0:
        return camera
    distance = radius / (fill * math.tan(math.radians(camera.fov) / 2))
    distance = min(max(distance, DISTANCE_RANGE[0]), DISTANCE_RANGE[1])
    return Camera(camera.yaw, camera.pitch, distance, camera.fov, camera.near, camera.far)


def framed_view(camera: Camera, points: np.ndarray, fill: float, aspect: float, what: str = "the scene") -> Camera:
    """The camera moved along its orbit so world `points` (N, 3), seen from its direction, span
    `fill` of the frame height (and at most `fill` of its width): a scene framed as it is seen,
    where the sphere about the origin that holds it is far larger than its view (bisection on
    the distance: the projected extent shrinks as the camera backs away). A warning naming
    `what` where even the farthest view cannot hold them (the frame came out blank, unexplained)."""
    def extent(distance: float) -> float:
        cam = Camera(camera.yaw, camera.pitch, distance, camera.fov, camera.near, camera.far)
        clip = np.c_[points, np.ones(len(points))] @ (cam.projection(aspect) @ cam.view()).T
        if np.any(clip[:, 3] <= camera.near):
            return math.inf
        ndc = np.abs(clip[:, :2] / clip[:, 3:4])
        return float(max(ndc[:, 1].max(), ndc[:, 0].max()))
    lo, hi = DISTANCE_RANGE
    if extent(hi) > fill:  # the bisection would end at the farthest view, which cannot hold them either
        warnings.warn(f"{what}: does not fit the frame even from the farthest view ({hi:g} unit-box sizes away): "
                      "parts of it lie outside, or it surrounds the camera (see its positions and scales)", stacklevel=2)
    for _ in range(40):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if extent(mid) > fill else (lo, mid)
    return Camera(camera.yaw, camera.pitch, hi, camera.fov, camera.near, camera.far)


def px_per_unit(height: int = 768, distance: float = Camera.distance, fov: float = Camera.fov) -> float:
    """Screen pixels per world unit at the orbit centre (the default view unless given)."""
    return height / (2 * distance * math.tan(math.radians(fov) / 2))


@dataclass(frozen=True)
class Light:
    """Point light position in world space (listing 8 uses lightPos - position)."""

    position: tuple[float, float, float] = (-1.0, 1.5, 2.0)

    def __post_init__(self) -> None:
        p = self.position
        if (not isinstance(p, (tuple, list)) or len(p) != 3
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in p)):
            raise ToolkitError("light.position", f"expected three finite numbers x,y,z, got {p!r}")


def rotation_y(degrees: float) -> np.ndarray:
    """Model matrix turning the mesh about the vertical axis (the dissertation's 'r' key)."""
    a = math.radians(degrees)
    m = np.eye(4)
    m[0, 0], m[0, 2], m[2, 0], m[2, 2] = math.cos(a), math.sin(a), -math.sin(a), math.cos(a)
    return m
