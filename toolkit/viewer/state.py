"""What the interactive viewer changes, without a window: camera, light and mesh rotation under
the dissertation's keys (section 3.3), and the current settings as a --set line or TOML."""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from toolkit.camera import Camera, Light, rotation_y
from toolkit.rendering.style import Style

STEP_DEG = 5.0        # w/a/s/d camera step
LIGHT_STEP_DEG = 15.0  # l moves the light this far round the vertical axis
SPIN_STEP_DEG = 15.0   # r turns the mesh this far
WHEEL_FACTOR = 0.9     # one wheel notch forward brings the camera 10% closer


@dataclass
class ViewState:
    """Mutable viewer state; `reset` restores what R resets in the dissertation."""

    style: Style = field(default_factory=Style)
    camera: Camera = field(default_factory=Camera)
    light: Light = field(default_factory=Light)
    model_yaw: float = 0.0

    def __post_init__(self) -> None:
        self._initial = (self.camera, self.light, self.model_yaw)

    def key(self, char: str) -> bool:
        """Apply one key; True when it changed the view. w up, a down, s left, d right (as the
        dissertation lists them), l light, r rotate mesh, R reset."""
        cam = self.camera
        moves = {"w": (0.0, STEP_DEG), "a": (0.0, -STEP_DEG), "s": (-STEP_DEG, 0.0), "d": (STEP_DEG, 0.0)}
        if char in moves:
            dyaw, dpitch = moves[char]
            self.camera = replace(cam, yaw=cam.yaw + dyaw, pitch=float(np.clip(cam.pitch + dpitch, -89, 89)))
        elif char == "l":
            p = rotation_y(LIGHT_STEP_DEG) @ [*self.light.position, 1.0]
            self.light = Light(tuple(float(x) for x in p[:3]))
        elif char == "r":
            self.model_yaw = (self.model_yaw + SPIN_STEP_DEG) % 360.0
        elif char == "R":
            self.camera, self.light, self.model_yaw = self._initial
        else:
            return False
        return True

    def wheel(self, notches: float) -> None:
        """Mouse wheel: forward (positive) moves the camera closer."""
        self.camera = replace(self.camera, distance=float(np.clip(self.camera.distance * WHEEL_FACTOR ** notches, 0.3, 20)))

    def drag(self, dx: float, dy: float) -> None:
        """Mouse orbit: 0.4 degrees per pixel."""
        cam = self.camera
        self.camera = replace(cam, yaw=cam.yaw - 0.4 * dx, pitch=float(np.clip(cam.pitch + 0.4 * dy, -89, 89)))

    def model(self) -> np.ndarray:
        return rotation_y(self.model_yaw)

    def changed_style(self) -> dict:
        """Style values that differ from the defaults (the faithful preset, which the command
        line and snippet name, so they replay whatever the default preset is)."""
        default = Style()
        return {f.name: getattr(self.style, f.name) for f in fields(Style)
                if getattr(self.style, f.name) != getattr(default, f.name)}

    def set_line(self) -> str:
        """The current view as `sumie render` arguments."""
        c = self.camera
        parts = [f"--yaw {c.yaw:g} --pitch {c.pitch:g} --distance {c.distance:g} --fov {c.fov:g}",
                 "--light " + ",".join(f"{x:g}" for x in self.light.position), "--preset faithful"]
        parts += [f"--set {k}={_text(v)}" for k, v in self.changed_style().items()]
        return " ".join(parts)

    def toml(self) -> str:
        """The current view as a snippet an experiment config accepts."""
        c = self.camera
        lines = ['preset = "faithful"', "", "[style]"] + [f"{k} = {_toml(v)}" for k, v in self.changed_style().items()]
        lines += ["", "[[views]]", f"yaw = {c.yaw:g}", f"pitch = {c.pitch:g}", f"distance = {c.distance:g}",
                  f"fov = {c.fov:g}", "", "[light]", "position = [" + ", ".join(f"{x:g}" for x in self.light.position) + "]"]
        if self.model_yaw:
            lines.append(f"# the mesh was turned {self.model_yaw:g} degrees (r key); configs turn the camera instead")
        return "\n".join(lines) + "\n"


def _text(value) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)


def _toml(value) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)
