"""Named preprocessing recipes, the screen-space budget step, and running steps with a cache."""

from __future__ import annotations

import functools
import hashlib
import json
import math
import time
from dataclasses import asdict, replace
from typing import Any

import numpy as np

from toolkit.cache import cache_dir, cache_write, source_hash
from toolkit.camera import px_per_unit
from toolkit.errors import ToolkitError
from toolkit.log import logger
from toolkit.mesh.core import Mesh
from toolkit.mesh.store import load_npz, save_npz
from toolkit.preprocessing import quality
from toolkit.limits import MAX_SMOOTH_STEPS, max_faces
from toolkit.preprocessing.operations import OPS, PARAMS, Step, StepReport, check_values

log = logger("preprocess")

RECIPES: dict[str, list[Step]] = {
    # The dissertation's low-poly failures (sphere-482, cartoon-airplane): repair, then a
    # normal field the N.V edge test and cel bands can use, without changing the shape. 60
    # degrees: a cartoon box's right angles are creases, an 8-sided torus's 45 are curvature.
    "lowpoly-fix": [Step("repair"), Step("lowpoly_shading", {"crease": 60.0, "iterations": 2, "edge_px": 8.0})],
    # Level of detail: no more triangles than 8-px edges at 1024x768 from the default camera
    # (finer than the brush-texture detail and the cel bands resolve).
    "lod": [Step("repair"), Step("budget", {"edge_px": 8.0})],
}


def surface_area(mesh: Mesh) -> float:
    tri = mesh.vertices[mesh.faces].astype(np.float64)
    return float(0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum())


def budget_faces(mesh: Mesh, *, edge_px: float, height: int = 768, distance: float = 1.5,
                 fov: float = 45.0) -> tuple[int, str]:
    """Face count whose equilateral triangles have `edge_px`-pixel edges on screen.

    Pixels per unit at the object's centre: height / (2 d tan(fov/2)). The visible half of a
    closed surface faces the camera, so A/2 of area is tessellated at that density; faces =
    A / (sqrt(3)/4 e^2) for edge e in world units.
    """
    density = px_per_unit(height, distance, fov)
    edge_world = edge_px / density
    area = surface_area(mesh)
    faces = int(round(area / (math.sqrt(3) / 4 * edge_world ** 2)))
    why = (f"{density:.0f} px/unit at distance {distance:g}, fov {fov:g}, {height} px high; "
           f"{edge_px:g}-px edges = {edge_world:.4f} units; area {area:.3f} -> {faces} faces")
    return faces, why


def op_budget(mesh: Mesh, params: dict) -> tuple[Mesh, str]:
    """Bring the mesh to the screen-space budget. mode=ceiling (default): decimate a mesh above
    it, leave one below it alone. mode=match: also remesh a coarser mesh (without UVs) up to the
    budget's edge length."""
    from toolkit.preprocessing.operations import op_decimate, op_remesh

    mode = params.get("mode", "ceiling")
    if mode not in ("ceiling", "match"):
        raise ToolkitError("step budget", f"mode={mode!r} not one of ceiling, match")
    view = {k: params[k] for k in ("height", "distance", "fov") if k in params}
    edge_px = float(params.get("edge_px", 8.0))
    faces, why = budget_faces(mesh, edge_px=edge_px, **view)
    if faces < mesh.face_count * 0.98:
        return op_decimate(mesh, {"faces": max(faces, 20)}), f"decimate to {faces}: {why}"
    if mode == "match" and faces > mesh.face_count * 1.5 and mesh.uvs is None:
        return op_remesh(mesh, {"edge_px": edge_px, **view}), f"remesh to {edge_px:g}-px edges: {why}"
    return mesh, f"kept {mesh.face_count} faces (budget {faces}): {why}"


def validate_steps(steps: list[Step]) -> None:
    """Every op known and every parameter one it takes; fails naming the step."""
    for step in steps:
        if step.op not in OPS and step.op != "budget":
            raise ToolkitError(f"step {step.op}", f"unknown operation (known: {', '.join([*OPS, 'budget'])})")
        unknown = set(step.params) - PARAMS[step.op]
        if unknown:
            raise ToolkitError(f"step {step.op}", f"unknown parameter {sorted(unknown)[0]!r} "
                               f"(takes: {', '.join(sorted(PARAMS[step.op])) or 'none'})")
        check_values(step.op, step.params)




def check_budget(mesh: Mesh, steps: list[Step]) -> None:
    """Refuse, before any work, steps whose estimated output exceeds the face limit (or a smoothing
    run longer than MAX_SMOOTH_STEPS): one error naming the step, the estimate and the way out."""
    from toolkit.camera import px_per_unit
    from toolkit.preprocessing.operations import lowpoly_iterations
    from toolkit.preprocessing.quality import mean_edge_length

    faces, limit = float(mesh.face_count), max_faces()
    # Measured only for a step that asks (each is a pass over all triangles: 0.6 s on 1.7M faces).
    area = functools.cache(lambda: surface_area(mesh))
    edge_px = functools.cache(lambda: mean_edge_length(mesh) * px_per_unit())  # scaled with the face count below
    for step in steps:
        p = step.params
        try:
            if step.op == "subdivide":
                faces *= 4.0 ** int(p.get("iterations", 1))
            elif step.op == "lowpoly_shading":  # as many splits as the operation itself will make
                faces *= 4.0 ** lowpoly_iterations(edge_px() * math.sqrt(mesh.face_count / faces), p)
            elif step.op == "resample":
                faces = float(p["faces"])
            elif step.op == "decimate" and "faces" in p:
                faces = min(faces, float(p["faces"]))
            elif step.op == "remesh" or (step.op == "budget" and p.get("mode") == "match"):
                view = {k: p[k] for k in ("height", "distance", "fov") if k in p}
                edge = float(p["edge"]) if "edge" in p else float(p.get("edge_px", 8.0)) / px_per_unit(**view)
                faces = max(faces, area() / (math.sqrt(3) / 4 * max(edge, 1e-9) ** 2))
            elif step.op == "smooth" and int(p.get("steps", 10)) > MAX_SMOOTH_STEPS:
                raise ToolkitError("step smooth", f"steps={int(p['steps']):,} exceeds {MAX_SMOOTH_STEPS:,} "
                                   "(more changes nothing visible; run the step again to go further)")
        except (KeyError, ValueError, TypeError, OverflowError) as exc:
            raise ToolkitError(f"step {step.op}", f"bad parameter ({exc})") from None
        if faces > limit:
            raise ToolkitError(f"step {step.op}", f"would make about {faces:,.0f} faces, over the limit of "
                               f"{limit:,} (lower its parameters, or raise SUMIE_MAX_FACES)")


def parse_step(text: str) -> Step:
    """`op:key=value,key=value` -> Step, values parsed as JSON where possible."""
    op, _, rest = text.partition(":")
    params: dict[str, Any] = {}
    for pair in filter(None, rest.split(",")):
        if "=" not in pair:
            raise ToolkitError(f"--step {text}", f"expected key=value, got {pair!r}")
        key, value = pair.split("=", 1)
        try:
            params[key.strip()] = json.loads(value)
        except json.JSONDecodeError:
            params[key.strip()] = value
    return Step(op.strip(), params)


def recipe_steps(name: str) -> list[Step]:
    if name not in RECIPES:
        raise ToolkitError(f"recipe {name}", f"unknown recipe (known: {', '.join(RECIPES)})")
    return RECIPES[name]


def _apply(step: Step, mesh: Mesh):
    """Run one step; a library failure on this mesh becomes one error naming the step."""
    import pymeshlab

    try:
        return op_budget(mesh, step.params) if step.op == "budget" else OPS[step.op](mesh, step.params)
    except pymeshlab.PyMeshLabException as exc:
        detail = " ".join(str(exc).split())[:200]
        raise ToolkitError(f"{mesh.name}: step {step.op}", f"pymeshlab failed ({detail})") from None
    except (ValueError, TypeError) as exc:  # a parameter of the wrong type, e.g. faces=abc
        raise ToolkitError(f"step {step.op}", f"bad parameter ({exc})") from None


def _report(step: Step, before: Mesh, after: Mesh, original: Mesh, seconds: float, note: str,
            previous: StepReport | None) -> StepReport:
    """What the step did. A step that left the triangles as they were (normals, splits) has the
    previous step's distance and shape numbers: on the 1.7M-face airplane sampling and
    measuring them again cost a third of the step."""
    counts = (before.position_count, before.face_count, after.position_count, after.face_count)
    if quality.same_surface(before, after):
        if previous is not None:
            return replace(previous, op=step.op, params=step.params, seconds=seconds, note=note,
                           vertices_before=counts[0], faces_before=counts[1], vertices_after=counts[2],
                           faces_after=counts[3])
        mean, worst = 0.0, 0.0
    else:
        mean, worst = quality.hausdorff_pct(original, after)
    angles, aspect = quality.triangle_shapes(after)
    manifold, watertight = quality.topology(after)
    return StepReport(step.op, step.params, seconds, *counts, mean, worst, float(angles.min()),
                      float(np.percentile(angles, 5)), float(aspect.mean()), manifold, watertight, note)


def run_steps(mesh: Mesh, steps: list[Step], *, use_cache: bool = True) -> tuple[Mesh, list[StepReport]]:
    """Apply steps in order, reporting each; results are cached by input content and steps."""
    validate_steps(steps)
    check_budget(mesh, steps)
    payload = source_hash("preprocessing/operations", "preprocessing/bridge", "preprocessing/recipes",
                          "preprocessing/quality", "mesh/core", "mesh/store") + mesh.content_hash() + "".join(
        s.key() for s in steps)
    key = hashlib.sha256(payload.encode()).hexdigest()[:20]
    path = cache_dir() / "preprocessed" / f"{key}.npz"
    if use_cache and path.is_file():
        cached, notes = load_npz(path, mesh.name, texture=mesh.texture)
        return cached, [StepReport(**r) for r in json.loads(notes["reports"])]
    current, reports = mesh, []
    for step in steps:
        start = time.perf_counter()
        result = _apply(step, current)
        result, note = result if isinstance(result, tuple) else (result, "")
        seconds = time.perf_counter() - start
        reports.append(_report(step, current, result, mesh, seconds, note, reports[-1] if reports else None))
        log.info("%s: %d -> %d faces in %.3fs %s", step.op, current.face_count, result.face_count, seconds, note)
        current = result
    if use_cache:
        with cache_write():
            save_npz(path, current, with_texture=False, reports=json.dumps([asdict(r) for r in reports]))
    return current, reports
