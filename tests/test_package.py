"""The toolkit as others get it: a wheel installed into a fresh venv, used from another folder,
and the three-line API as a notebook would call it."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
CLEAN_ENV = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # nothing may point back at the checkout


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """A fresh venv with the built wheel installed; dependencies come from the test's own
    environment through a .pth line (its editable hook is not loaded there, so `toolkit` can
    only be the installed copy)."""
    tmp = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w",
                    str(tmp / "dist"), str(ROOT)], check=True, capture_output=True)
    wheel = next((tmp / "dist").glob("sumie_toolkit-*.whl"))
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "--no-deps", "--no-index", str(wheel)], check=True,
                   capture_output=True, env=CLEAN_ENV)
    # After the install: the dependencies' folder also holds the checkout's editable dist-info,
    # which would make pip skip the wheel as "already installed".
    site = next((venv / "lib").glob("python3*/site-packages"))
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return venv


def test_the_wheel_renders_from_outside_the_checkout(installed, tmp_path):
    out = tmp_path / "x.png"
    done = subprocess.run([str(installed / "bin" / "sumie"), "render", "sphere-482", "-o", str(out), "--width", "128",
                           "--height", "96"], cwd=tmp_path, capture_output=True, text=True, env=CLEAN_ENV)
    assert done.returncode == 0, done.stderr
    import cv2

    image = cv2.imread(str(out))
    assert image.shape == (96, 128, 3) and image.min() < 60 and image.max() > 200  # ink on paper, not black
    version = subprocess.run([str(installed / "bin" / "sumie"), "--version"], capture_output=True, text=True,
                             env=CLEAN_ENV)
    assert version.stdout.strip() == "sumie 0.1.0"


def test_the_three_line_api_from_a_notebook_like_script(installed, tmp_path):
    script = (
        "import toolkit, numpy as np\n"
        "img = toolkit.render('bunny', width=160, height=120, style={'screen_edges': True}).image\n"
        "print(toolkit.__file__)\n"
        "print(img.shape, img.dtype, int(img.min()), int(img.max()))\n"
        "print(len(toolkit.render('sphere-482', width=64, height=48)._repr_png_()) > 100)\n"
    )
    done = subprocess.run([str(installed / "bin" / "python"), "-c", script], cwd=tmp_path, capture_output=True,
                          text=True, env=CLEAN_ENV)
    assert done.returncode == 0, done.stderr
    where, shape, png = done.stdout.strip().splitlines()
    assert str(installed) in where  # the installed copy, not the checkout
    assert shape.startswith("(120, 160, 3) uint8") and png == "True"


def test_api_takes_the_meshes_users_hold(gl):
    import open3d as o3d

    import toolkit

    sphere = o3d.geometry.TriangleMesh.create_sphere(resolution=20)
    sphere.compute_vertex_normals()
    by_open3d = toolkit.render(sphere, width=64, height=48).image
    by_arrays = toolkit.render((np.asarray(sphere.vertices), np.asarray(sphere.triangles)), width=64, height=48).image
    assert by_open3d.shape == (48, 64, 3)
    assert np.abs(by_open3d.astype(int) - by_arrays).mean() < 2  # the same sphere, normals from open3d or ours
    by_name = toolkit.render("sphere-482", width=64, height=48)
    with toolkit.Renderer(toolkit.create_context(), 64, 48) as renderer:  # the long path: same pixels
        gpu = renderer.upload(toolkit.as_mesh("sphere-482"))
        long_path = renderer.render(gpu, by_name.style, by_name.camera)  # the ink preset, framed
        gpu.release()
    assert np.array_equal(by_name.image, long_path)
    import trimesh

    tm = trimesh.Trimesh(np.asarray(sphere.vertices), np.asarray(sphere.triangles))
    by_trimesh = toolkit.render(tm, width=64, height=48).image
    assert np.abs(by_trimesh.astype(int) - by_arrays).mean() < 2
    with pytest.raises(toolkit.ToolkitError, match="cannot use a dict"):
        toolkit.as_mesh({"vertices": []})


def test_api_takes_a_trimesh_scene_as_its_meshes_placed(gl):
    # trimesh.load of a glTF gives a Scene: as_mesh ended in an AttributeError ('Scene' object
    # has no attribute 'vertices'), and a point cloud or a path in another.
    import trimesh

    import toolkit

    box, ball = trimesh.creation.box(), trimesh.creation.icosphere()
    ball.apply_translation([2.0, 0.0, 0.0])
    mesh = toolkit.as_mesh(trimesh.Scene([box, ball]))
    assert mesh.face_count == len(box.faces) + len(ball.faces)
    np.testing.assert_allclose(mesh.vertices.max(0) - mesh.vertices.min(0), [1.0, 2 / 3.5, 2 / 3.5], atol=1e-6)
    for bad in (trimesh.PointCloud(np.eye(3)), trimesh.Scene([trimesh.PointCloud(np.eye(3))])):
        with pytest.raises(toolkit.ToolkitError, match="cannot use a PointCloud"):
            toolkit.as_mesh(bad)


def test_api_evaluate_and_preprocess(gl):
    import toolkit

    scores = toolkit.evaluate(toolkit.render("cow", width=160, height=120))
    assert 0.0 <= scores["painting_likeness"] <= 1.0 and 0.0 < scores["coverage"] < 1.0
    mesh, reports = toolkit.preprocess("sphere-482", recipe="lowpoly-fix")
    assert mesh.face_count == 15360 and [r.op for r in reports] == ["repair", "lowpoly_shading"]


@pytest.mark.parametrize("kwargs, message", [
    ({"seed": -1}, "seed: expected an int in 0..2\\^32-1, got -1"),  # was a ValueError from NumPy
    ({"camera": 5}, "camera: expected a Camera or a dict"),  # was a TypeError
    ({"camera": {"zoom": 2}}, "camera.zoom: unknown camera key"),
    # These were a ValueError, TypeErrors, or a light of the string's characters
    ({"style": "ink"}, "style: expected a Style or a dict of style keys, got 'ink' \\(a preset is named by preset"),
    ({"width": 64.5}, "width: expected an int of pixels, got 64.5"),
    ({"height": "48"}, "height: expected an int of pixels, got '48'"),
    ({"light": "1,2,3"}, "light: expected an \\(x, y, z\\) position, got '1,2,3'"),
    ({"light": 5}, "light: expected an \\(x, y, z\\) position, got 5"),
])
def test_api_render_refuses_bad_arguments_with_one_error(kwargs, message):
    import toolkit

    with pytest.raises(toolkit.ToolkitError, match=message):
        toolkit.render("sphere-482", **{"width": 64, "height": 48, **kwargs})


def test_api_preprocess_takes_one_step_as_its_string_and_run_names_a_config_that_is_no_path(gl):
    # A step given as a string was parsed character by character ("step d: unknown operation");
    # a dict given as the config was a TypeError from pathlib.
    import toolkit

    one, _ = toolkit.preprocess("sphere-482", steps="decimate:faces=100")
    listed, _ = toolkit.preprocess("sphere-482", steps=["decimate:faces=100"])
    assert one.face_count == listed.face_count == 100
    with pytest.raises(toolkit.ToolkitError, match="config: expected the path of a config .toml, got a dict"):
        toolkit.run({"meshes": ["sphere-482"]})


def test_api_evaluate_reads_array_images_as_image_files_are_read(gl, tmp_path):
    """RGBA lies over white paper, file or array alike; uint16 is cut to 8 bits, not clipped
    white; empty and NaN images are one error (they were a ValueError, a ZeroDivisionError, and
    a silent score of a black frame)."""
    import toolkit
    from toolkit.images import read_rgb, write_png

    rgb = toolkit.render("cow", width=160, height=120).image
    rgba = np.dstack([rgb, np.full(rgb.shape[:2], 128, np.uint8)])
    write_png(tmp_path / "rgba.png", rgba)
    half = np.rint(rgb * (128 / 255) + 255 * (127 / 255)).astype(np.uint8)  # halfway to white
    assert np.abs(read_rgb(tmp_path / "rgba.png").astype(int) - half).max() <= 1  # the file path's reading, the reference
    assert toolkit.evaluate(rgba) == toolkit.evaluate(tmp_path / "rgba.png") != toolkit.evaluate(rgb)
    assert toolkit.evaluate(rgb.astype(np.uint16) * 257) == toolkit.evaluate(rgb)
    for bad, message in ((np.zeros((0, 0, 3), np.uint8), "empty"), (np.full((48, 64, 3), np.nan), "NaN"),
                         (np.zeros((48, 64, 2), np.uint8), "got shape \\(48, 64, 2\\)"),
                         (np.zeros((48, 64, 3), np.int32), "expected uint8, uint16 or float")):
        with pytest.raises(toolkit.ToolkitError, match=message):
            toolkit.evaluate(bad)
