"""Engines: a local Dask cluster gives the rows a local run gives, inputs travel by content,
a worker lost mid-cell is retried and reported, and devices and addresses fail clearly."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from support import TIMING, TINY, spawned_children

from toolkit.errors import ToolkitError
from toolkit.experiment.config import load_experiment
from toolkit.experiment.engines import Engine
from toolkit.experiment.runner import run_experiment


def _rows(out: Path) -> list[dict]:
    with (out / "metrics.csv").open() as f:
        return [{k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader(f)]


def test_a_two_worker_dask_cluster_gives_the_rows_of_a_local_run(tmp_path):
    config = tmp_path / "tiny.toml"
    config.write_text(TINY)
    experiment = load_experiment(config)
    run_experiment(experiment, tmp_path / "local", quiet=True)
    run_experiment(experiment, tmp_path / "dask", quiet=True, engine=Engine("dask", workers=2))
    assert _rows(tmp_path / "dask") == _rows(tmp_path / "local")
    assert len(list((tmp_path / "dask" / "renders").glob("*.png"))) == 8  # thumbnails came back over the wire
    # Resuming on the other engine reuses every cell (same keys): nothing is re-run.
    rows = run_experiment(experiment, tmp_path / "dask", quiet=True)
    assert len(rows) == 8


def test_handed_in_meshes_replace_the_workers_own_files():
    from toolkit.experiment.worker import _WORKER, install_inputs, source_mesh
    from toolkit.mesh.catalog import get_mesh

    sphere = get_mesh("sphere-482")
    saved = dict(_WORKER)
    try:
        install_inputs({"/nowhere/on/this/worker.obj": sphere})
        assert source_mesh("/nowhere/on/this/worker.obj") is sphere  # never opened: it came by content
    finally:
        _WORKER.clear()
        _WORKER.update(saved)


def test_a_cluster_worker_lost_mid_cell_is_retried_and_reported(tmp_path):
    config = tmp_path / "many.toml"
    config.write_text(TINY.replace("width = 96", "width = 480").replace("height = 72", "height = 360")
                      .replace('"style.wobble" = [0.0, 1.0]', '"style.wobble" = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]'))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "toolkit", "run", str(config), "--out", str(out),
                             "--engine", "dask", "--workers", "2", "--quiet"], stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONWARNINGS": "ignore"})
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and len(list((out / "cells").glob("*.json"))) < 2:
        time.sleep(0.05)
    workers = spawned_children(proc.pid)
    assert len(workers) == 2, "expected two spawned worker processes"
    os.kill(workers[0], signal.SIGKILL)  # both workers are busy: this one dies mid-cell
    try:
        _, err = proc.communicate(timeout=300)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("the run hung after a worker was killed")
    assert proc.returncode == 0, err
    assert len(list((out / "cells").glob("*.json"))) == 24  # every cell finished, none lost
    retried = [line for line in err.splitlines() if "lost mid-cell" in line]
    assert len(retried) == 1 and "rescheduled on another worker" in retried[0], err


def _a_context_opens() -> None:
    """A GL 3.3+ context is made (and released) under the current environment."""
    from toolkit.rendering.gl import create_context

    ctx = create_context()
    assert ctx.version_code >= 330
    ctx.release()


def test_the_egl_device_variable_picks_the_device_and_a_missing_one_is_one_error(monkeypatch):
    from toolkit.rendering.gl import create_context

    monkeypatch.setenv("SUMIE_EGL_DEVICE", "0")
    _a_context_opens()
    monkeypatch.setenv("SUMIE_EGL_DEVICE", "99")
    with pytest.raises(ToolkitError, match="EGL device 99"):
        create_context()
    monkeypatch.setenv("SUMIE_EGL_DEVICE", "gpu0")
    with pytest.raises(ToolkitError, match="SUMIE_EGL_DEVICE"):
        create_context()


def test_a_context_names_its_gl_libraries_and_glcontexts_variables_still_override_them(monkeypatch):
    # glcontext looked libGL and libEGL up by ctypes.util.find_library, which ran `ldconfig -p`
    # twice in every process (6 ms of a 0.45 s start): the sonames are given instead.
    import ctypes.util

    from toolkit.rendering.gl import create_context

    def no_lookup(name):
        raise AssertionError(f"find_library({name!r}) called")

    monkeypatch.setattr(ctypes.util, "find_library", no_lookup)
    _a_context_opens()
    monkeypatch.setenv("GLCONTEXT_LINUX_LIBEGL", "libno-such-egl.so.9")
    with pytest.raises(ToolkitError, match="cannot create a headless EGL context"):
        create_context()


@pytest.mark.parametrize("args, message", [
    (["--engine", "local", "--address", "tcp://127.0.0.1:9"], "--address and --egl-devices need --engine dask"),
    (["--engine", "dask", "--egl-devices", "0,0"], "expected distinct indices"),
    (["--engine", "ray"], "invalid choice: 'ray'"),
])
def test_bad_engine_arguments_are_one_line(tmp_path, args, message):
    config = tmp_path / "tiny.toml"
    config.write_text(TINY)
    proc = subprocess.run([sys.executable, "-m", "toolkit", "run", str(config), "--out", str(tmp_path / "o"), *args],
                          capture_output=True, text=True, check=False)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and message in lines[0], proc.stderr
    assert not (tmp_path / "o" / "cells").exists()


def test_an_unreachable_scheduler_is_one_error_naming_it(tmp_path):
    config = tmp_path / "tiny.toml"
    config.write_text(TINY)
    with pytest.raises(ToolkitError, match=r"--address tcp://127\.0\.0\.1:9.*cannot reach"):
        run_experiment(load_experiment(config), tmp_path / "o", quiet=True,
                       engine=Engine("dask", address="tcp://127.0.0.1:9"))
    assert not list((tmp_path / "o").glob("cells/*.json"))


def test_one_worker_per_listed_egl_device_renders(tmp_path):
    config = tmp_path / "tiny.toml"
    config.write_text(TINY.replace('recipes = ["none", "lowpoly-fix"]', 'recipes = ["none"]'))
    rows = run_experiment(load_experiment(config), tmp_path / "o", quiet=True,
                          engine=Engine("dask", egl_devices=(0,)))
    assert len(rows) == 4 and all(np.isfinite(r["edge_f1"]) for r in rows)


SCENE = """
[effects]
depth_prepass = true
[[object]]
mesh = "{mesh}"
position = [-0.4, 0.0, 0.0]
scale = 0.5
[[object]]
mesh = "sphere-482"
position = [0.5, 0.0, -0.5]
scale = 0.4
"""


def _scene_config(tmp_path: Path, mesh: str = "cartoon-airplane") -> Path:
    scene = tmp_path / "pair.toml"
    scene.write_text(SCENE.format(mesh=mesh))
    config = tmp_path / "scene.toml"
    config.write_text(TINY.replace('meshes = ["sphere-482", "cartoon-airplane"]', f'meshes = ["{scene}"]')
                      .replace('recipes = ["none", "lowpoly-fix"]', 'recipes = ["none"]'))
    return config


def test_scene_cells_measure_every_placed_object_and_run_the_same_on_a_cluster(tmp_path):
    from toolkit.mesh.catalog import get_mesh

    experiment = load_experiment(_scene_config(tmp_path))
    local = run_experiment(experiment, tmp_path / "local", quiet=True)
    run_experiment(experiment, tmp_path / "dask", quiet=True, engine=Engine("dask", workers=2))
    assert _rows(tmp_path / "dask") == _rows(tmp_path / "local")  # the scene file travelled as data
    assert {r["faces"] for r in local} == {get_mesh("cartoon-airplane").face_count + get_mesh("sphere-482").face_count}
    assert all(0.2 < r["edge_f1"] <= 1.0 and r["coverage"] > 0.01 for r in local)


def test_a_changed_mesh_inside_a_scene_is_another_cell(tmp_path):
    from toolkit.experiment.config import expand

    mesh = tmp_path / "part.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    config = _scene_config(tmp_path, str(mesh))
    before = [c.key for c in expand(load_experiment(config))]
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 1\nf 1 2 3\n")
    assert not set(before) & {c.key for c in expand(load_experiment(config))}


def test_a_face_sweep_over_a_scene_is_refused_naming_the_key(tmp_path):
    config = _scene_config(tmp_path)
    config.write_text(config.read_text().replace('"style.wobble" = [0.0, 1.0]', '"preprocess.faces" = [500]'))
    with pytest.raises(ToolkitError, match="sweep: a face sweep needs meshes, not scenes"):
        load_experiment(config)


def test_a_run_joins_a_running_scheduler_by_address(tmp_path):
    from distributed import LocalCluster

    config = tmp_path / "tiny.toml"
    config.write_text(TINY.replace('recipes = ["none", "lowpoly-fix"]', 'recipes = ["none"]'))
    experiment = load_experiment(config)
    run_experiment(experiment, tmp_path / "local", quiet=True)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        run_experiment(experiment, tmp_path / "joined", quiet=True, engine=Engine("dask", address=cluster.scheduler_address))
    assert _rows(tmp_path / "joined") == _rows(tmp_path / "local")


def test_the_manifest_names_the_gl_renderer_of_the_workers(tmp_path):
    import json

    config = tmp_path / "tiny.toml"
    config.write_text(TINY.replace('recipes = ["none", "lowpoly-fix"]', 'recipes = ["none"]'))
    run_experiment(load_experiment(config), tmp_path / "o", quiet=True, engine=Engine("dask", workers=2))
    manifest = json.loads((tmp_path / "o" / "manifest.json").read_text())
    assert manifest["engine"] == "dask" and manifest["workers"] == 2
    assert manifest["gl_workers"] and all(r == manifest["gl"]["GL_RENDERER"] for r in manifest["gl_workers"])
