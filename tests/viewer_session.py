"""Drive the viewer in a real window (run by test_viewer.py in its own process under Xvfb):
press keys through the window's key handler, render frames, save a screenshot and the state."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import moderngl_window as mglw
from moderngl_window.context.base.keys import KeyModifiers

from toolkit.camera import Camera, Light
from toolkit.rendering.presets import preset_style
from toolkit.viewer.app import configured


def main(out: Path, keys: str, frames: int, preset: str = "faithful") -> None:
    options = argparse.Namespace(width=480, height=360, mesh="sphere-482", recipe=None, style=preset_style(preset),
                                 camera=Camera(), light=Light(), no_panel=False, textures={}, seed=0)
    config = mglw.create_window_config_instance(configured(options), args=["--window", "pyglet"])
    wnd = config.wnd
    for char in keys:
        mods = KeyModifiers()
        mods.shift = char.isupper()
        key = getattr(wnd.keys, char.upper())
        config.on_key_event(key, wnd.keys.ACTION_PRESS, mods)
        config.on_key_event(key, wnd.keys.ACTION_RELEASE, mods)
    for i in range(frames):
        wnd.use()
        wnd.render(i / 30, 1 / 30)
        wnd.swap_buffers()
    wnd.use()
    wnd.render(frames / 30, 1 / 30)
    config.screenshot(out / "window.png")
    s = config.state
    (out / "state.json").write_text(json.dumps({
        "size": [config.renderer.width, config.renderer.height], "window": list(wnd.buffer_size), "yaw": s.camera.yaw, "pitch": s.camera.pitch, "distance": s.camera.distance,
        "light": list(s.light.position), "model_yaw": s.model_yaw, "renderer": config.ctx.info["GL_RENDERER"]}))
    wnd.destroy()


if __name__ == "__main__":
    main(Path(sys.argv[1]), sys.argv[2], int(sys.argv[3]), *sys.argv[4:5])
