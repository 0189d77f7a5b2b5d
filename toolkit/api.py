"""The short path: render, preprocess, evaluate and run in one call each, on the objects users hold.

``toolkit.renderer("bunny").image`` is a (768, 1024, 3) uint8 array; the long path (a `Renderer`
for many frames) is the same implementation, so both give the same pixels.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.camera import VIEW_KEYS, Camera, Light, framed
from toolkit.errors import ToolkitError
from toolkit.mesh.core import Mesh, make_mesh, normalise
from toolkit.mesh.textures import check_seed
from toolkit.rendering.presets import DEFAULT as DEFAULT_PRESET
from toolkit.rendering.style import Style, style_from_dict

_RENDERERS: dict[tuple[int, int, int], Any] = {}  # one headless renderer per size and seed, reused


@dataclass(frozen=True)
class RenderResult:
    """A rendered frame. `image` (H, W, 3) uint8 RGB, top row first; shows itself in Jupyter."""

    image: np.ndarray
    mesh: Mesh
    style: Style
    camera: Camera

    def __array__(self, dtype=None, copy=None) -> np.ndarray:
        return self.image if dtype is None else self.image.astype(dtype)

    def _repr_png_(self) -> bytes:
        import cv2

        ok, data = cv2.imencode(".png", np.ascontiguousarray(self.image[..., ::-1]))
        return data.tobytes()


def as_mesh(mesh: Any) -> Mesh:
    """A toolkit Mesh from what a user holds.

    Parameters
    ----------
    mesh : str, Path, Mesh, trimesh.Trimesh or Scene, open3d.geometry.TriangleMesh or (vertices, faces)
        A catalogue name or a mesh file; a toolkit Mesh (returned as is); a trimesh or open3d
        mesh (its vertex normals are kept), or a trimesh Scene (its meshes placed as one); or
        arrays, vertices (N, 3) float and faces (M, 3) int.

    Returns
    -------
    Mesh
        Normalised to the unit box at the origin, as every loaded mesh is.
    """
    from toolkit.mesh.catalog import get_mesh

    if isinstance(mesh, Mesh):
        return mesh
    if isinstance(mesh, (str, Path)):
        return get_mesh(str(mesh))
    if isinstance(mesh, tuple) and len(mesh) == 2:
        return normalise(make_mesh("arrays", mesh[0], mesh[1], where="(vertices, faces)"))
    module = type(mesh).__module__
    if module.startswith("trimesh") and type(mesh).__name__ == "Scene":  # what trimesh.load gives a glTF
        mesh = mesh.to_geometry()  # its meshes placed by the scene graph, as one
    if module.startswith("trimesh") and hasattr(mesh, "faces"):
        return normalise(make_mesh("trimesh", np.asarray(mesh.vertices), np.asarray(mesh.faces),
                                   normals=np.asarray(mesh.vertex_normals), where="trimesh.Trimesh"))
    if module.startswith("open3d") and hasattr(mesh, "triangles"):
        normals = np.asarray(mesh.vertex_normals) if mesh.has_vertex_normals() else None
        return normalise(make_mesh("open3d", np.asarray(mesh.vertices), np.asarray(mesh.triangles),
                                   normals=normals, where="open3d TriangleMesh"))
    raise ToolkitError("mesh", f"cannot use a {type(mesh).__name__} (give a catalogue name, a path, a trimesh or "
                       "open3d mesh, or (vertices, faces) arrays)")


def _style(style: Style | dict | None, preset: str) -> Style:
    """A Style as given, else the preset refined by the dict's keys (each checked)."""
    from toolkit.rendering.presets import preset_style

    if isinstance(style, Style):
        return style
    if style is not None and not isinstance(style, dict):
        raise ToolkitError("style", f"expected a Style or a dict of style keys, got {style!r} "
                           "(a preset is named by preset=...)")
    table = dict(style or {})
    style_from_dict(table)  # one error naming an unknown or bad key
    return preset_style(preset, **table)


def _camera(camera: Camera | dict | None) -> Camera:
    if camera is None:
        return Camera()
    if isinstance(camera, Camera):
        return camera
    if not isinstance(camera, dict):
        raise ToolkitError("camera", f"expected a Camera or a dict of {', '.join(sorted(VIEW_KEYS))}; got {camera!r}")
    unknown = sorted(set(camera) - VIEW_KEYS)
    if unknown:
        raise ToolkitError(f"camera.{unknown[0]}", f"unknown camera key (known: {', '.join(sorted(VIEW_KEYS))})")
    return Camera(**camera)


def _pixels(image: Any) -> np.ndarray:
    """An array image as uint8 grey or RGB: RGBA over white paper (as an image file's is read),
    uint16 cut to its high byte (as a file's is), floats taken in [0, 1]; empty, NaN or other
    shapes refused."""
    from toolkit.images import over_white

    pixels = np.asarray(image)
    if not (pixels.ndim == 2 or (pixels.ndim == 3 and pixels.shape[2] in (3, 4))):
        raise ToolkitError("image", f"expected (H, W), (H, W, 3) or (H, W, 4) pixels, got shape {pixels.shape}")
    if pixels.size == 0:
        raise ToolkitError("image", f"empty ({pixels.shape[1]}x{pixels.shape[0]} pixels)")
    pixels = _uint8(pixels)
    return over_white(pixels) if pixels.ndim == 3 and pixels.shape[2] == 4 else pixels


def _uint8(pixels: np.ndarray) -> np.ndarray:
    """uint8 pixels of any channel count from uint8, uint16 or float in [0, 1]."""
    from toolkit.images import high_byte

    if pixels.dtype == np.uint8:
        return pixels
    if pixels.dtype == np.uint16:
        return high_byte(pixels)
    if pixels.dtype.kind != "f":
        raise ToolkitError("image", f"expected uint8, uint16 or float pixels, got {pixels.dtype}")
    if not np.isfinite(pixels).all():
        raise ToolkitError("image", "pixels are NaN or infinite")
    return (np.clip(pixels, 0.0, 1.0) * 255).round().astype(np.uint8)


def _renderer(width: int, height: int, seed: int):
    from toolkit.rendering.gl import create_context
    from toolkit.rendering.renderer import Renderer

    key = (width, height, seed)
    if key not in _RENDERERS:
        from toolkit.cli.args import check_size

        check_size(width, height)
        _RENDERERS[key] = Renderer(create_context(), width, height, seed=seed)
    return _RENDERERS[key]


def render(mesh: Any, *, style: Style | dict | None = None, camera: Camera | dict | None = None,
           light: tuple[float, float, float] | None = None, width: int = 1024, height: int = 768,
           seed: int = 0, preset: str = DEFAULT_PRESET) -> RenderResult:
    """Render a mesh once, with the CLI's defaults.

    Parameters
    ----------
    mesh : see `as_mesh`
    style : Style or dict, optional
        A Style (used as it is), or style keys (`toolkit/rendering/style.py`) refining `preset`,
        e.g. ``{"washes": False}``.
    camera : Camera or dict, optional
        Orbit camera keys yaw, pitch, distance, fov; default ``Camera()``, framed by the style's
        frame_fill when no distance is given (as `sumie render` does).
    light : (x, y, z), optional
        World position of the point light; default ``Light().position``.
    width, height : int
        Image size in pixels, 16..8192.
    seed : int
        Seed of the procedural paper and brush textures.
    preset : str
        "ink" (default, as the CLI's) or "faithful" (the dissertation's pipeline).

    Returns
    -------
    RenderResult
        ``.image`` of shape (height, width, 3), uint8 RGB.

    Examples
    --------
    >>> import toolkit
    >>> toolkit.renderer("sphere-482", width=64, height=48).image.shape
    (48, 64, 3)
    """
    check_seed(seed)
    for name, value in (("width", width), ("height", height)):
        if not isinstance(value, numbers.Integral) or isinstance(value, bool):
            raise ToolkitError(name, f"expected an int of pixels, got {value!r}")
    width, height = int(width), int(height)
    if light is not None and (isinstance(light, str) or not hasattr(light, "__len__") or len(light) != 3):
        raise ToolkitError("light", f"expected an (x, y, z) position, got {light!r}")
    m, st, cam = as_mesh(mesh), _style(style, preset), _camera(camera)
    renderer = _renderer(width, height, seed)
    gpu = renderer.upload(m)
    if st.frame_fill > 0 and not (isinstance(camera, Camera) or "distance" in (camera or {})):
        cam = framed(cam, gpu.radius, st.frame_fill)
    try:
        image = renderer.render(gpu, st, cam, Light(tuple(light)) if light is not None else Light())
    finally:
        gpu.release()
    return RenderResult(image, m, st, cam)


def preprocess(mesh: Any, recipe: str | None = None, steps: list[str] | None = None):
    """Run a recipe (``"lowpoly-fix"``, ``"lod"``) or steps (``["decimate:faces=5000"]``; one
    step may be given as its string).

    Returns
    -------
    (Mesh, list[StepReport])
        The result and one report per step (time, counts, Hausdorff %, triangle quality).
    """
    from toolkit.preprocessing.recipes import parse_step, recipe_steps, run_steps

    if (recipe is None) == (steps is None):
        raise ToolkitError("preprocess", "give a recipe or steps, not both or neither")
    if isinstance(steps, str):  # one step, not its characters
        steps = [steps]
    chosen = recipe_steps(recipe) if recipe is not None else [parse_step(s) for s in steps]
    return run_steps(as_mesh(mesh), chosen)


def evaluate(image: np.ndarray | RenderResult | str | Path, *, references: str | Path | None = None) -> dict[str, float]:
    """Image-only metrics: coverage, tone distances, style features and painting-likeness.

    Parameters
    ----------
    image : (H, W), (H, W, 3) or (H, W, 4) uint8, uint16 or float in [0, 1] (alpha is dropped),
        a RenderResult, or an image file
    references : folder of reference paintings, optional (default: the shipped profile)

    Returns
    -------
    dict[str, float]
        The metric cards' names (README, "Metric cards") to values.
    """
    from toolkit.evaluation.references import describe, load_profile, read_image, score

    if isinstance(image, (str, Path)):
        image = read_image(Path(image))
    desc = describe(_pixels(image))
    flat = {k: v for k, v in desc.items() if k not in ("hist", "features")}
    return {**flat, **desc["features"], **score(desc, load_profile(str(references) if references else None))}


def run(config: str | Path, out: str | Path | None = None, *, overrides: list[str] | None = None,
        workers: int = 1, engine: str = "local", address: str | None = None) -> list[dict]:
    """Run an experiment config (resumable) into `out` (default ``results/<name>``) on `engine`
    ("local" or "dask", joining the scheduler at `address` when given); its rows."""
    from toolkit.experiment.config import load_experiment
    from toolkit.experiment.engines import Engine
    from toolkit.experiment.runner import run_experiment

    if not isinstance(config, (str, Path)):
        raise ToolkitError("config", f"expected the path of a config .toml, got a {type(config).__name__}")
    experiment = load_experiment(config, list(overrides or []))
    return run_experiment(experiment, Path(out or Path("results") / experiment.name),
                          engine=Engine(engine, workers, address), quiet=True)
