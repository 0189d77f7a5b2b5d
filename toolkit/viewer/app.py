"""The viewer: the dissertation's live controls (section 3.3) in a window.

moderngl-window (pyglet) opens the window; the frame is drawn by the same `Renderer` as the
offscreen path and blitted to the window, so what you see is what experiments measure. An
imgui panel beside the render groups every style parameter with its range and doc. Optional
extra: imports moderngl-window and imgui at once; only `sumie view` imports this module."""

from __future__ import annotations

import argparse
import logging
import time
from dataclasses import replace
from pathlib import Path

import moderngl_window as mglw
import numpy as np
from imgui_bundle import imgui
from moderngl_window.integrations.imgui_bundle import ModernglWindowRenderer

from toolkit.camera import framed
from toolkit.errors import ToolkitError
from toolkit.images import write_png
from toolkit.mesh.catalog import ENTRIES, get_mesh
from toolkit.mesh.core import Mesh
from toolkit.preprocessing.recipes import RECIPES, recipe_steps, run_steps
from toolkit.rendering.renderer import Renderer, SceneObject
from toolkit.rendering.shaders import SHADER_DIR
from toolkit.rendering.style import STYLE_FIELDS
from toolkit.viewer.state import ViewState

PANEL_WIDTH = 340  # beside the render, never over it
HOT_RELOAD_S = 0.5
LABEL_WIDTH = 150  # room for every field name ("solid_outline_color") right of its slider
GROUPS = {  # the panel's sections, in the dissertation's order, then what the toolkit adds
    "edges (N.V, section 3.1)": ["unlit_outline", "lit_outline", "outline_texture", "brush", "solid_outline_color",
                                 "wobble", "listing8"],
    "interior (section 3.2)": ["cel_shader", "tone_form", "model_texture", "texture_luminance", "interior"],
    "alpha and culling (eq. 3.3, 3.4)": ["alpha", "alpha_threshold", "alpha_skip", "culling", "nongdam"],
    "beyond the dissertation": ["depth_prepass", "screen_edges", "line_width", "crease_angle", "stroke_brush", "taper",
                                "pressure", "bleed", "granulation", "paper_space", "atmosphere"],
    "the ink look": ["contour_strokes", "thin_strokes", "stroke_length", "stroke_gaps", "stroke_jitter", "dry_brush",
                     "washes", "wet_edge", "turbulence", "grain_cover", "ink_max", "paper_tone", "paper_age",
                     "frame_fill"],
}


class SumieViewer(mglw.WindowConfig):
    """The window: the render on the left at the requested size, the control panel to its right.
    `configured(options)` makes the class for one set of command-line options."""

    options: argparse.Namespace
    gl_version = (3, 3)
    title = "sumie viewer"
    resizable = False
    vsync = False
    aspect_ratio = None
    log_level = logging.WARNING  # moderngl_window's INFO lines (GL vendor, platform ...) at every start

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        options = self.options
        imgui.create_context()
        self.imgui = ModernglWindowRenderer(self.wnd)
        self.renderer = Renderer(self.ctx, options.width, options.height, texture_set=options.textures,
                                 seed=options.seed)
        self.state = ViewState(style=options.style, camera=options.camera, light=options.light)
        self.mesh_names = list(ENTRIES) if options.mesh in ENTRIES else [options.mesh, *ENTRIES]
        self.mesh_name, self.recipe = options.mesh, options.recipe or "none"
        self.show_after = options.recipe is not None
        self.gpu = None
        self._load(getattr(options, "loaded", None))
        self.frame_ms = 0.0
        self.shader_error: str | None = None
        self.status = ""
        self._mtimes = self._shader_mtimes()
        self._last_check = time.perf_counter()
        self.show_panel = not options.no_panel

    # ---- scene ---------------------------------------------------------------------------
    def _load(self, mesh: Mesh | None = None) -> None:
        """Upload the chosen mesh (`mesh` when it was loaded already), after its recipe when shown."""
        mesh = mesh if mesh is not None else get_mesh(self.mesh_name)
        if self.show_after and self.recipe != "none":
            mesh, _ = run_steps(mesh, recipe_steps(self.recipe))
        if self.gpu is not None:
            self.gpu.release()
        self.gpu = self.renderer.upload(mesh)

    def on_render(self, time_s: float, frame_time: float) -> None:
        self._hot_reload()
        start = time.perf_counter()
        s = self.state
        self.renderer.draw_scene([SceneObject(self.gpu, s.style, s.model())], s.camera, s.light, s.style)
        self.ctx.finish()
        self.frame_ms = 0.9 * self.frame_ms + 0.1 * (time.perf_counter() - start) * 1e3 if self.frame_ms else \
            (time.perf_counter() - start) * 1e3
        self.ctx.copy_framebuffer(self.wnd.fbo, self.renderer.result)
        self.wnd.use()
        if self.show_panel:
            self._panel()

    # ---- panel ---------------------------------------------------------------------------
    def _panel(self) -> None:
        imgui.new_frame()
        imgui.set_next_window_pos((self.renderer.width, 0))
        imgui.set_next_window_size((PANEL_WIDTH, self.wnd.height))
        imgui.begin("sumie", flags=imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize
                    | imgui.WindowFlags_.no_collapse)
        imgui.push_item_width(PANEL_WIDTH - LABEL_WIDTH)
        imgui.text(f"{self.frame_ms:6.2f} ms/frame  {self.gpu.mesh.position_count} vertices")
        if imgui.collapsing_header("mesh, camera and light", imgui.TreeNodeFlags_.default_open):
            self._scene_controls()
        values = {}
        for title, names in GROUPS.items():
            shown = imgui.collapsing_header(title, imgui.TreeNodeFlags_.default_open if title.startswith("edges") else 0)
            for name in names:
                value = getattr(self.state.style, name)
                values[name] = self._widget(name, value) if shown else value
        try:
            style = replace(self.state.style, **values)
        except ToolkitError as exc:
            self.status = str(exc)
        else:
            if style.frame_fill != self.state.style.frame_fill and style.frame_fill > 0:  # re-frame the view
                self.state.camera = framed(self.state.camera, self.gpu.radius, style.frame_fill)
            self.state.style = style
        imgui.separator()
        imgui.text_wrapped("keys: w/a/s/d camera, wheel zoom, l light, r rotate, R reset, "
                           "drag orbit, S screenshot")
        if self.shader_error:
            imgui.text_colored((1.0, 0.3, 0.3, 1.0), "shader error (old program kept):")
            imgui.text_wrapped(self.shader_error)
        if self.status:
            imgui.text_wrapped(self.status)
        imgui.pop_item_width()
        imgui.end()
        imgui.render()
        self.imgui.render(imgui.get_draw_data())

    def _scene_controls(self) -> None:
        changed, index = imgui.combo("mesh", self.mesh_names.index(self.mesh_name), self.mesh_names)
        if changed:
            self.mesh_name = self.mesh_names[index]
            self._load()
        recipes = ["none", *RECIPES]
        changed, index = imgui.combo("recipe", recipes.index(self.recipe), recipes)
        toggled, self.show_after = imgui.checkbox("show preprocessed", self.show_after)
        if changed or toggled:
            self.recipe = recipes[index]
            self._load()
        light = list(self.state.light.position)
        changed, light = imgui.slider_float3("light", light, -5.0, 5.0)
        if changed:
            self.state.light = replace(self.state.light, position=tuple(float(x) for x in light))
        cam = self.state.camera
        changed, fov = imgui.slider_float("fov", cam.fov, 10.0, 120.0)
        if changed:
            self.state.camera = replace(cam, fov=round(float(fov), 2))

    def _widget(self, name: str, value):
        """One control with the style field's range; the value changes only when touched
        (imgui's float32 sliders would otherwise round every value)."""
        meta = STYLE_FIELDS[name].metadata
        if isinstance(value, bool):
            changed, new = imgui.checkbox(name, value)
        elif "choices" in meta:
            choices = list(meta["choices"])
            changed, index = imgui.combo(name, choices.index(value), choices)
            new = choices[index]
        elif isinstance(value, int):
            lo, hi = meta["range"]
            changed, new = imgui.slider_int(name, value, int(lo), int(hi))
        else:
            lo, hi = meta["range"]
            changed, new = imgui.slider_float(name, value, float(lo), float(hi))
            new = round(float(new), 4)
        if imgui.is_item_hovered():
            imgui.set_tooltip(meta["doc"])
        return new if changed else value

    # ---- shader hot reload ---------------------------------------------------------------
    def _shader_mtimes(self) -> dict[Path, float]:
        return {p: p.stat().st_mtime for p in SHADER_DIR.glob("*.*[tg]") if p.suffix in {".vert", ".frag"}}

    def _hot_reload(self) -> None:
        now = time.perf_counter()
        if now - self._last_check < HOT_RELOAD_S:
            return
        self._last_check = now
        mtimes = self._shader_mtimes()
        if mtimes != self._mtimes:
            self._mtimes = mtimes
            self.shader_error = self.renderer.programs.reload()
            self.status = "shaders reloaded" if self.shader_error is None else ""

    # ---- input ---------------------------------------------------------------------------
    def on_key_event(self, key, action, modifiers) -> None:
        self.imgui.key_event(key, action, modifiers)
        if action != self.wnd.keys.ACTION_PRESS or imgui.get_io().want_capture_keyboard:
            return
        keys = self.wnd.keys
        names = {keys.W: "w", keys.A: "a", keys.S: "s", keys.D: "d", keys.L: "l", keys.R: "r"}
        char = names.get(key)
        if char is None:
            return
        if modifiers.shift and char in {"r", "s"}:
            char = char.upper()
        if char == "S":
            self.screenshot(Path(f"sumie-{int(time.time())}.png"))
        else:
            self.state.key(char)

    def on_mouse_scroll_event(self, x_offset: float, y_offset: float) -> None:
        self.imgui.mouse_scroll_event(x_offset, y_offset)
        if not imgui.get_io().want_capture_mouse:
            self.state.wheel(y_offset)

    def on_mouse_drag_event(self, x: int, y: int, dx: int, dy: int) -> None:
        self.imgui.mouse_drag_event(x, y, dx, dy)
        if not imgui.get_io().want_capture_mouse:
            self.state.drag(dx, dy)

    def on_mouse_position_event(self, x, y, dx, dy) -> None:
        self.imgui.mouse_position_event(x, y, dx, dy)

    def on_mouse_press_event(self, x, y, button) -> None:
        self.imgui.mouse_press_event(x, y, button)

    def on_mouse_release_event(self, x, y, button) -> None:
        self.imgui.mouse_release_event(x, y, button)

    def on_unicode_char_entered(self, char) -> None:
        self.imgui.unicode_char_entered(char)

    def screenshot(self, path: Path) -> None:
        """The window's image, plus the current settings as a --set line and a TOML snippet."""
        w, h = self.renderer.width, self.renderer.height
        raw = self.wnd.fbo.read(viewport=(0, 0, w, h), components=3, alignment=1)  # the render, not the panel
        write_png(path, np.frombuffer(raw, np.uint8).reshape(h, w, 3)[::-1])
        path.with_suffix(".set.txt").write_text(f"sumie render {self.mesh_name} -o OUT.png {self.state.set_line()}\n")
        path.with_suffix(".toml").write_text(self.state.toml())
        self.status = f"saved {path}"


def configured(options: argparse.Namespace) -> type[SumieViewer]:
    """The viewer class for these options: the window holds the render and, unless --no-panel,
    the panel beside it."""
    width = options.width + (0 if options.no_panel else PANEL_WIDTH)
    return type("SumieViewerWindow", (SumieViewer,), {"options": options, "window_size": (width, options.height)})


def run_viewer(options: argparse.Namespace) -> None:
    """Open the window; with --after N, render N frames, write --screenshot and exit."""
    import os

    from pyglet.display.xlib import NoSuchDisplayException

    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise ToolkitError("sumie view", "no display (DISPLAY is unset); run under X or `xvfb-run sumie view ...`")
    try:
        config = mglw.create_window_config_instance(configured(options), args=["--window", "pyglet"])
    except NoSuchDisplayException:  # DISPLAY names a display no X server answers for
        raise ToolkitError("sumie view", f"cannot connect to the display DISPLAY={os.environ.get('DISPLAY')!r} "
                           "names (is its X server running?); run under X or `xvfb-run sumie view ...`") from None
    window, timer, frames = config.wnd, config.timer, 0
    timer.start()
    try:
        while not window.is_closing:
            current, delta = timer.next_frame()
            window.use()
            window.render(current, delta)
            frames += 1
            if options.after and frames >= options.after:
                config.screenshot(Path(options.screenshot))
                break
            window.swap_buffers()
    finally:
        window.destroy()
