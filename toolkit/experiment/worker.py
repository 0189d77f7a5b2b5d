"""What one runner process keeps between cells: its EGL context and renderer, the meshes it
has preprocessed and uploaded, and the reference profile (spawned workers build their own)."""

from __future__ import annotations

from typing import Any

from toolkit.experiment.config import Experiment
from toolkit.preprocessing.operations import Step

_WORKER: dict[str, Any] = {}  # per-process renderer, GPU meshes and reference profile


def renderer_for(experiment: Experiment):
    from toolkit.rendering.gl import create_context, renderer_info
    from toolkit.rendering.renderer import Renderer

    key = (experiment.render.width, experiment.render.height, experiment.seed)
    if _WORKER.get("key") != key:
        for _, _, gpu in _WORKER.get("gpus", {}).values():  # the old renderer's meshes and targets
            gpu.release()
        if "renderer" in _WORKER:
            _WORKER["renderer"].release()
        ctx = _WORKER.get("ctx") or create_context()
        _WORKER.update(ctx=ctx, key=key, renderer=Renderer(ctx, *key[:2], seed=experiment.seed), gpus={},
                       info=renderer_info(ctx))
    return _WORKER["renderer"]


def resident(renderer, name: str, steps: list[Step]):
    """(mesh, step reports, GpuMesh) for a catalogue mesh after `steps`, loaded, preprocessed and
    uploaded once per process and kept while few enough meshes are resident."""
    from toolkit.mesh.catalog import get_mesh
    from toolkit.preprocessing.recipes import run_steps

    key = (name, tuple(s.key() for s in steps))
    entries = _WORKER["gpus"]
    if key not in entries:
        if len(entries) >= 4:  # keep at most a few meshes resident
            entries.pop(next(iter(entries)))[2].release()
        mesh, reports = run_steps(get_mesh(name), steps)
        entries[key] = (mesh, reports, renderer.upload(mesh))
    return entries[key]


def profile_for(experiment: Experiment) -> dict:
    from toolkit.evaluation.references import load_profile

    if "profile" not in _WORKER:
        _WORKER["profile"] = load_profile(experiment.evaluation.references or None)
    return _WORKER["profile"]
