"""Experiment configs: TOML (tomllib) into typed, frozen dataclasses; defaults live only here.

A config names meshes x recipes x sweep points x views; `[[part]]` tables repeat that with
their own overrides (a figure sheet each). Every key is checked before anything runs, and a
bad one fails naming the file and the key path.
"""

from __future__ import annotations

import itertools
import math
import re
import tomllib
from collections.abc import Iterator
from dataclasses import MISSING, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.camera import UNIT_RADIUS, VIEW_KEYS, Camera, Light, framed, framed_view, rotation_y
from toolkit.errors import ToolkitError
from toolkit.evaluation.measure import METRIC_GROUPS
from toolkit.files import read_toml
from toolkit.limits import MAX_TIMED_FRAMES, cell_limit, max_faces
from toolkit.mesh.textures import check_seed
from toolkit.preprocessing.operations import Step
from toolkit.preprocessing.recipes import RECIPES
from toolkit.rendering.presets import DEFAULT as DEFAULT_PRESET
from toolkit.rendering.presets import PRESETS, preset_style
from toolkit.rendering.style import STYLE_FIELDS, Style, check_value

SWEEP_PREFIXES = ("style.", "view.", "light.", "preprocess.")
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")  # experiment and part names become folder/file names
LIGHT_KEYS = {"position", "azimuth"}


@dataclass(frozen=True)
class RenderConfig:
    """Render size and timing: `frames` GPU-synchronised frames after `warmup`, median reported."""

    width: int = 1024
    height: int = 768
    frames: int = 20
    warmup: int = 3


@dataclass(frozen=True)
class EvaluationConfig:
    """Which metric groups to compute, against which references and ground truth."""

    metrics: tuple[str, ...] = METRIC_GROUPS
    references: str = ""               # folder of paintings; "" = the shipped profile
    targets: str = ""                  # painting or folder a style is tuned towards (target_likeness)
    ground_truth: dict[str, str] = field(default_factory=dict)  # mesh -> mesh rendered as truth
    tolerance_px: float = 2.0
    line_threshold: float = 0.5        # ink density that counts as a drawn line


@dataclass(frozen=True)
class ReportConfig:
    """Outputs: thumbnails width (0 = none), contact sheets, charts (x:y column pairs)."""

    thumbnail: int = 192
    sheets: bool = True
    charts: tuple[str, ...] = ("frame_ms:edge_f1",)
    turntable: bool = False            # temporal metrics over consecutive view.yaw points


@dataclass(frozen=True)
class Part:
    """One block of cells: meshes x recipes x sweep x views with a base style."""

    name: str
    meshes: tuple[str, ...]
    recipes: tuple[str, ...]
    style: dict[str, Any]
    sweep: dict[str, tuple[Any, ...]]
    views: tuple[dict[str, float], ...]
    light: dict[str, Any]
    zipped: dict[str, tuple[Any, ...]] = field(default_factory=dict)  # lists stepped together
    preset: str = DEFAULT_PRESET       # the style's base (presets.py); `style` refines it

    def cell_count(self) -> int:
        """Cells this part expands to, without expanding it."""
        zipped = len(next(iter(self.zipped.values()))) if self.zipped else 1
        return len(self.meshes) * len(self.recipes) * math.prod(map(len, self.sweep.values())) * zipped * len(self.views)

    def points(self) -> list[dict[str, Any]]:
        """Sweep points: the cartesian product of `sweep`, times the rows of `zip`."""
        keys = list(self.sweep)
        rows = [dict(zip(self.zipped, values)) for values in zip(*self.zipped.values())] or [{}]
        return [{**dict(zip(keys, values)), **row}
                for values in itertools.product(*(self.sweep[k] for k in keys)) for row in rows]


@dataclass(frozen=True)
class Experiment:
    """A whole config: its parts and the shared render, evaluation and report settings.

    `seed` seeds the procedural paper and brush textures (catalogue meshes are fixed)."""

    name: str
    seed: int
    parts: tuple[Part, ...]
    render: RenderConfig
    evaluation: EvaluationConfig
    report: ReportConfig
    source: str = ""  # the resolved config (file and --set overrides) as TOML: what config.toml holds

    def fingerprint(self) -> str:
        """Everything outside a cell that can change its row: seed, render and evaluation
        settings, thumbnail size, the reference set's content and the code."""
        import hashlib
        import json
        from dataclasses import asdict

        from toolkit.cache import code_hash

        payload = json.dumps([self.seed, asdict(self.render), asdict(self.evaluation), self.report.thumbnail,
                              references_fingerprint(self.evaluation.references),
                              targets_fingerprint(self.evaluation.targets), code_hash()], sort_keys=True,
                             default=str)
        return hashlib.sha256(payload.encode()).hexdigest()[:16]


def _images_hash(path: Path) -> str:
    """Content hash of one image file, or of a folder's images (reference or target paintings)."""
    from toolkit.cache import file_hash
    from toolkit.evaluation.references import IMAGE_SUFFIXES

    if path.is_dir():
        return file_hash(*sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES))
    return file_hash(path)


def references_fingerprint(folder: str) -> str:
    """Content hash of a reference folder's images, or of the shipped profile."""
    from toolkit.cache import file_hash
    from toolkit.evaluation.references import SHIPPED_PROFILE

    if not folder:
        return file_hash(SHIPPED_PROFILE)
    if not Path(folder).is_dir():
        raise ToolkitError(f"evaluation.references = {folder!r}", "references folder not found")
    return _images_hash(Path(folder))


def scene_meshes(path: str) -> list[str]:
    """The distinct meshes a scene file places, in order (the scene is validated on the way)."""
    from toolkit.rendering.scene import load_scene

    placements, _ = load_scene(path)
    return list(dict.fromkeys(p.mesh for p in placements))


def subject_fingerprint(name: str) -> str:
    """What a cell's mesh or scene is made from: a mesh's fingerprint, or a scene file's bytes
    with the fingerprints of every mesh it places."""
    from toolkit.cache import file_hash
    from toolkit.mesh.catalog import mesh_fingerprint
    from toolkit.rendering.scene import is_scene

    if not is_scene(name):
        return mesh_fingerprint(name)
    if not Path(name).is_file():
        raise ToolkitError(name, "scene file not found")
    return file_hash(Path(name)) + "".join(mesh_fingerprint(m) for m in scene_meshes(name))


def targets_fingerprint(target: str) -> str:
    """Content hash of the target painting(s), "" when none are named."""
    if not target:
        return ""
    if not Path(target).exists():
        raise ToolkitError(f"evaluation.targets = {target!r}", "target painting not found")
    return _images_hash(Path(target))


@dataclass(frozen=True)
class Cell:
    """One unit of work: a mesh, a recipe, resolved style, view and light, and its sweep values."""

    part: str
    mesh: str
    recipe: str
    style: Style
    view: dict[str, float]
    light: dict[str, Any]
    point: dict[str, Any]
    preprocess: dict[str, Any]

    key: str = ""  # set by `expand`: the cell's settings, its mesh's content, the run fingerprint

    def steps(self) -> list[Step]:
        """The preprocessing steps: the recipe's, then a face-count resample of a face sweep."""
        from toolkit.preprocessing.recipes import recipe_steps

        steps = [] if self.recipe == "none" else list(recipe_steps(self.recipe))
        if "faces" in self.preprocess:
            steps.append(Step("resample", {"faces": int(self.preprocess["faces"])}))
        return steps

    def camera(self, radius: float = UNIT_RADIUS, *, points: np.ndarray | None = None, aspect: float = 4 / 3) -> Camera:
        """The cell's view; a style with frame_fill and a view without a distance is framed:
        around a sphere of `radius` (a mesh's own; the unit box's by default), or, given world
        `points` (a scene's objects), to their extent as seen from the view."""
        camera = Camera(**{k: float(v) for k, v in self.view.items()})
        if self.style.frame_fill > 0 and "distance" not in self.view:
            camera = (framed(camera, radius, self.style.frame_fill) if points is None
                      else framed_view(camera, points, self.style.frame_fill, aspect, self.mesh))
        return camera

    def lamp(self) -> Light:
        """The point light: the configured position, turned about the vertical by `azimuth`."""
        position = np.asarray(self.light.get("position", Light().position), float)
        if "azimuth" in self.light:
            position = (rotation_y(float(self.light["azimuth"])) @ [*position, 1.0])[:3]
        return Light(tuple(float(x) for x in position))


def cell_key(cell: Cell, mesh_fingerprint: str, run_fingerprint: str) -> str:
    """Hash of everything that makes the cell's row: resuming reuses a row only when all of it is
    unchanged (settings, inputs, code)."""
    import hashlib
    import json

    payload = json.dumps([cell.part, cell.mesh, cell.recipe, sorted(vars(cell.style).items()),
                          sorted(cell.view.items()), sorted(cell.light.items()), sorted(cell.point.items()),
                          sorted(cell.preprocess.items()), mesh_fingerprint, run_fingerprint], default=str)
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def _fail(where: str, problem: str) -> ToolkitError:
    return ToolkitError(where, problem)


def _dataclass_from(cls, table: dict, where: str):
    """Build a settings dataclass from a TOML table, checking keys and types against defaults."""
    known = {f.name: (f.default if f.default is not MISSING else f.default_factory()) for f in fields(cls)}
    values = {}
    for key, value in table.items():
        if key not in known:
            raise _fail(f"{where}.{key}", f"unknown key (known: {', '.join(known)})")
        default = known[key]
        if isinstance(default, tuple):
            if not isinstance(value, list):
                raise _fail(f"{where}.{key}", f"expected a list, got {value!r}")
            value = tuple(value)
        elif isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        elif type(value) is not type(default):
            raise _fail(f"{where}.{key}", f"expected {type(default).__name__}, got {value!r}")
        values[key] = value
    return cls(**values)


def _check_charts(charts: tuple) -> None:
    """Each chart an 'x:y' pair of column names (checked here: after the cells, a bad one cost
    the run its report); whether metrics.csv has the columns is the report's to say."""
    for i, pair in enumerate(charts):
        x, colon, y = pair.rpartition(":") if isinstance(pair, str) else ("", "", "")
        if not (colon and x and y):
            raise _fail(f"report.charts[{i}]", f"expected 'x:y', two metrics.csv columns, got {pair!r}")


def _check_style(style: dict, where: str) -> None:
    for key, value in style.items():
        if key not in STYLE_FIELDS:
            raise _fail(f"{where}.{key}", "unknown style key")
        try:
            check_value(key, value)
        except ToolkitError as exc:
            raise _fail(f"{where}.{key}", exc.problem) from None


def _check_sweep(sweep: dict, where: str) -> dict[str, tuple]:
    out = {}
    for key, values in sweep.items():
        if not key.startswith(SWEEP_PREFIXES):
            raise _fail(f"{where}.{key}", f"sweep keys start with one of {', '.join(SWEEP_PREFIXES)}")
        if not isinstance(values, list) or not values:
            raise _fail(f"{where}.{key}", "expected a non-empty list of values")
        group, name = key.split(".", 1)
        for v in values:
            if group == "style":
                _check_style({name: v}, f"{where}.{group}")
            elif group == "view":
                if name not in VIEW_KEYS:
                    raise _fail(f"{where}.{key}", f"view keys are {', '.join(sorted(VIEW_KEYS))}")
                _check_view({name: v}, f"{where}.{group}")
            elif group == "light":
                if name not in LIGHT_KEYS:
                    raise _fail(f"{where}.{key}", f"light keys are {', '.join(sorted(LIGHT_KEYS))}")
                _check_light({name: v}, f"{where}.{group}")
            elif group == "preprocess" and (name != "faces" or not isinstance(v, int) or isinstance(v, bool)
                                            or not 20 <= v <= max_faces()):
                raise _fail(f"{where}.{key}", f"preprocess sweeps take faces = [int in 20..{max_faces():,}, ...] "
                            "(SUMIE_MAX_FACES raises the limit)")
        out[key] = tuple(values)
    return out


def _check_view(view: Any, where: str) -> None:
    """A view table: known keys whose values make a valid Camera (finite, in range)."""
    from toolkit.camera import Camera

    if not isinstance(view, dict):
        raise _fail(where, f"expected a table of {', '.join(sorted(VIEW_KEYS))}, got {view!r}")
    bad = set(view) - VIEW_KEYS
    if bad:
        raise _fail(f"{where}.{sorted(bad)[0]}", f"unknown view key (known: {', '.join(sorted(VIEW_KEYS))})")
    try:
        Camera(**view)
    except ToolkitError as exc:
        raise _fail(f"{where}.{exc.where.split('.')[-1]}", exc.problem) from None
    except TypeError as exc:
        raise _fail(where, str(exc)) from None


def _check_light(light: Any, where: str) -> None:
    from toolkit.camera import Light

    if not isinstance(light, dict):
        raise _fail(where, f"expected a table of {', '.join(sorted(LIGHT_KEYS))}, got {light!r}")
    if set(light) - LIGHT_KEYS:
        raise _fail(f"{where}.{sorted(set(light) - LIGHT_KEYS)[0]}", "unknown light key")
    if "position" in light:
        p = light["position"]
        try:
            Light(tuple(p) if isinstance(p, list) else p)
        except ToolkitError as exc:
            raise _fail(f"{where}.position", exc.problem) from None
    a = light.get("azimuth", 0.0)
    if not isinstance(a, (int, float)) or isinstance(a, bool) or not math.isfinite(a):
        raise _fail(f"{where}.azimuth", f"expected a finite number of degrees, got {a!r}")


def _raw_points(table: dict) -> int:
    """Sweep points of an unchecked part table: the product of its sweep lists, times a zip length."""
    lists = [*(table.get("sweep") or {}).values(), *list((table.get("zip") or {}).values())[:1]] \
        if isinstance(table.get("sweep", {}), dict) and isinstance(table.get("zip", {}), dict) else []
    return math.prod(len(v) for v in lists if isinstance(v, list))


def _check_cell_count(cells: int, where: str) -> None:
    limit = cell_limit()
    if cells > limit:
        raise _fail(where, f"{cells:,} cells exceed the limit of {limit:,} (SUMIE_MAX_CELLS raises it; "
                    "or split the study into configs run separately)")


def _check_name(value: Any, where: str) -> str:
    if not isinstance(value, str) or not NAME.fullmatch(value):
        raise _fail(where, f"{value!r} is not a plain name (letters, digits, . _ -; no path): it names a folder")
    return value


def _part(table: dict, defaults: dict, where: str) -> Part:
    from toolkit.mesh.catalog import ENTRIES
    from toolkit.mesh.io import check_format
    from toolkit.rendering.scene import is_scene

    allowed = {"name", "meshes", "recipes", "preset", "style", "sweep", "zip", "views", "light"}
    for key in table:
        if key not in allowed:
            raise _fail(f"{where}.{key}", f"unknown key (known: {', '.join(sorted(allowed))})")
    _check_tables(table, f"{where}.")
    merged = {**defaults, **table}
    meshes = merged.get("meshes")
    if not meshes or not isinstance(meshes, list):
        raise _fail(f"{where}.meshes", "expected a non-empty list of catalogue names or paths")
    for m in meshes:
        if not isinstance(m, str):
            raise _fail(f"{where}.meshes", f"expected catalogue names or paths (strings), got {m!r}")
        if m in ENTRIES:
            continue
        if not Path(m).suffix and not Path(m).exists():
            raise _fail(f"{where}.meshes", f"unknown catalogue mesh {m!r}")
        if not Path(m).is_file():  # here, not when its cell's key is made mid-run
            raise _fail(f"{where}.meshes", f"mesh file {m!r} not found (paths are relative to the folder the "
                        f"run starts in: {Path.cwd()})")
        if not is_scene(m):
            try:
                check_format(Path(m))
            except ToolkitError as exc:
                raise _fail(f"{where}.meshes", f"{m!r}: {exc.problem}") from None
    recipes = merged.get("recipes", ["none"])
    for r in recipes:
        if r != "none" and r not in RECIPES:
            raise _fail(f"{where}.recipes", f"unknown recipe {r!r} (known: none, {', '.join(RECIPES)})")
    style = {**defaults.get("style", {}), **table.get("style", {})}
    _check_style(style, f"{where}.style")
    views = merged.get("views", [{}])
    if not isinstance(views, list) or not views:
        raise _fail(f"{where}.views", "expected a non-empty list of view tables")
    for i, view in enumerate(views):
        _check_view(view, f"{where}.views[{i}]")
    light = merged.get("light", {})
    _check_light(light, f"{where}.light")
    _check_cell_count(len(meshes) * len(recipes) * len(views) * _raw_points(merged), where)  # before any value
    sweep = _check_sweep(merged.get("sweep", {}), f"{where}.sweep")
    zipped = _check_sweep(merged.get("zip", {}), f"{where}.zip")
    if len({len(v) for v in zipped.values()}) > 1:
        raise _fail(f"{where}.zip", "zipped lists must all have the same length")
    if set(zipped) & set(sweep):
        raise _fail(f"{where}.zip", "a key cannot be both swept and zipped")
    if any(m.lower().endswith(".toml") for m in meshes) and "preprocess.faces" in {**sweep, **zipped}:
        raise _fail(f"{where}.sweep", "a face sweep needs meshes, not scenes (decimate the scene's meshes instead)")
    name = _check_name(merged.get("name", "main"), f"{where}.name")
    preset = merged.get("preset", DEFAULT_PRESET)
    if not isinstance(preset, str) or preset not in PRESETS:
        raise _fail(f"{where}.preset", f"unknown preset {preset!r} (known: {', '.join(PRESETS)})")
    try:
        preset_style(preset, **style)
    except ToolkitError as exc:
        raise _fail(f"{where}.style", exc.problem) from None
    part = Part(name, tuple(meshes), tuple(recipes), style, sweep, tuple(views), light, zipped, preset)
    _check_distinct(part, where)
    return part


def load_experiment(path: str | Path, overrides: list[str] | None = None) -> Experiment:
    """Parse and validate a config; `overrides` are `dotted.key=value` (TOML values)."""
    path = Path(path)
    data = read_toml(path, "config")
    for text in overrides or []:
        _apply_override(data, text, str(path))
    try:
        return _experiment(data, path)
    except ToolkitError as exc:
        raise _fail(f"{path}: {exc.where}", exc.problem) from None


def experiment_from_table(data: dict, where: str) -> Experiment:
    """Validate a config built in code (a tuning study's) exactly as a file's; errors name `where`."""
    try:
        return _experiment(data, Path(where))
    except ToolkitError as exc:
        raise _fail(f"{where}: {exc.where}", exc.problem) from None


def _apply_override(data: dict, text: str, where: str) -> None:
    if "=" not in text:
        raise _fail(f"{where}: --set {text}", "expected dotted.key=value")
    key, value = text.split("=", 1)
    if not key.strip():
        raise _fail(f"{where}: --set {text}", "expected dotted.key=value (no key before '=')")
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    node = data
    parts = key.strip().split(".")
    for i, p in enumerate(parts[:-1]):
        node = node.setdefault(p, {})
        if not isinstance(node, dict):
            raise _fail(f"{where}: --set {text}", f"{'.'.join(parts[:i + 1])} is a value, not a table")
    node[parts[-1]] = parsed


MAX_TOLERANCE_PX = 100  # pixels; BSDS uses 0.75% of the diagonal: 10 px at 1024x768, 33 px at 3840x2160


def _check_evaluation(evaluation: EvaluationConfig) -> None:
    """The evaluation settings' values, at load: a bad one failed in every cell, after its render."""
    for m in evaluation.metrics:
        if m not in METRIC_GROUPS:
            raise _fail("evaluation.metrics", f"unknown metric group {m!r} (known: {', '.join(METRIC_GROUPS)})")
    tolerance, threshold = evaluation.tolerance_px, evaluation.line_threshold
    if not (math.isfinite(tolerance) and 0 <= tolerance <= MAX_TOLERANCE_PX):
        raise _fail("evaluation.tolerance_px", f"{tolerance} px not in 0..{MAX_TOLERANCE_PX} "
                    "(how far a drawn line may lie from the true one)")
    if not (math.isfinite(threshold) and 0 < threshold <= 1):
        raise _fail("evaluation.line_threshold", f"{threshold} not in (0, 1] (the ink density that counts as a line)")


TABLE_KEYS = ("style", "sweep", "zip", "render", "evaluation", "report")  # each holds a table of keys


def _check_tables(table: dict, where: str) -> None:
    """The keys that hold tables hold tables, and `part` a list of them: `render = 1` (or `--set
    render=1`) was an AttributeError traceback."""
    for key in TABLE_KEYS:
        if key in table and not isinstance(table[key], dict):
            raise _fail(f"{where}{key}", f"expected a table ([{key}] with its keys), got {table[key]!r}")
    parts = table.get("part", [])
    if not (isinstance(parts, list) and all(isinstance(p, dict) for p in parts)):
        raise _fail(f"{where}part", f"expected [[part]] tables, got {parts!r}")


def _experiment(data: dict, path: Path) -> Experiment:
    allowed = {"name", "seed", "meshes", "recipes", "preset", "style", "sweep", "zip", "views", "light", "part",
               "render", "evaluation", "report"}
    for key in data:
        if key not in allowed:
            raise _fail(key, f"unknown key (known: {', '.join(sorted(allowed))})")
    _check_tables(data, "")
    defaults = {k: data[k] for k in ("meshes", "recipes", "preset", "style", "sweep", "zip", "views", "light")
                if k in data}
    tables = data.get("part") or [{}]
    parts = tuple(_part(t, defaults, f"part[{i}]" if "part" in data else "config") for i, t in enumerate(tables))
    names = [p.name for p in parts]
    if len(set(names)) != len(names):
        raise _fail("part", "part names must be unique")
    render = _dataclass_from(RenderConfig, data.get("render", {}), "render")
    if not (16 <= render.width <= 8192 and 16 <= render.height <= 8192 and 1 <= render.frames <= MAX_TIMED_FRAMES
            and 0 <= render.warmup <= MAX_TIMED_FRAMES):
        raise _fail("render", f"width/height must be in 16..8192, frames in 1..{MAX_TIMED_FRAMES:,} and warmup "
                    f"in 0..{MAX_TIMED_FRAMES:,}")
    evaluation = _dataclass_from(EvaluationConfig, data.get("evaluation", {}), "evaluation")
    _check_evaluation(evaluation)
    report = _dataclass_from(ReportConfig, data.get("report", {}), "report")
    if not 0 <= report.thumbnail <= 8192:
        raise _fail("report.thumbnail", f"{report.thumbnail} px not in 0..8192 (0 = no thumbnails)")
    _check_charts(report.charts)
    seed = check_seed(data.get("seed", 0))
    name = _check_name(data.get("name", path.stem), "name")
    _check_cell_count(sum(p.cell_count() for p in parts), "config")
    import tomli_w

    return Experiment(name, seed, parts, render, evaluation, report, tomli_w.dumps(data))


def expand(experiment: Experiment) -> list[Cell]:
    """Every cell with its key, in a fixed order: parts, meshes, recipes, sweep points, views."""
    run = experiment.fingerprint()
    meshes = {m: subject_fingerprint(m) for part in experiment.parts for m in part.meshes}
    return [replace(cell, key=cell_key(cell, meshes[cell.mesh], run)) for part in experiment.parts
            for cell in _cells_of(part)]


def _cells_of(part: Part) -> Iterator[Cell]:
    """A part's cells (keys unset) in a fixed order: meshes, recipes, sweep points, views."""
    for mesh in part.meshes:
        for recipe in part.recipes:
            for point in part.points():
                for view in part.views:
                    yield _cell(part, mesh, recipe, point, view)


def _check_distinct(part: Part, where: str) -> None:
    """No cell twice: a mesh, recipe, view, sweep value or zip row listed twice ran the same cell
    twice and counted its row twice in every table, median and chart."""
    seen = set()
    for cell in _cells_of(part):
        settings = cell_key(cell, "", "")  # the key without the mesh's content and the run's: the settings alone
        if settings in seen:
            shown = " / ".join([cell.mesh, cell.recipe, *(f"{k} = {v}" for k, v in cell.point.items()),
                                f"view {cell.view}" if cell.view else "the default view"])
            raise _fail(where, f"the same cell twice ({shown}): a mesh, recipe, view, sweep value or zip row is listed twice")
        seen.add(settings)


def _cell(part: Part, mesh: str, recipe: str, point: dict, view: dict) -> Cell:
    style = dict(part.style)
    view = dict(view)
    light = dict(part.light)
    pre = {}
    for key, value in point.items():
        group, name = key.split(".", 1)
        {"style": style, "view": view, "light": light, "preprocess": pre}[group][name] = value
    return Cell(part.name, mesh, recipe, preset_style(part.preset, **style), view, light, point, pre)
