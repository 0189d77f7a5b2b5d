"""What one runner process keeps between cells: its EGL context and renderer, the meshes it
has preprocessed and uploaded, and the reference profile (spawned workers build their own).

A cluster worker is handed its input meshes and the profile by content (`install_inputs`)
instead of reading the client's paths, and runs every GL call on one thread it owns
(`on_gl_thread`): an EGL context is current on one thread only, and a Dask worker may run
tasks on different threads."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from toolkit.allocator import keep_freed_memory
from toolkit.experiment.config import Experiment
from toolkit.preprocessing.operations import Step

_WORKER: dict[str, Any] = {}  # per-process renderer, GPU meshes, handed-in inputs and reference profile


def renderer_for(experiment: Experiment):
    from toolkit.rendering.gl import create_context, make_current, renderer_info
    from toolkit.rendering.renderer import Renderer

    key = (experiment.render.width, experiment.render.height, experiment.seed)
    if _WORKER.get("key") != key:
        for _, _, gpu in _WORKER.get("gpus", {}).values():  # the old renderer's meshes and targets
            gpu.release()
        for scene in _WORKER.get("scenes", {}).values():
            _release_scene(scene)
        if "renderer" in _WORKER:
            _WORKER["renderer"].release()
        if "ctx" not in _WORKER:  # this process's first cell: a spawned or cluster worker, or the runner
            keep_freed_memory()
        ctx = _WORKER.get("ctx") or create_context()
        make_current(ctx)
        _WORKER.update(ctx=ctx, key=key, renderer=Renderer(ctx, *key[:2], seed=experiment.seed), gpus={},
                       scenes={}, truths={}, info=renderer_info(ctx))
    return _WORKER["renderer"]


def install_inputs(inputs: dict[str, Any], profile: dict | None = None, experiment: Experiment | None = None) -> None:
    """Use these meshes (by the name cells give them) and `experiment`'s reference profile instead
    of loading them here: on a cluster they arrive from the client by content hash."""
    _WORKER["inputs"] = inputs
    if profile is not None and experiment is not None:
        _WORKER.update(profile=profile, profile_settings=_profile_settings(experiment))


def _profile_settings(experiment: Experiment) -> tuple[str, str]:
    return experiment.evaluation.references, experiment.evaluation.targets


def source_mesh(name: str):
    """The mesh a cell names: handed in by the client, else loaded from the catalogue or a path."""
    from toolkit.mesh.catalog import get_mesh

    handed = _WORKER.get("inputs", {})
    return handed[name] if name in handed else get_mesh(name)


def scene_table(path: str) -> dict:
    """A scene file's content: handed in by the client, else read here."""
    from toolkit.files import read_toml

    handed = _WORKER.get("inputs", {})
    return handed[path] if path in handed else read_toml(Path(path), "scene")


def resident_scene(renderer, path: str, steps: list[Step]):
    """(merged mesh, step reports, merged GpuMesh, {object mesh: GpuMesh}) for a scene whose
    object meshes went through `steps`: the objects are drawn as the scene places them, the
    merged mesh (world coordinates) is what line truth and the measuring renders use."""
    from toolkit.mesh.core import merge_placed
    from toolkit.preprocessing.recipes import run_steps
    from toolkit.rendering.scene import load_scene

    key = (path, tuple(s.key() for s in steps))
    scenes = _WORKER["scenes"]
    if key not in scenes:
        if len(scenes) >= 2:
            _release_scene(scenes.pop(next(iter(scenes))))
        placements, _ = load_scene(path, table=scene_table(path))
        processed = {name: run_steps(source_mesh(name), steps) for name in dict.fromkeys(p.mesh for p in placements)}
        merged = merge_placed(Path(path).stem, [processed[p.mesh][0] for p in placements], [p.model for p in placements])
        reports = [r for _, rs in processed.values() for r in rs]
        scenes[key] = (merged, reports, renderer.upload(merged),
                       {name: renderer.upload(mesh) for name, (mesh, _) in processed.items()})
    return scenes[key]


def _release_scene(scene) -> None:
    scene[2].release()
    for gpu in scene[3].values():
        gpu.release()


def resident(renderer, name: str, steps: list[Step]):
    """(mesh, step reports, GpuMesh) for a mesh after `steps`, loaded, preprocessed and
    uploaded once per process and kept while few enough meshes are resident."""
    from toolkit.preprocessing.recipes import run_steps

    key = (name, tuple(s.key() for s in steps))
    entries = _WORKER["gpus"]
    if key not in entries:
        if len(entries) >= 4:  # keep at most a few meshes resident
            gone = next(iter(entries))
            _WORKER["truths"].pop(gone, None)
            entries.pop(gone)[2].release()
        mesh, reports = run_steps(source_mesh(name), steps)
        entries[key] = (mesh, reports, renderer.upload(mesh))
    return entries[key]


def resident_truth(renderer, name: str):
    """A ground-truth mesh (`name` as loaded, no steps) and its TruthCache (measure_render's
    `truth_cache`), dropped with the resident mesh: the cells judged against that mesh from one
    camera share its reference buffers and line truth."""
    from toolkit.evaluation.measure import TruthCache

    gpu = resident(renderer, name, [])[2]
    return gpu, _WORKER["truths"].setdefault((name, ()), TruthCache())  # keyed as `resident` keys it


def evaluation_profile(experiment: Experiment) -> dict:
    """The reference profile the experiment scores against, with its target paintings' features
    when it names targets (what a cluster's client sends its workers)."""
    from toolkit.evaluation.references import load_profile, target_features

    profile = load_profile(experiment.evaluation.references or None)
    if experiment.evaluation.targets:
        profile["targets"] = target_features(experiment.evaluation.targets)
    return profile


def profile_for(experiment: Experiment) -> dict:
    settings = _profile_settings(experiment)
    if _WORKER.get("profile_settings") != settings or "profile" not in _WORKER:
        _WORKER.update(profile=evaluation_profile(experiment), profile_settings=settings)
    return _WORKER["profile"]


def on_gl_thread(fn: Callable[..., Any], *args: Any) -> Any:
    """Run `fn(*args)` on this process's one GL thread and return its result."""
    if "gl_thread" not in _WORKER:
        _WORKER["gl_thread"] = ThreadPoolExecutor(1, thread_name_prefix="sumie-gl")
    return _WORKER["gl_thread"].submit(fn, *args).result()
