"""One cell of an experiment: preprocess (cached) -> render and time -> evaluate -> its row.
Every engine runs cells through `cell_result`, in whichever process owns the GL context."""

from __future__ import annotations

import time

from toolkit.errors import ToolkitError
from toolkit.experiment.config import Cell, Experiment
from toolkit.experiment.worker import (profile_for, renderer_for, resident, resident_scene, resident_truth,
                                       scene_table)


def lod_budget(mesh) -> int:
    """Faces the `lod` recipe's budget step chooses for this mesh at its own settings."""
    from toolkit.preprocessing.recipes import RECIPES, budget_faces

    params = next(s.params for s in RECIPES["lod"] if s.op == "budget")
    view = {k: params[k] for k in ("height", "distance", "fov") if k in params}
    return budget_faces(mesh, edge_px=float(params["edge_px"]), **view)[0]


def run_cell(experiment: Experiment, cell: Cell) -> dict:
    """Preprocess, render, time and evaluate one cell; returns its row (with its thumbnail image
    under `thumbnail`, which the collecting process writes: workers need not share its disk)."""
    from toolkit.mesh.catalog import TABLE_4_1
    from toolkit.rendering.bench import median_frame_ms, median_scene_ms
    from toolkit.rendering.scene import is_scene, placed_extremes

    renderer = renderer_for(experiment)
    light = cell.lamp()  # the camera is framed below, once the geometry is known
    timing = {"frames": experiment.render.frames, "warmup": experiment.render.warmup}
    if is_scene(cell.mesh):
        mesh, reports, gpu, objects, effects = scene_cell(renderer, cell)
        camera = cell.camera(points=placed_extremes([(o.gpu, o.model) for o in objects]),
                             aspect=experiment.render.width / experiment.render.height)
        frame_ms = median_scene_ms(renderer, objects, camera, light, effects, **timing)
        renderer.draw_scene(objects, camera, light, effects)
        image, style = renderer.read(), effects
    else:
        mesh, reports, gpu = resident(renderer, cell.mesh, cell.steps())
        camera = cell.camera(gpu.radius)
        frame_ms = median_frame_ms(renderer, gpu, cell.style, camera, light, **timing)
        image, style = renderer.render(gpu, cell.style, camera, light), cell.style
    start = time.perf_counter()
    metrics = evaluate_cell(experiment, cell, renderer, gpu, image, style, camera, light)
    eval_s = time.perf_counter() - start
    thumbnail = None
    if experiment.report.thumbnail:
        import cv2

        scale = experiment.report.thumbnail / image.shape[1]
        thumbnail = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    if "faces" in cell.preprocess:  # a face sweep: record what the lod recipe's budget would pick
        metrics["budget_faces"] = float(lod_budget(resident(renderer, cell.mesh, [])[0]))
    as_thesis = cell.mesh in TABLE_4_1 and cell.recipe == "none" and not cell.preprocess
    thesis = {"thesis_vertices": TABLE_4_1[cell.mesh], "thesis_fps": 144} if as_thesis else {}
    return {"key": cell.key, "part": cell.part, "mesh": cell.mesh, "recipe": cell.recipe, **thesis,
            **{f"sweep:{k}": v for k, v in cell.point.items()},
            "vertices": mesh.position_count, "faces": mesh.face_count,
            "preprocess_s": sum(r.seconds for r in reports),
            "hausdorff_max_pct": max((r.hausdorff_max_pct for r in reports), default=0.0),
            "frame_ms": frame_ms, "eval_s": eval_s, **metrics, "thumbnail": thumbnail}


def scene_cell(renderer, cell: Cell):
    """A scene cell's merged mesh, step reports, merged GpuMesh, its objects to draw and its
    effects style: the cell's style is the base that the scene's own effects and object styles
    refine, as `sumie render SCENE --set` does."""
    from toolkit.rendering.renderer import SceneObject
    from toolkit.rendering.scene import load_scene

    mesh, reports, gpu, parts = resident_scene(renderer, cell.mesh, cell.steps())
    placements, effects = load_scene(cell.mesh, cell.style, table=scene_table(cell.mesh))
    return mesh, reports, gpu, [SceneObject(parts[p.mesh], p.style, p.model) for p in placements], effects


def evaluate_cell(experiment: Experiment, cell: Cell, renderer, gpu, image, style, camera, light) -> dict:
    """The configured metric groups for one render (ground truth from the reference pass; a
    scene is judged on its merged objects, drawn in its effects style)."""
    from toolkit.evaluation.measure import measure_render
    from toolkit.rendering.scene import is_scene

    cfg = experiment.evaluation
    scene = is_scene(cell.mesh)
    # A mesh's truth is its original (no steps), whose cache the cells share. A scene is judged on
    # its merged objects after the cell's steps, so it has none to share.
    truth = cfg.ground_truth.get(cell.mesh, cell.mesh)
    truth_gpu, truth_cache = (gpu, None) if scene else resident_truth(renderer, truth)
    return measure_render(renderer, gpu, truth_gpu, image, style, camera, light, metrics=cfg.metrics,
                          profile=profile_for(experiment), tolerance_px=cfg.tolerance_px,
                          line_threshold=cfg.line_threshold, image_is_render=not scene, truth_cache=truth_cache)


def cell_result(experiment: Experiment, cell: Cell) -> dict:
    """One cell's row, or {"key", "where", "error"} for a problem with its input; `where` names
    the cell as the engines' errors do (its key alone told a user nothing)."""
    try:
        return run_cell(experiment, cell)
    except ToolkitError as exc:
        return {"key": cell.key, "where": f"cell {cell.key} ({cell.mesh}, {cell.part})", "error": str(exc)}
