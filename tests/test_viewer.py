"""The viewer: key logic without a window, then a real window under Xvfb in its own process."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import cv2
import numpy as np
import pytest

from toolkit.camera import Camera, Light
from toolkit.rendering.style import Style
from toolkit.viewer.state import LIGHT_STEP_DEG, STEP_DEG, ViewState

HERE = Path(__file__).parent


def test_the_panel_has_a_control_for_every_style_key():
    # The ink look's keys were missing, and the panel rebuilt the style from its controls alone,
    # so opening the viewer reset them to the faithful defaults.
    import warnings

    pytest.importorskip("imgui_bundle")
    from toolkit.rendering.style import STYLE_FIELDS

    with warnings.catch_warnings():  # moderngl_window's PyGLM import warns of its own deprecation
        warnings.simplefilter("ignore")
        from toolkit.viewer.app import GROUPS

    listed = [name for names in GROUPS.values() for name in names]
    assert sorted(listed) == sorted(STYLE_FIELDS)


def test_dissertation_keys_move_camera_light_and_mesh():
    state = ViewState()
    for char in "ddw":
        assert state.key(char)
    assert state.camera.yaw == pytest.approx(Camera().yaw + 2 * STEP_DEG)
    assert state.camera.pitch == pytest.approx(Camera().pitch + STEP_DEG)
    state.key("l")
    angle = np.degrees(np.arctan2(state.light.position[0], state.light.position[2]))
    start = np.degrees(np.arctan2(Light().position[0], Light().position[2]))
    assert (angle - start) % 360 == pytest.approx(LIGHT_STEP_DEG)
    state.key("r")
    state.wheel(2)
    assert state.model_yaw == 15.0 and state.camera.distance == pytest.approx(Camera().distance * 0.81)
    state.key("R")
    assert (state.camera.yaw, state.camera.pitch, state.model_yaw) == (Camera().yaw, Camera().pitch, 0.0)
    assert not state.key("x")


def test_saved_settings_round_trip_into_cli_and_config(tmp_path):
    state = ViewState(style=Style(wobble=0.5, cel_shader=False))
    state.key("d")
    assert "--set wobble=0.5" in state.set_line() and "--set cel_shader=false" in state.set_line()
    snippet = state.toml()
    config = tmp_path / "from_viewer.toml"
    config.write_text('meshes = ["sphere-482"]\n' + snippet)
    from toolkit.experiment.config import expand, load_experiment

    cell = expand(load_experiment(config))[0]
    assert cell.style.wobble == 0.5 and cell.view["yaw"] == pytest.approx(Camera().yaw + STEP_DEG)
    assert tomllib.loads(snippet)["light"]["position"] == list(Light().position)


def test_hot_reload_keeps_old_program_on_error(gl, tmp_path):
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.renderer import Renderer
    from toolkit.rendering.shaders import SHADER_DIR

    shaders = tmp_path / "shaders"
    shutil.copytree(SHADER_DIR, shaders)
    renderer = Renderer(gl, 96, 72, shader_dir=shaders)
    gpu = renderer.upload(get_mesh("sphere-482"))
    before = renderer.render(gpu, Style(), Camera())
    frag = shaders / "sumie.frag"
    frag.write_text(frag.read_text().replace("float n_dot_v = dot(v, n);", "float n_dot_v = dot(v, n) + oops;"))
    error = renderer.programs.reload()
    assert error is not None and "sumie.frag:" in error and "oops" in error
    line = int(error.split("sumie.frag:")[1].split(":")[0])
    assert "oops" in frag.read_text().splitlines()[line - 1]  # file:line points at the bad line
    assert np.array_equal(renderer.render(gpu, Style(), Camera()), before)  # old program kept
    frag.write_text(frag.read_text().replace(" + oops", " * 1.0"))
    assert renderer.programs.reload() is None


@pytest.fixture(scope="module")
def display():
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb not installed (scripts/setup.sh installs it)")
    pytest.importorskip("moderngl_window")
    # -displayfd: Xvfb picks a free display number and writes it to us once it is ready.
    proc = subprocess.Popen(["Xvfb", "-displayfd", "1", "-screen", "0", "800x600x24", "-nolisten", "tcp"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    number = proc.stdout.readline().strip()
    if not number:
        proc.kill()
        pytest.fail("Xvfb did not start")
    yield f":{number}"
    proc.terminate()
    proc.wait(timeout=10)


def _session(display: str, out: Path, keys: str, frames: int = 2, preset: str = "faithful") -> dict:
    env = {**os.environ, "DISPLAY": display}
    subprocess.run([sys.executable, str(HERE / "viewer_session.py"), str(out), keys, str(frames), preset],
                   env=env, check=True, capture_output=True, timeout=180)
    return json.loads((out / "state.json").read_text())


def test_window_opens_and_keys_move_the_camera(display, tmp_path):
    from toolkit.viewer.app import PANEL_WIDTH

    state = _session(display, tmp_path, "ddwlr")
    assert state["size"] == [480, 360] and state["window"] == [480 + PANEL_WIDTH, 360]  # the panel is beside
    assert state["yaw"] == pytest.approx(Camera().yaw + 2 * STEP_DEG)
    assert state["pitch"] == pytest.approx(Camera().pitch + STEP_DEG)
    assert state["model_yaw"] == 15.0
    state = _session(display, tmp_path, "ddwR")
    assert (state["yaw"], state["pitch"]) == (Camera().yaw, Camera().pitch)


@pytest.mark.parametrize("preset", ["faithful", "ink"])
def test_window_scene_equals_offscreen_render(display, tmp_path, ctx, preset):
    # The ink preset (any style with screen-space passes) showed black outside the object's
    # rectangle in the window: the last pass's scissor clipped the blit to the window.
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.presets import preset_style
    from toolkit.rendering.renderer import Renderer
    state = _session(display, tmp_path, "dd", frames=3, preset=preset)
    window = cv2.imread(str(tmp_path / "window.png"))[:, :, ::-1]
    offscreen = Renderer(ctx, 480, 360)
    camera = Camera(yaw=state["yaw"], pitch=state["pitch"], distance=state["distance"])
    expected = offscreen.render(offscreen.upload(get_mesh("sphere-482")), preset_style(preset), camera, Light())
    diff = np.abs(window.astype(int) - expected).max(-1)  # the whole render: the panel covers none of it
    assert (diff > 8).mean() <= 0.005  # the golden-image tolerance


def test_cli_screenshot_after_frames(display, tmp_path):
    out = tmp_path / "shot.png"
    env = {**os.environ, "DISPLAY": display}
    subprocess.run([sys.executable, "-m", "toolkit", "view", "sphere-482", "--width", "320", "--height", "240",
                    "--screenshot", str(out), "--after", "2", "--set", "wobble=0.3"],
                   env=env, check=True, capture_output=True, timeout=180)
    assert cv2.imread(str(out)).shape == (240, 320, 3)
    assert "--set wobble=0.3" in out.with_suffix(".set.txt").read_text()
    assert "wobble = 0.3" in out.with_suffix(".toml").read_text()


def test_toolkit_imports_without_the_viewer_extra():
    code = ("import sys, toolkit.cli, toolkit.rendering.renderer, toolkit.experiment.runner, toolkit.report.build; "
            "sys.exit(1 if 'moderngl_window' in sys.modules or 'imgui_bundle' in sys.modules else 0)")
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_view_without_a_display_is_one_clear_error(monkeypatch, capsys):
    pytest.importorskip("moderngl_window")
    from toolkit.cli.main import main

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", "sphere-482"]) == 2
    assert "no display" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["view", str(HERE / "fixtures" / "hostile" / "nan.obj")], "vertex position is NaN"),
    (["view", "sphere-482", "--recipe", "nope"], "unknown recipe"),
])
def test_view_of_a_bad_mesh_or_recipe_is_one_line_before_a_window_opens(display, argv, message):
    # The window opened first (moderngl_window's INFO lines on stderr), then the mesh failed.
    done = subprocess.run([sys.executable, "-m", "toolkit", *argv], env={**os.environ, "DISPLAY": display},
                          capture_output=True, text=True, timeout=120)
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2 and len(lines) == 1 and message in lines[0], done.stderr


def test_a_window_start_logs_nothing_at_the_default_verbosity(display, tmp_path):
    out = tmp_path / "shot.png"
    done = subprocess.run([sys.executable, "-m", "toolkit", "view", "sphere-482", "--width", "64", "--height", "48",
                           "--screenshot", str(out), "--after", "2"], env={**os.environ, "DISPLAY": display},
                          capture_output=True, text=True, timeout=180)
    assert done.returncode == 0 and out.is_file(), done.stderr
    assert " - INFO - " not in done.stderr + done.stdout, done.stderr  # its log lines' level field


def test_view_on_a_display_no_server_answers_is_one_clear_error():
    # DISPLAY set to a display with no X server (a closed Xvfb, a stale ssh -X) ended in pyglet's
    # NoSuchDisplayException traceback.
    pytest.importorskip("moderngl_window")
    env = {**os.environ, "DISPLAY": ":987"}
    env.pop("WAYLAND_DISPLAY", None)
    proc = subprocess.run([sys.executable, "-m", "toolkit", "view", "sphere-482"], env=env, capture_output=True,
                          text=True, timeout=120)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert "cannot connect to the display DISPLAY=':987' names" in lines[0]
