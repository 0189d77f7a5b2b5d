"""Scenes: several meshes in one image with per-object style and placement (objective 1.2),
read from a TOML file:

    preset = "ink"            # optional: the scene's base style (else the caller's)
    [effects]                 # scene-wide switches (depth pre-pass, screen-space passes)
    depth_prepass = true
    [[object]]
    mesh = "bunny"
    position = [0.0, 0.0, 0.0]
    yaw = 20.0
    scale = 1.0
    style = { cel_shader = false }
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.camera import rotation_y
from toolkit.errors import ToolkitError
from toolkit.rendering.presets import preset_style
from toolkit.rendering.style import FRAME_KEYS, Style, style_from_dict


@dataclass(frozen=True)
class Placement:
    """One object of a scene before upload: mesh name, model matrix and style."""

    mesh: str
    model: np.ndarray
    style: Style


def model_matrix(position: tuple[float, float, float] = (0, 0, 0), yaw: float = 0.0, scale: float = 1.0) -> np.ndarray:
    """Translation x rotation about y x uniform scale (uniform, so normals stay valid)."""
    if scale <= 0:
        raise ToolkitError("scale", f"must be > 0, got {scale}")
    m = rotation_y(yaw) @ np.diag([scale, scale, scale, 1.0])
    m[:3, 3] = position
    return m


def load_scene(path: str | Path, base: Style | None = None, table: dict | None = None) -> tuple[list[Placement], Style]:
    """Objects and the scene-wide effects style; errors name the file and the key. `table` is
    the file's content when it was read elsewhere (a cluster worker is sent it, not the path)."""
    from toolkit.files import read_toml

    path = Path(path)
    data = read_toml(path, "scene") if table is None else table
    unknown = set(data) - {"object", "effects", "preset"}
    if unknown:
        raise ToolkitError(f"{path}: {sorted(unknown)[0]}", "unknown key (known: object, effects, preset)")
    if "preset" in data:  # the scene's own preset is its base; its effects and objects refine it
        try:
            base = preset_style(data["preset"]) if isinstance(data["preset"], str) else None
        except ToolkitError as exc:
            raise ToolkitError(f"{path}: preset", exc.problem) from None
        if base is None:
            raise ToolkitError(f"{path}: preset", f"expected a preset name, got {data['preset']!r}")
    base = base or Style()
    effects = _style(base, _table(data.get("effects", {}), f"{path}: effects"), f"{path}: effects")
    placed = data.get("object", [])
    if not isinstance(placed, list):
        raise ToolkitError(f"{path}: object", f"expected [[object]] tables, got {placed!r}")
    objects = []
    for i, obj in enumerate(placed):
        where = f"{path}: object[{i}]"
        obj = _table(obj, where)
        bad = set(obj) - {"mesh", "position", "yaw", "scale", "style"}
        if bad:
            raise ToolkitError(f"{where}.{sorted(bad)[0]}", "unknown key (known: mesh, position, yaw, scale, style)")
        if "mesh" not in obj:
            raise ToolkitError(where, "needs a mesh")
        if not isinstance(obj["mesh"], str):
            raise ToolkitError(f"{where}.mesh", f"expected a catalogue name or path, got {obj['mesh']!r}")
        if table is None:  # read here: its mesh files are here too (a cluster worker gets the meshes sent)
            _check_mesh(obj["mesh"], f"{where}.mesh")
        style = _style(effects, _table(obj.get("style", {}), f"{where}.style"), f"{where}.style")
        _check_frame_keys(style, effects, f"{where}.style")
        position = obj.get("position", [0.0, 0.0, 0.0])
        if not (isinstance(position, list) and len(position) == 3 and all(_finite(x) for x in position)):
            raise ToolkitError(f"{where}.position", f"expected [x, y, z], three finite numbers, got {position!r}")
        for key, default in (("yaw", 0.0), ("scale", 1.0)):
            if not _finite(obj.get(key, default)):
                raise ToolkitError(f"{where}.{key}", f"expected a finite number, got {obj[key]!r}")
        try:
            model = model_matrix(tuple(map(float, position)), float(obj.get("yaw", 0.0)), float(obj.get("scale", 1.0)))
        except ToolkitError as exc:
            raise ToolkitError(f"{where}.{exc.where}", exc.problem) from None
        objects.append(Placement(obj["mesh"], model, style))
    if not objects:
        raise ToolkitError(str(path), "a scene needs at least one [[object]]")
    return objects, effects


def _check_frame_keys(style: Style, effects: Style, where: str) -> None:
    """Refuse an object's own value of a key the frame alone reads (style.FRAME_KEYS): it would
    have no effect, or (paper_space) leave the object without paper."""
    for key in FRAME_KEYS:
        mine, frame = getattr(style, key), getattr(effects, key)
        if mine != frame:
            raise ToolkitError(f"{where}.{key}", f"{mine!r} in a scene of {frame!r} {key.replace('_', ' ')}: the "
                               f"screen-space passes run once for the frame; set {key} in [effects]")


def placed_extremes(gpus_and_models: list[tuple[object, np.ndarray]]) -> np.ndarray:
    """(N, 3) world points whose projection bounds every placed object's (their hulls' vertices)."""
    return np.concatenate([(gpu.extremes @ np.asarray(model).T)[:, :3] for gpu, model in gpus_and_models])


def framing_radius(models: list[np.ndarray], radii: list[float]) -> float:
    """Radius about the origin of a sphere holding every placed object, each given by its model
    matrix and its own radius about its origin (frame_fill's; whatever the turn, nothing leaves it)."""
    return max(float(np.linalg.norm(m[:3, 3]) + np.linalg.norm(m[:3, 0]) * r) for m, r in zip(models, radii))


def is_scene(name: str) -> bool:
    """Whether a mesh argument names a scene file rather than a mesh."""
    return name.lower().endswith(".toml")


def _table(value: Any, where: str) -> dict:
    """`value` when it is a TOML table, else the error naming where it should have been one."""
    if not isinstance(value, dict):
        raise ToolkitError(where, f"expected a table, got {value!r}")
    return value


def _check_mesh(name: str, where: str) -> None:
    """A placed mesh is a catalogue name or an existing mesh file, never another scene."""
    from toolkit.mesh.catalog import ENTRIES

    if is_scene(name):
        raise ToolkitError(where, f"{name!r} is a scene: a scene places meshes, not scenes")
    if name not in ENTRIES and not Path(name).is_file():
        raise ToolkitError(where, f"{name!r} is no catalogue mesh and no mesh file (paths are relative to the folder "
                           f"the command runs in: {Path.cwd()})")


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _style(base: Style, table: dict[str, Any], where: str) -> Style:
    merged = {**{k: getattr(base, k) for k in vars(base)}, **table}
    try:
        return style_from_dict(merged, where)
    except ToolkitError as exc:
        raise ToolkitError(f"{where}.{exc.where.split('.')[-1]}", exc.problem) from None
