"""One cell of an experiment: preprocess (cached) -> render and time -> evaluate -> its row.
Every engine runs cells through `cell_result`, in whichever process owns the GL context."""

from __future__ import annotations

import time

from toolkit.errors import ToolkitError
from toolkit.experiment.config import Cell, Experiment
from toolkit.experiment.worker import profile_for, renderer_for, resident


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
    from toolkit.rendering.bench import median_frame_ms

    renderer = renderer_for(experiment)
    camera, light = cell.camera(), cell.lamp()
    mesh, reports, gpu = resident(renderer, cell.mesh, cell.steps())
    frame_ms = median_frame_ms(renderer, gpu, cell.style, camera, light,
                               frames=experiment.render.frames, warmup=experiment.render.warmup)
    image = renderer.render(gpu, cell.style, camera, light)
    start = time.perf_counter()
    metrics = evaluate_cell(experiment, cell, renderer, gpu, image, camera, light)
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


def evaluate_cell(experiment: Experiment, cell: Cell, renderer, gpu, image, camera, light) -> dict:
    """The configured metric groups for one render (ground truth from the reference pass)."""
    from toolkit.evaluation.measure import measure_render

    cfg = experiment.evaluation
    _, _, truth_gpu = resident(renderer, cfg.ground_truth.get(cell.mesh, cell.mesh), [])
    return measure_render(renderer, gpu, truth_gpu, image, cell.style, camera, light, metrics=cfg.metrics,
                          profile=profile_for(experiment), tolerance_px=cfg.tolerance_px,
                          line_threshold=cfg.line_threshold)


def cell_result(experiment: Experiment, cell: Cell) -> dict:
    """One cell's row, or {"key", "error"} for a problem with its input."""
    try:
        return run_cell(experiment, cell)
    except ToolkitError as exc:
        return {"key": cell.key, "error": str(exc)}
