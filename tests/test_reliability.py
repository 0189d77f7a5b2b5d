"""Runs you can trust: no stale results, no lost geometry, no hangs (the defects of the
'runs you can trust' issue, each with the case that showed it)."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from support import spawned_children

from toolkit.errors import ToolkitError
from toolkit.experiment.config import expand, load_experiment
from toolkit.experiment.runner import run_experiment
from toolkit.mesh.core import make_mesh, normalise
from toolkit.mesh.io import load_mesh

FIXTURES = Path(__file__).resolve().parent / "fixtures"
ONE_CELL = """
name = "one"
meshes = ["sphere-482"]
[render]
width = 64
height = 48
frames = 1
warmup = 0
[evaluation]
metrics = ["edges"]
"""


def _rows(out: Path) -> list[dict]:
    with (out / "metrics.csv").open() as f:
        return list(csv.DictReader(f))


# ---- silent wrong results ---------------------------------------------------------------

def test_resume_reruns_cells_whose_settings_changed(tmp_path):
    config = tmp_path / "one.toml"
    config.write_text(ONE_CELL)
    out = tmp_path / "out"
    first = run_experiment(load_experiment(config), out, quiet=True)
    changed = load_experiment(config, ["seed=1", "render.width=96"])
    assert expand(changed)[0].key != first[0]["key"]  # the key covers seed and render size
    again = run_experiment(changed, out, quiet=True)
    assert again[0]["key"] != first[0]["key"] and len(_rows(out)) == 1
    assert "seed = 1" in (out / "config.toml").read_text() and "width = 96" in (out / "config.toml").read_text()
    assert json.loads((out / "manifest.json").read_text())["wall"]["cells_run"] == 1  # it ran, not reused


def test_resume_reruns_cells_whose_mesh_file_changed(tmp_path):
    mesh = tmp_path / "tri.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    config = tmp_path / "file.toml"
    config.write_text(ONE_CELL.replace('"sphere-482"', f'"{mesh}"'))
    key = expand(load_experiment(config))[0].key
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 2 0\nf 1 2 3\n")
    assert expand(load_experiment(config))[0].key != key


@pytest.mark.parametrize("changed", ["tex.png", "lib.mtl"])
def test_resume_reruns_cells_whose_mesh_texture_or_material_changed(tmp_path, changed):
    # The key hashed the OBJ's bytes alone: a run after the texture (or the MTL naming it) changed
    # reused the render made with the old one.
    import cv2

    cv2.imwrite(str(tmp_path / "tex.png"), np.full((8, 8, 3), 40, np.uint8))
    (tmp_path / "lib.mtl").write_text("newmtl a\nmap_Kd tex.png\n")
    mesh = tmp_path / "tet.obj"
    mesh.write_text("mtllib lib.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\n"
                    "f 1/1 3/3 2/2\nf 1/1 2/2 4/3\nf 1/1 4/3 3/3\nf 2/2 3/3 4/3\n")
    config = tmp_path / "file.toml"
    config.write_text(ONE_CELL.replace('"sphere-482"', f'"{mesh}"'))
    key = expand(load_experiment(config))[0].key
    assert expand(load_experiment(config))[0].key == key  # nothing changed: the same key, reused
    if changed == "tex.png":
        cv2.imwrite(str(tmp_path / "tex.png"), np.full((8, 8, 3), 200, np.uint8))
    else:
        (tmp_path / "lib.mtl").write_text("newmtl a\nKd 1 0 0\nmap_Kd tex.png\n")
    assert expand(load_experiment(config))[0].key != key


def test_a_gltf_key_covers_its_external_buffers(tmp_path):
    # A .gltf keeps its geometry in .bin files beside it: the key hashed the JSON alone.
    import trimesh

    from toolkit.mesh.catalog import mesh_fingerprint

    for name, data in trimesh.exchange.gltf.export_gltf(trimesh.creation.box()).items():
        (tmp_path / name).write_bytes(data)
    gltf = tmp_path / "model.gltf"
    key = mesh_fingerprint(str(gltf))
    assert load_mesh(gltf).face_count == 12
    buffer = sorted(tmp_path.glob("*.bin"))[0]
    buffer.write_bytes(buffer.read_bytes()[:-4] + b"\0\0\0\0")
    assert mesh_fingerprint(str(gltf)) != key


def test_repair_keeps_the_roof_of_a_box_house_with_an_inner_ceiling():
    # 18 faces; the ceiling shares the roof's edges (non-manifold). Removing faces there took the
    # four roof faces away (Hausdorff 10% of the diagonal); splitting keeps every face in place.
    from toolkit.preprocessing.operations import op_repair
    from toolkit.preprocessing.quality import hausdorff_pct

    house = load_mesh(FIXTURES / "box_house.obj")
    repaired = op_repair(house, {})
    assert repaired.face_count == 18, (repaired.face_count, house.face_count)
    assert hausdorff_pct(house, repaired)[1] < 1e-3  # % of the diagonal: sampling noise only (was 10%)


def test_repair_refuses_to_remove_visible_surface(monkeypatch):
    # Forced back to the old face-removing filter, the bound catches the lost roof.
    import pymeshlab

    from toolkit.preprocessing.operations import op_repair

    original = pymeshlab.MeshSet.meshing_repair_non_manifold_edges
    monkeypatch.setattr(pymeshlab.MeshSet, "meshing_repair_non_manifold_edges",
                        lambda self, **kw: original(self, method="Remove Faces"))
    with pytest.raises(ToolkitError, match=r"would move the surface by .*bound 0.5%"):
        op_repair(load_mesh(FIXTURES / "box_house.obj"), {})


def torus_96():
    import open3d as o3d

    t = o3d.geometry.TriangleMesh.create_torus(torus_radius=1.0, tube_radius=0.4, radial_resolution=12,
                                               tubular_resolution=8)
    return normalise(make_mesh("torus-96", np.asarray(t.vertices), np.asarray(t.triangles)))


def test_one_lowpoly_recipe_smooths_curves_and_keeps_creases():
    from toolkit.mesh.catalog import get_mesh
    from toolkit.preprocessing.recipes import recipe_steps, run_steps

    fix = recipe_steps("lowpoly-fix")
    torus, torus_reports = run_steps(torus_96(), fix, use_cache=False)  # 45-degree bends: curvature
    house_in = load_mesh(FIXTURES / "box_house.obj")
    house, _ = run_steps(house_in, fix, use_cache=False)                 # right angles: creases
    plane, plane_reports = run_steps(get_mesh("cartoon-airplane"), fix, use_cache=False)
    assert torus.face_count == 192 * 16 and torus.vertex_count == torus.position_count  # subdivided, smooth
    assert house.face_count == 18 and np.allclose(np.unique(house.vertices, axis=0),
                                                  np.unique(house_in.vertices, axis=0))
    # Flat-shaded house: every corner's normal is its face's normal.
    from toolkit.mesh.core import face_normals

    fn = face_normals(house.vertices, house.faces)
    assert np.allclose(house.normals[house.faces], fn[:, None, :].astype(np.float32), atol=1e-5)
    # The airplane's boxes keep their crease-split normals while its round parts are subdivided.
    assert plane.vertex_count > plane.position_count and plane.face_count > 2016
    assert max(r.hausdorff_max_pct for r in plane_reports) < 0.5


def test_a_flat_shaded_export_keeps_its_normals_and_crease_lines(gl, small_renderer):
    from toolkit.camera import Camera, Light
    from toolkit.evaluation.measure import measure_render
    from toolkit.rendering.style import Style

    cube = load_mesh(FIXTURES / "flat_cube.obj")  # 8 v, one vn per face, quads, s 0
    assert cube.normals_from == "file" and cube.vertex_count == 24 and cube.face_count == 12
    positions, inverse = np.unique(cube.vertices, axis=0, return_inverse=True)
    blob = make_mesh("blob", positions, inverse.reshape(-1)[cube.faces])  # what recomputed normals made of it
    style = Style(unlit_outline=0.0, lit_outline=0.0, depth_prepass=True, screen_edges=True, line_width=2.0)
    camera = Camera(yaw=35, pitch=25, distance=2.0)
    recall = []
    for mesh in (cube, blob):
        gpu = small_renderer.upload(mesh)
        image = small_renderer.render(gpu, style, camera)
        recall.append(measure_render(small_renderer, gpu, gpu, image, style, camera, Light(),
                                     metrics=("edges",))["edge_recall"])
        gpu.release()
    # Measured at 160x120: 0.964 with the file's normals, 0.643 smooth (the inner creases vanish).
    assert recall[0] >= 0.9 and recall[1] < 0.75


def test_smoothing_groups_split_normals_between_groups(tmp_path):
    v = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\n"
    (tmp_path / "one.obj").write_text(v + "s 1\nf 1 2 3 4\nf 1 2 6 5\n")
    (tmp_path / "two.obj").write_text(v + "s 1\nf 1 2 3 4\ns 2\nf 1 2 6 5\n")
    one, two = load_mesh(tmp_path / "one.obj"), load_mesh(tmp_path / "two.obj")
    assert one.normals_from == two.normals_from == "smoothing groups"
    assert one.vertex_count == 6 and two.vertex_count == 8  # the shared edge splits between groups


def test_preprocess_writes_the_input_coordinates(tmp_path):
    from toolkit.cli.main import main

    out = tmp_path / "house.ply"
    assert main(["preprocess", str(FIXTURES / "box_house.obj"), str(out), "--step", "repair"]) == 0
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(out))
    v = ms.current_mesh().vertex_matrix()
    assert np.allclose(v.min(0), [-1, 0, -1], atol=1e-5) and np.allclose(v.max(0), [1, 1.8, 1], atol=1e-5)


def test_a_texture_over_the_gl_limit_is_scaled_not_black(gl, small_renderer):
    from toolkit.rendering.texture_set import fit_texture

    wide = np.zeros((4, 40, 3), np.uint8)
    wide[:, 20:] = 255
    with pytest.warns(UserWarning, match="exceeds the GL limit of 16"):
        fitted = fit_texture(wide, 16)
    assert fitted.shape == (2, 16, 3) and fitted[:, :7].max() == 0 and fitted[:, 9:].min() == 255
    limit = int(small_renderer.ctx.info["GL_MAX_TEXTURE_SIZE"])
    assert fit_texture(wide, limit) is wide


# ---- hangs and unbounded work ----------------------------------------------------------

def test_a_killed_worker_ends_the_run_with_one_error_and_keeps_finished_cells(tmp_path):
    config = tmp_path / "many.toml"
    slow = ONE_CELL.replace("width = 64", "width = 640").replace("height = 48", "height = 480").replace(
        'metrics = ["edges"]', 'metrics = ["edges", "shading", "leak"]')  # cells of about a second
    config.write_text(slow.replace("[render]", '[sweep]\n"style.wobble" = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, '
                                   '0.7, 0.8, 0.9, 1.0, 0.05, 0.15, 0.25, 0.35, 0.45]\n[render]'))
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    proc = subprocess.Popen([sys.executable, "-m", "toolkit", "run", str(config), "--out", str(out), "--workers", "2",
                             "--quiet"], stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and not list((out / "cells").glob("*.json")):
        time.sleep(0.2)
    children = spawned_children(proc.pid)
    assert children, "no worker processes found"
    os.kill(children[0], signal.SIGKILL)
    try:
        _, err = proc.communicate(timeout=240)  # it must end, not hang
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("the run hung after its worker was killed")
    lines = [line for line in err.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and "a worker process died" in lines[0], err
    kept = list((out / "cells").glob("*.json"))
    assert kept and not (out / ".lock").exists()
    rows = run_experiment(load_experiment(config), out, quiet=True)  # resumes to completion
    assert len(rows) == 16


def test_a_second_run_into_the_same_folder_is_refused(tmp_path):
    config = tmp_path / "one.toml"
    config.write_text(ONE_CELL)
    out = tmp_path / "out"
    out.mkdir()
    (out / ".lock").write_text(str(os.getpid()))  # a live run holds the folder
    with pytest.raises(ToolkitError, match=r"another run \(pid \d+\) is writing here"):
        run_experiment(load_experiment(config), out, quiet=True)
    (out / ".lock").write_text("999999999")  # a run that died: its lock is stale and taken over
    assert len(run_experiment(load_experiment(config), out, quiet=True)) == 1
    assert not (out / ".lock").exists()


def test_concurrent_atomic_writes_use_distinct_temporaries(tmp_path):
    from toolkit.files import atomic_path

    target = tmp_path / "main.png"
    with atomic_path(target) as a, atomic_path(target) as b:
        assert a != b and a.parent == b.parent == tmp_path
        a.write_text("a")
        b.write_text("b")
    assert target.read_text() in ("a", "b") and sorted(p.name for p in tmp_path.iterdir()) == ["main.png"]


def test_released_renderers_do_not_accumulate_memory(gl, ctx):
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.renderer import Renderer
    from toolkit.rendering.style import Style

    def rss_mib() -> float:
        return int(Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20

    mesh = get_mesh("sphere-482")
    style = Style(depth_prepass=True, screen_edges=True, bleed=1.0)
    with Renderer(ctx, 512, 384) as warm:  # first use compiles and caches what every renderer shares
        gpu = warm.upload(mesh)
        warm.render(gpu, style, Camera())
        gpu.release()
    start = rss_mib()
    for _ in range(12):
        with Renderer(ctx, 512, 384) as renderer:
            gpu = renderer.upload(mesh)
            renderer.render(gpu, style, Camera())
            gpu.release()
    # Unreleased, each cost about 31 MiB here (12 -> about 370 MiB); released, a few MiB in all.
    assert rss_mib() - start < 80


def test_the_budget_check_counts_the_subdivisions_an_operation_will_make():
    # lowpoly-fix leaves the 1.7M-face airplane alone (its edges are already under 8 px), so it is
    # not refused; subdividing it three times would make 109M faces and is.
    from toolkit.mesh.catalog import get_mesh
    from toolkit.preprocessing.operations import Step
    from toolkit.preprocessing.recipes import check_budget, recipe_steps

    dense = get_mesh("cartoon-airplane-855k")
    check_budget(dense, recipe_steps("lowpoly-fix"))
    with pytest.raises(ToolkitError, match="step subdivide: would make about 109"):
        check_budget(dense, [Step("subdivide", {"iterations": 3})])


def test_atomic_files_get_the_usual_permissions(tmp_path):
    from toolkit.files import write_text_atomic

    write_text_atomic(tmp_path / "table.csv", "a\n")
    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "table.csv").stat().st_mode & 0o777 == 0o666 & ~umask
