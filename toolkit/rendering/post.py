"""Screen-space passes beyond the dissertation: lines from the G-buffer with brush strokes along
them, brush strokes along object-space contours (path.vert/frag), ink bleeding, paper
granulation and atmospheric depth (shaders/edges, dist_h, strokes, ink).
"""

from __future__ import annotations

import contextlib
import functools
import math
from collections.abc import Sequence

import moderngl
import numpy as np

from toolkit.camera import Camera, Light
from toolkit.rendering.gl import mat4_bytes
from toolkit.rendering.region import Footprint, Rect, footprint
from toolkit.rendering.shaders import ProgramCache
from toolkit.rendering.style import REFERENCE_ROWS, Style
from toolkit.rendering.texture_set import TextureSet, TextureSource, bind_sampled

BRUSH_LENGTH_PX = 48.0   # one brush-texture repeat along a line
DEPTH_JUMP = 0.02        # relative depth step that makes an occluding contour
PATH_DEPTH_TOLERANCE = 0.01  # a stroke's centreline this much (relative) behind the surface still shows
PATH_ATTRIBUTES = ("in_pos", "in_centre", "in_depth", "in_across", "in_u", "in_t", "in_width", "in_ink")


# The intermediate targets by name: (components, dtype). edge: screen-edge mask; h: dist_h's
# horizontal distances; ink: the ink layer; out: lines composed over a copy of the colour image;
# path: the contour strokes' ink.
TARGETS = {"edge": (1, "f1"), "h": (2, "f2"), "ink": (1, "f2"), "out": (4, "f1"), "path": (1, "f2")}
# Pixel classes, so that a pass draws each side of a per-pixel branch only where it is taken
# (llvmpipe ran both sides for every pixel): a pass writes each pixel's class to a depth target
# (0.25 or 0.75), and the pass that branches on it is drawn once per class at post.vert's depth
# 0.5, each draw's depth test passing on its class's pixels only (early, before shading).
# The class depths by name: "objects", on an object or not (edges.frag, else strokes.frag), for
# ink.frag's paper; "lines", whether a line may reach the pixel (dist_h.frag), for strokes.frag's brush.
FIRST, SECOND = ">", "<"  # the depth tests of a class's two draws: 0.25, then 0.75
UNCLASSED = 0.75  # each frame's class depths start as the second class: off objects and lines
Draw = tuple[dict[str, int] | None, str | None]  # a draw's extra defines and depth test ("write": writes it)


def line_tile(radius: int) -> int:
    """line_tiles.frag's tile size for a search radius: a power of two from 8 at least twice the
    radius, so the window about a pixel meets at most 2 x 2 tiles (dist_h.frag reads each)."""
    return max(8, 1 << (2 * radius - 1).bit_length())


class PostPasses:
    """The four full-screen passes and their intermediate textures, for one framebuffer size.

    Each intermediate target is made at its first use: a style uses some of them (the ink
    preset neither screen edges nor the composed copy), and on llvmpipe making a 1024x768
    target costs 1-3 ms of a process's first frame (its memory is cleared)."""

    def __init__(self, ctx: moderngl.Context, programs: ProgramCache, width: int, height: int,
                 textures: TextureSet) -> None:
        self.ctx, self.programs, self.size, self.textures = ctx, programs, (width, height), textures
        self._targets: dict[str, moderngl.Framebuffer] = {}
        self._path_vbo: moderngl.Buffer | None = None
        self._path_ibo: moderngl.Buffer | None = None
        self._vaos: dict[int, moderngl.VertexArray] = {}
        self._depths: dict[str, moderngl.Framebuffer] = {}  # depth-only, to clear
        self._classed: dict[tuple[int, str], moderngl.Framebuffer] = {}  # (colour texture's glo, depth)
        self._tiles: moderngl.Framebuffer | None = None
        self.timed = lambda name: contextlib.nullcontext()  # the renderer's pass timer, when it has one

    def target(self, name: str) -> moderngl.Framebuffer:
        """The intermediate target `name` (TARGETS), made at its first use: a framebuffer of one
        bilinear, border-clamped texture of the pass size."""
        if name not in self._targets:
            components, dtype = TARGETS[name]
            tex = self.ctx.texture(self.size, components, dtype=dtype)
            tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
            tex.repeat_x = tex.repeat_y = False  # taps past the border clamp, never wrap
            self._targets[name] = self.ctx.framebuffer(color_attachments=[tex])
        return self._targets[name]

    def classed(self, fbo: moderngl.Framebuffer, depth: str) -> moderngl.Framebuffer:
        """`fbo`'s first colour texture with the class depth `depth` ("objects" or "lines"), to draw into only
        (`clear_classes` clears the depths)."""
        colour = fbo.color_attachments[0]
        key = (colour.glo, depth)
        if key not in self._classed:
            self._classed[key] = self.ctx.framebuffer(color_attachments=[colour],
                                                      depth_attachment=self._depth(depth).depth_attachment)
        return self._classed[key]

    def _depth(self, name: str) -> moderngl.Framebuffer:
        """The class depth `name` as a depth-only framebuffer, made at its first use."""
        if name not in self._depths:
            self._depths[name] = self.ctx.framebuffer(depth_attachment=self.ctx.depth_texture(self.size))
        return self._depths[name]

    def clear_classes(self, names: tuple[str, ...]) -> None:
        """Set the class depths `names` to UNCLASSED everywhere: a pass may draw rows that the
        pass writing its classes did not (bands of another margin), which then hold no object
        and no line, not an earlier frame's classes."""
        for name in names:
            fbo = self._depth(name)
            fbo.scissor = None
            fbo.depth_mask = True
            fbo.clear(depth=UNCLASSED)

    def _line_tiles(self, tile: int) -> moderngl.Framebuffer:
        """The target of line_tiles.frag: one texel per `tile` x `tile` pixels."""
        w, h = self.size
        size = (-(-w // tile), -(-h // tile))
        if self._tiles is None or self._tiles.size != size:
            if self._tiles is not None:
                self._tiles.color_attachments[0].release()
                self._tiles.release()
            self._tiles = self.ctx.framebuffer(color_attachments=[self.ctx.texture(size, 1, dtype="f1")])
        return self._tiles

    def release(self) -> None:
        """Free the intermediate targets made and the vertex arrays (programs belong to the cache)."""
        for buffer in (self._path_vbo, self._path_ibo):
            if buffer is not None:
                buffer.release()
        for fbo in self._classed.values():
            fbo.release()
        self._classed.clear()
        for fbo in self._depths.values():
            fbo.depth_attachment.release()
            fbo.release()
        self._depths.clear()
        if self._tiles is not None:
            self._tiles.color_attachments[0].release()
            self._tiles.release()
            self._tiles = None
        for fbo in self._targets.values():
            for tex in fbo.color_attachments:
                tex.release()
            fbo.release()
        self._targets.clear()
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()

    def _pass(self, frag: str, fbo: moderngl.Framebuffer, scissors: list[Rect],
              uniforms: dict, textures: dict[str, TextureSource],
              defines: dict[str, int] | None = None, draws: Sequence[Draw] = ((None, None),)) -> None:
        """One full-screen pass of `frag` into `fbo`, drawn within each of `scissors` (region.py's
        bands) once per entry of `draws` (one time for all: a pixel class each); a
        texture may be given as a function that makes it (TextureSet's), called only where the
        program samples it."""
        fbo.use()
        self.ctx.disable(moderngl.BLEND | moderngl.CULL_FACE)
        with self.timed(frag):
            for extra, test in draws:
                vao = self._program_vao(frag, {**(defines or {}), **(extra or {})}, uniforms, textures)
                self._depth_test(fbo, test)
                for scissor in scissors:
                    fbo.scissor = scissor
                    vao.render(moderngl.TRIANGLES, vertices=3)
        self.ctx.disable(moderngl.DEPTH_TEST)

    def _program_vao(self, frag: str, defines: dict[str, int] | None, uniforms: dict,
                     textures: dict[str, TextureSource]) -> moderngl.VertexArray:
        """The full-screen triangle's vertex array of post.vert + `frag`, its uniforms and textures set."""
        program = self.programs.get("post.vert", frag, defines)
        bind_sampled(program, textures, {name: unit for unit, name in enumerate(textures)})
        for name, value in uniforms.items():
            if name in program:
                if isinstance(value, bytes):
                    program[name].write(value)
                else:
                    program[name].value = value
        if id(program) not in self._vaos:
            self._vaos[id(program)] = self.ctx.vertex_array(program, [])
        return self._vaos[id(program)]

    def _depth_test(self, fbo: moderngl.Framebuffer, test: str | None) -> None:
        """No depth test (None), every fragment writing its depth ("write"), or `test` against
        the depth `fbo` holds without writing it."""
        fbo.depth_mask = test in (None, "write")
        if test is None:
            self.ctx.disable(moderngl.DEPTH_TEST)
        else:
            self.ctx.enable(moderngl.DEPTH_TEST)
            self.ctx.depth_func = "1" if test == "write" else test

    def _paths(self, triangles: tuple[np.ndarray, np.ndarray], style: Style, g_depth: moderngl.Texture,
               brush: moderngl.Texture) -> None:
        """Contour strokes (paths.py's indexed triangles) into the path target, MAX-blended: overlaps
        do not darken twice. Cleared every frame, so no stroke of an earlier frame remains."""
        fbo = self.target("path")
        fbo.scissor = None
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0)
        vertices, indices = triangles
        if not len(indices):
            return
        data = np.ascontiguousarray(vertices, np.float32).tobytes()
        index_data = np.ascontiguousarray(indices, np.int32).tobytes()
        if (self._path_vbo is None or self._path_vbo.size < len(data) or self._path_ibo is None
                or self._path_ibo.size < len(index_data)):
            for buffer in (self._path_vbo, self._path_ibo):
                if buffer is not None:
                    buffer.release()
            if -1 in self._vaos:
                self._vaos.pop(-1).release()
            self._path_vbo = self.ctx.buffer(reserve=max(len(data), 1 << 16) * 2, dynamic=True)
            self._path_ibo = self.ctx.buffer(reserve=max(len(index_data), 1 << 16) * 2, dynamic=True)
        self._path_vbo.write(data)
        self._path_ibo.write(index_data)
        program = self.programs.get("path.vert", "path.frag")
        if -1 not in self._vaos:
            layout = "2f 2f 1f 1f 1f 1f 1f 1f"
            self._vaos[-1] = self.ctx.vertex_array(program, [(self._path_vbo, layout, *PATH_ATTRIBUTES)],
                                                   index_buffer=self._path_ibo, index_element_size=4)
        for unit, (name, tex) in enumerate((("g_depth", g_depth), ("brush_texture", brush))):
            tex.use(unit)
            program[name].value = unit
        program["size"].value = self.size
        program["depth_tolerance"].value = PATH_DEPTH_TOLERANCE
        program["dry"].value = style.dry_brush
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.ctx.enable(moderngl.BLEND)
        self.ctx.blend_equation = moderngl.MAX
        with self.timed("path.frag"):
            self._vaos[-1].render(moderngl.TRIANGLES, vertices=len(indices))
        self.ctx.blend_equation = moderngl.FUNC_ADD
        self.ctx.disable(moderngl.BLEND)

    def footprint(self, style: Style, camera: Camera, extremes: list[np.ndarray]) -> Footprint:
        """Where the passes may change pixels: the objects' footprint, or with the paper fixed to
        the screen every pixel (the background changes too)."""
        w, h = self.size
        return Footprint(None, w, h) if style.paper_space == "screen" else footprint(camera, extremes, w, h)

    def margin(self, style: Style) -> int:
        """Pixels past the objects that the passes may change: the widest line and the bleed."""
        line_width = style.line_width * self.size[1] / REFERENCE_ROWS
        widest = line_width * (1 + style.stroke_jitter if style.contour_strokes else 1.0)  # jitter widens strokes
        return int(math.ceil(widest + 2 * style.bleed)) + 4

    def run(self, style: Style, camera: Camera, light: Light, models: list[np.ndarray],
            radii: list[float], seen: Footprint, bands: list[Rect], *,
            colour_fbo: moderngl.Framebuffer, g_normal: moderngl.Texture, g_depth: moderngl.Texture,
            brush: moderngl.Texture, paths: tuple[np.ndarray, np.ndarray] | None = None,
            paper_on_surface: bool = False) -> moderngl.Framebuffer:
        """Run edges -> dist_h -> (paths) -> strokes -> ink; returns the framebuffer holding the image.

        The passes are scissored to `bands`, `seen.bands(margin(style))`, which the renderer made
        for its paper too: outside them the image is the faithful one (ink.frag writes over it in
        place, every pixel of the bands, so the renderer leaves the paper out of them; strokes.frag,
        composing lines alone, into a copy of it).
        """
        w, h = self.size
        line_width = style.line_width * h / REFERENCE_ROWS
        margin = self.margin(style)
        # Lines alone need no ink pass: strokes.frag then writes the final colour itself, reading
        # the colour pass's image, so into a copy of it. ink.frag never reads that image: it writes
        # over it in place (no copy: its first blit in a process cost 39 ms of llvmpipe JIT).
        compose = not style.ink_effects
        if compose:
            with self.timed("copy colour"):
                self.ctx.copy_framebuffer(self.target("out"), colour_fbo)
        view = camera.view()
        inv_view_proj = mat4_bytes(camera.ray_matrix(w / h))
        centres = [-(view @ m @ [0, 0, 0, 1.0])[2] for m in models]
        depth_range = (max(min(c - r for c, r in zip(centres, radii)), 1e-3),
                       max(c + r for c, r in zip(centres, radii)))
        to_light = np.asarray(light.position) - (models[0] @ [0, 0, 0, 1.0])[:3]
        light_view = view[:3, :3] @ (to_light / max(np.linalg.norm(to_light), 1e-9))
        radius = int(math.ceil(line_width / 2)) + 1
        t = math.tan(math.radians(camera.fov) / 2)
        # The object class only for an ink pass (lines alone have none); the lines class with lines.
        self.clear_classes(("objects",) * (not compose) + ("lines",) * style.screen_edges)
        if style.screen_edges:
            # The line passes cover the bands grown by the search radius (strokes.frag reads that
            # far), on targets cleared to what they hold far from any line (no edge; none within
            # the radius, dist_h's 1e4), so no stale texel from an earlier frame is read.
            for fbo, value in ((self.target("edge"), 0.0), (self.target("h"), 1e4)):
                fbo.scissor = None
                fbo.use()
                fbo.clear(value, 0.0, 0.0, 0.0)
            wide = seen.bands(margin + radius + 1)
            edges = self.target("edge") if compose else self.classed(self.target("edge"), "objects")
            self._pass("edges.frag", edges, wide,
                       {"crease_cos": math.cos(math.radians(style.crease_angle)), "depth_jump": DEPTH_JUMP,
                        "pixel_angle": camera.pixel_angle(h)},
                       {"g_normal": g_normal, "g_depth": g_depth}, draws=[(None, None if compose else "write")])
            tile = line_tile(radius)
            self._pass("line_tiles.frag", self._line_tiles(tile), [None], {"tile": tile},
                       {"edge_mask": self.target("edge").color_attachments[0]})
            self._pass("dist_h.frag", self.classed(self.target("h"), "lines"), wide,
                       {"radius": radius, "tile_shift": tile.bit_length() - 1},
                       {"edge_mask": self.target("edge").color_attachments[0],
                        "line_tiles": self._line_tiles(tile).color_attachments[0]}, draws=[(None, "write")])
        if paths is not None:
            self._paths(paths, style, g_depth, brush)
        paper, stains = functools.partial(self.textures.cube, "paper"), functools.partial(self.textures.cube, "stains")
        paper_flat = functools.partial(self.textures.flat, "paper")
        if not compose:  # ink.frag reads up to the bleed radius past the rectangle: no stale texels there
            ink = self.target("ink")
            ink.scissor = None
            ink.use()
            ink.clear(0.0, 0.0, 0.0, 0.0)
        strokes = self.target("out") if compose else self.target("ink")
        if style.screen_edges:  # the brush where a line may reach; lines alone leave the copy as it is elsewhere
            strokes = self.classed(strokes, "lines")
            draws = [({"SCREEN_EDGES": 1}, FIRST)] + ([] if compose and paths is None else [({"SCREEN_EDGES": 0}, SECOND)])
        elif compose:
            draws = [({"SCREEN_EDGES": 0}, None)]
        else:  # strokes.frag writes the object class itself
            strokes = self.classed(strokes, "objects")
            draws = [({"SCREEN_EDGES": 0}, "write")]
        self._pass("strokes.frag", strokes, bands, {
            "inv_view_proj": inv_view_proj, "radius": radius, "line_width": line_width,
            "taper": style.taper, "pressure": style.pressure, "atmosphere": style.atmosphere,
            "brush_length": BRUSH_LENGTH_PX, "light_dir_view": tuple(map(float, light_view)),
            "depth_range": depth_range},
            {"dist_h": lambda: self.target("h").color_attachments[0],
             "path_ink": lambda: self.target("path").color_attachments[0],
             "colour": colour_fbo.color_attachments[0], "g_normal": g_normal,
             "g_depth": g_depth, "brush_texture": brush, "paper": paper},
            {"STROKE_BRUSH": style.stroke_brush, "PATHS": paths is not None, "COMPOSE": compose,
             "PIXEL_CLASS": not compose and not style.screen_edges}, draws)
        if compose:
            return self._unscissored(self.target("out"))
        self._pass("ink.frag", self.classed(colour_fbo, "objects"), bands, {
            "inv_view_proj": inv_view_proj, "inv_view": mat4_bytes(np.linalg.inv(view)),
            "tan_half_fov": (t * w / h, t), "bleed": style.bleed, "granulation": style.granulation,
            "grain_cover": style.grain_cover,
            "atmosphere": style.atmosphere, "depth_range": depth_range, "paper_stats": self.textures.paper_stats,
            "paper_tint": style.paper_tint, "ink_max": style.ink_max, "paper_age": style.paper_age,
            "paper_mean": self.textures.paper_mean},
            {"stains": stains, "ink_tex": self.target("ink").color_attachments[0], "g_normal": g_normal, "g_depth": g_depth,
             "paper_flat": paper_flat, "paper": paper},
            {"PAPER_SCREEN": style.paper_space == "screen", "PAPER_SURFACE": paper_on_surface,
             "BLEED": style.bleed > 0, "ATMOSPHERE": style.atmosphere > 0, "STAINS": style.paper_age > 0},
            [({"PIXELS": 1}, FIRST), ({"PIXELS": 2}, SECOND)])
        return self._unscissored(colour_fbo)

    @staticmethod
    def _unscissored(fbo: moderngl.Framebuffer) -> moderngl.Framebuffer:
        """`fbo` bound with the scissor test off: a pass's scissor would otherwise stay on and clip
        what comes next, such as the viewer's blit of the frame to its window (black outside the
        object's rectangle)."""
        fbo.scissor = None
        fbo.use()
        return fbo
