"""Turntable temporal stability. Headline: temporal_ratio, the warping error (with the renderer's
exact motion, toolkit.motion) of the stylised sequence over that of plain shading: swimming.
Flicker ratio is kept as a secondary number (blind to swimming)."""

from __future__ import annotations

import itertools

from toolkit.evaluation import metrics as ev
from toolkit.evaluation.motion import pixel_flow
from toolkit.experiment.config import Experiment, expand
from toolkit.rendering.style import Style

PLAIN = Style(unlit_outline=0.0, lit_outline=0.0, cel_shader=False)  # tone shading, no edges


def turntable_metrics(experiment: Experiment) -> list[dict]:
    """One row per (part, mesh, recipe, non-yaw sweep point) whose part sweeps view.yaw."""
    from toolkit.experiment.worker import renderer_for, resident

    renderer = renderer_for(experiment)
    cells = [c for c in expand(experiment) if "view.yaw" in c.point]
    group_key = lambda c: (c.part, c.mesh, c.recipe, tuple(sorted((k, str(v)) for k, v in c.point.items()  # noqa: E731
                                                                 if k != "view.yaw")))
    rows = []
    for key, group in itertools.groupby(sorted(cells, key=lambda c: (group_key(c), c.view["yaw"])), key=group_key):
        group = list(group)
        _, _, gpu = resident(renderer, group[0].mesh, group[0].steps())
        stylised, plain, flows, valid, depths = [], [], [], [], []
        for cell in group:
            cam, light = cell.camera(gpu.radius), cell.lamp()
            stylised.append(renderer.render(gpu, cell.style, cam, light))
            plain.append(renderer.render(gpu, PLAIN, cam, light))
            depths.append((renderer.gbuffer(gpu, cam).depth, cam))
        for (d0, c0), (d1, c1) in zip(depths, depths[1:]):
            flow, ok = pixel_flow(d0, d1, c0, c1)
            flows.append(flow)
            valid.append(ok)
        warping, warping_plain = ev.warping_error(stylised, flows, valid), ev.warping_error(plain, flows, valid)
        rows.append({"part": key[0], "mesh": key[1], "recipe": key[2], "point": dict(key[3]),
                     "frames": len(group), "temporal_ratio": ev.temporal_ratio(warping, warping_plain),
                     "warping_error": warping, "warping_error_plain": warping_plain,
                     "flicker_ratio": ev.flicker_ratio(stylised, plain)})
    return rows
