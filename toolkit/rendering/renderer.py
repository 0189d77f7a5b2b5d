"""The renderer: the dissertation's pipeline on moderngl, offscreen, one readback point.

Usage: ``r = Renderer(ctx, 1024, 768); gpu = r.upload(mesh); image = r.render(gpu, style, cam)``.
Mesh data go to the GPU once (`upload`), the renderer's textures at their first use
(texture_set.py); `draw` only sets uniforms
and state; `read` is the only place pixels come back.
"""

from __future__ import annotations

import contextlib
import functools
from dataclasses import dataclass, field
from pathlib import Path

import moderngl
import numpy as np

from toolkit.cache import array_hash, cached_array, source_hash
from toolkit.camera import Camera, Light
from toolkit.mesh.core import Mesh
from toolkit.rendering.gl import make_current, mat4_bytes
from toolkit.rendering.passes import PassTimer
from toolkit.rendering.post import PostPasses
from toolkit.rendering.region import Rect, Silhouette, footprint, hull_and_facets, hull_facets, outside
from toolkit.rendering.shaders import SHADER_DIR, ProgramCache
from toolkit.rendering.style import Style
from toolkit.rendering.texture_set import TextureSet, bind_sampled, upload_texture

WHITE = np.full((1, 1, 3), 255, np.uint8)
SAMPLER_UNITS = {"brush_texture": 0, "mesh_texture": 1, "tone_texture": 2, "surface_paper": 3}
HULL_FROM = 4_096  # vertices from which a mesh's screen extremes are its convex hull's, not all
FACING_Z = 0.7  # view-space normal z above which evaluation counts a surface as facing the camera (faceting's region)
EXACT_IDS = 1 << 24  # face counts from which a face id + 1 no longer fits a float32 channel exactly
SILHOUETTE_FROM = 2_048  # hull points from which a frame projects only those on its silhouette


@dataclass
class GpuMesh:
    """A mesh's buffers and texture on the GPU, with one vertex array per program."""

    mesh: Mesh
    vbo: moderngl.Buffer
    ibo: moderngl.Buffer
    vaos: dict = field(default_factory=dict)
    body_ibo: moderngl.Buffer | None = None

    @functools.cached_property
    def texture(self) -> moderngl.Texture:
        """The mesh's texture (white without one), uploaded when a style first samples it
        (`model_texture`, or the tone texture's shading): neither preset does, and a 512-texel
        texture's upload and mip levels were 8 ms of every start of `sumie render sphere-482`."""
        return upload_texture(self.vbo.ctx, self.mesh.texture if self.mesh.texture is not None else WHITE)

    @functools.cached_property
    def radius(self) -> float:
        """Bounding-sphere radius about the model origin (the mesh is normalised around it)."""
        return float(np.linalg.norm(self.mesh.vertices, axis=1).max())

    @functools.cached_property
    def extremes(self) -> np.ndarray:
        """(K, 4) homogeneous model-space points whose projection bounds the mesh's on screen
        (`region.hull_and_facets`). A mesh of up to HULL_FROM vertices gives all of them (projecting
        a few thousand costs less than SciPy's import for the hull at a start); a larger one its
        convex hull's, kept in the cache, keyed by its vertices and the code (SciPy's import and
        Qhull took 0.7 s of every ink start of the 855k airplane): the bunny's 1,640 of 28,088
        vertices, whose projection and screen hull were 2.2 ms of every frame (the same bands)."""
        vertices = self.mesh.vertices
        if len(vertices) > HULL_FROM:
            vertices = cached_array("hulls", self._hull_key, lambda: self._hull[0])
        return np.c_[vertices.astype(np.float64), np.ones(len(vertices))]

    @functools.cached_property
    def silhouette(self) -> Silhouette | None:
        """The hull's triangles (`region.Silhouette`) when it has more than SILHOUETTE_FROM
        points (a smooth convex mesh: every vertex may be a hull point), kept in the cache as
        the hull is; None otherwise (projecting them all costs less)."""
        if len(self.extremes) <= SILHOUETTE_FROM:
            return None
        # Corners as rows of the extremes: the hull's points (its one Qhull run's triangles) or,
        # for a mesh of up to HULL_FROM vertices, every vertex.
        hull_run = len(self.mesh.vertices) > HULL_FROM
        make = (lambda: self._hull[1]) if hull_run else (lambda: hull_facets(self.extremes[:, :3]))
        return Silhouette(cached_array("hull-facets", self._hull_key, make))

    @functools.cached_property
    def _hull_key(self) -> str:
        """What made the hull: the mesh's vertices and the code (the cache's key of both arrays)."""
        return f"{array_hash(self.mesh.vertices)}-{source_hash('rendering/region')}"

    @functools.cached_property
    def _hull(self) -> tuple[np.ndarray, np.ndarray | None]:
        """The hull's points and triangles from one Qhull run, made on a cache miss of either."""
        return hull_and_facets(self.mesh.vertices.astype(np.float64))

    def screen_extremes(self, model: np.ndarray, camera: Camera) -> np.ndarray:
        """(K, 3) world points whose projection bounds the mesh's seen by `camera` (for
        `region.footprint`): the extremes, or for a large hull those on its silhouette from
        the eye, the same rows of the same products (so the same footprint). All of them
        when one lies within twice the near distance of the eye's plane, where the footprint
        decides whether the frame is covered."""
        world = (self.extremes @ model.T)[:, :3]
        if self.silhouette is None:
            return world
        view = camera.view()
        depth = self.extremes @ -(view[2] @ model)  # clip w (view depth) of each point
        if depth.min() <= 2 * camera.near:
            return world
        eye = np.linalg.solve(model, [*camera.eye(), 1.0])[:3]
        return world[self.silhouette.rows(eye, self.radius)]

    @functools.cached_property
    def edge_graph(self):
        """The mesh's edges over welded positions, for contour strokes (built on first use)."""
        from toolkit.rendering.contours import edge_graph

        return edge_graph(self.mesh)

    @functools.cached_property
    def thin_parts(self):
        """The mesh's thin open parts (leaves, blades), for thin_strokes (found on first use)."""
        from toolkit.rendering.thinparts import find_thin_parts

        return find_thin_parts(self.edge_graph)

    def vao(self, ctx: moderngl.Context, program: moderngl.Program, *,
            body: bool = False) -> moderngl.VertexArray | None:
        """The vertex array of `program`; `body`: without the faces of thin parts (they are
        painted as strokes), whose index buffer is made on first use; None when every face is
        a thin part's (nothing of the body to draw)."""
        if body and self.thin_parts.faces.all():
            return None
        if body and self.thin_parts.faces.any():
            key = (id(program), "body")
            if key not in self.vaos:
                if self.body_ibo is None:
                    kept = self.mesh.faces[~self.thin_parts.faces].astype(np.int32)
                    self.body_ibo = ctx.buffer(kept.tobytes())
                self.vaos[key] = ctx.vertex_array(program, self._layout(program), self.body_ibo)
            return self.vaos[key]
        key = id(program)
        if key not in self.vaos:
            self.vaos[key] = ctx.vertex_array(program, self._layout(program), self.ibo)
        return self.vaos[key]

    def _layout(self, program: moderngl.Program) -> list:
        """The vertex buffer's layout for the attributes `program` reads (the rest skipped)."""
        names = [n for n in ("in_position", "in_normal", "in_uv") if n in program]
        layout = " ".join({"in_position": "3f", "in_normal": "3f", "in_uv": "2f"}[n] if n in names
                          else {"in_position": "12x", "in_normal": "12x", "in_uv": "8x"}[n]
                          for n in ("in_position", "in_normal", "in_uv"))
        return [(self.vbo, layout, *names)]

    def release(self) -> None:
        """Free the buffers, texture and vertex arrays in their own context (made current: GL
        deletes by name in whichever context is current, so releasing with another one current
        deleted that context's objects of the same names). Leaves this mesh's context current."""
        make_current(self.vbo.ctx)
        for vao in self.vaos.values():
            vao.release()
        for obj in (self.vbo, self.ibo, self.__dict__.get("texture"), self.body_ibo):  # the texture if made
            if obj is not None:
                obj.release()


@dataclass(frozen=True)
class GBuffer:
    """Reference buffers of the front-most surface, for evaluation (arrays are top row first).

    depth (H, W) float32 linear view depth, inf off the object; face_id (H, W) int64, -1 off
    the object; facing (H, W) bool: the surface faces the camera (view-space normal z above the
    `facing_z` it was drawn with); mask (H, W) bool.
    """

    depth: np.ndarray
    face_id: np.ndarray
    facing: np.ndarray

    @property
    def mask(self) -> np.ndarray:
        return self.face_id >= 0


@dataclass(frozen=True)
class SceneObject:
    """One mesh in a scene: its GPU data, its own style and its model matrix (rotation/translation)."""

    gpu: GpuMesh
    style: Style
    model: np.ndarray = field(default_factory=lambda: np.eye(4))


def style_defines(style: Style, has_texture: bool, paper_on_surface: bool) -> dict[str, int]:
    """The compile-time switches of sumie.frag for a style; `paper_on_surface`: the frame's ink
    pass lays the paper the colour pass puts on the surfaces (scene-wide: every object's pass
    writes it, or an object of another paper_space got none and came out black)."""
    return {
        "OUTLINE_TEXTURE": int(style.outline_texture),
        "CEL_SHADER": int(style.cel_shader),
        "TONE_MIN": int(style.tone_form == "min"),
        "MODEL_TEXTURE": int(style.model_texture and has_texture),
        "NONGDAM": int(style.nongdam),
        "LISTING8": int(style.listing8),
        "INTERIOR": int(style.interior),
        "WASH": int(style.washes),
        "PAPER_OBJECT": int(paper_on_surface),
        # Zero thickness draws no N.V band (eq. 2.1 then holds only where n.v is exactly 0);
        # listing 8's test `n.v < thickness` still marks back faces, so it keeps the branch.
        "OUTLINE": int(style.unlit_outline > 0 or style.lit_outline > 0 or style.listing8),
    }


def current(method):
    """Run a Renderer method with its own context current (see toolkit.gl.make_current)."""
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        make_current(self.ctx)
        return method(self, *args, **kwargs)
    return wrapper


class Renderer:
    """Offscreen sumi-e renderer for one framebuffer size."""

    def __init__(self, ctx: moderngl.Context, width: int = 1024, height: int = 768,
                 texture_set: dict[str, np.ndarray] | None = None, shader_dir: Path = SHADER_DIR,
                 seed: int = 0) -> None:
        self.ctx, self.width, self.height, self.seed = ctx, width, height, seed
        self.timer: PassTimer | None = None  # set by `sumie bench --passes`: times each pass
        make_current(ctx)
        self._setup(texture_set, shader_dir)

    def timed(self, name: str):
        """A context timing the pass `name` when a PassTimer is set, else nothing."""
        return self.timer.measure(name) if self.timer is not None else contextlib.nullcontext()

    def _setup(self, texture_set: dict[str, np.ndarray] | None, shader_dir: Path) -> None:
        """Framebuffers and the texture set (each texture made at its first use), with the context current."""
        ctx, width, height = self.ctx, self.width, self.height
        self.programs = ProgramCache(ctx, shader_dir)
        self.textures = TextureSet(ctx, texture_set, self.seed)
        self.depth = ctx.depth_texture((width, height))
        self.fbo = ctx.framebuffer(color_attachments=[ctx.texture((width, height), 4)], depth_attachment=self.depth)
        self._truth_fbos: dict[bool, moderngl.Framebuffer] = {}  # gbuffer()'s, by wide ids
        self._scene_gbuffer: moderngl.Framebuffer | None = None
        self._lines_fbo: moderngl.Framebuffer | None = None
        self._depth_fbo: moderngl.Framebuffer | None = None
        self._mrt_fbo: moderngl.Framebuffer | None = None      # colour + G-buffer targets (their textures
        self._gbuffer_clear: moderngl.Framebuffer | None = None  # belong to self.fbo and _scene_gbuffer)
        self._post = None
        self._result = self.fbo
        self._sky_vaos: dict[int, moderngl.VertexArray] = {}  # by the STAINS switch

    @current
    def upload(self, mesh: Mesh) -> GpuMesh:
        """Send a mesh's vertices and indices to the GPU once (its texture at first use)."""
        uvs = mesh.uvs if mesh.uvs is not None else np.zeros((mesh.vertex_count, 2), np.float32)
        data = np.hstack([mesh.vertices, mesh.normals, uvs]).astype(np.float32)
        vbo = self.ctx.buffer(data.tobytes())
        ibo = self.ctx.buffer(mesh.faces.astype(np.int32).tobytes())
        return GpuMesh(mesh, vbo, ibo)

    def _draw_paper(self, camera: Camera, style: Style, *, behind: bool = False,
                    within: list[Rect] | None = None) -> None:
        """The paper skybox over every pixel, or with `behind` only where no object was drawn (its
        depth 1.0 against the cleared depth: the early depth test skips the objects' pixels);
        with `within` only inside those rectangles."""
        stains = int(style.paper_age > 0)
        program = self.programs.get("skybox.vert", "skybox.frag", {"STAINS": stains})
        program["inv_view_proj"].write(mat4_bytes(camera.ray_matrix(self.width / self.height)))
        program["paper_tint"].value = style.paper_tint
        self.textures.cube("paper").use(0)
        program["paper"].value = 0
        if stains:
            program["paper_age"].value = style.paper_age
            self.textures.cube("stains").use(1)
            program["stains"].value = 1
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        if behind:  # tested, not written: the paper's depth 1.0 is the cleared value
            self.ctx.enable(moderngl.DEPTH_TEST)
            self.ctx.depth_func = "<="
            self.fbo.depth_mask = False
        if stains not in self._sky_vaos:
            self._sky_vaos[stains] = self.ctx.vertex_array(program, [])
        for scissor in [None] if within is None else within:
            self.fbo.scissor = scissor
            self._sky_vaos[stains].render(moderngl.TRIANGLES, vertices=3)
        self.fbo.scissor = None
        if behind:
            self.ctx.depth_func = "<"
            self.fbo.depth_mask = True

    def frame_uniforms(self, style: Style, camera: Camera, light: Light, model: np.ndarray) -> dict:
        """Every uniform of sumie.vert/sumie.frag for one frame (matrices as column-major bytes)."""
        view = camera.view()
        return {
            "model": mat4_bytes(model), "view": mat4_bytes(view), "proj": mat4_bytes(camera.projection(self.width / self.height)),
            "light_pos": tuple(map(float, light.position)), "view_pos": tuple(map(float, camera.eye())),
            "nongdam_center": tuple(map(float, (view @ model @ [0, 0, 0, 1.0])[:3])),
            "unlit_outline": style.unlit_outline, "lit_outline": style.lit_outline,
            "solid_outline_color": style.solid_outline_color, "wobble": style.wobble,
            "texture_luminance": style.texture_luminance, "alpha_threshold": style.alpha_threshold,
            "alpha_skip": style.alpha_skip, "wet_edge": style.wet_edge, "turbulence": style.turbulence,
            "tone_size": float(self.textures.image("tone").shape[1]),
            **SAMPLER_UNITS,
        }

    def _set_uniforms(self, program: moderngl.Program, style: Style, camera: Camera, light: Light,
                      model: np.ndarray) -> None:
        for name, value in self.frame_uniforms(style, camera, light, model).items():
            if name not in program:  # the GLSL compiler drops uniforms a switch leaves unused
                continue
            if isinstance(value, bytes):
                program[name].write(value)
            else:
                program[name].value = value

    def _scene_gbuffer_fbo(self) -> moderngl.Framebuffer:
        """The scene G-buffer: normals and depth textures sharing the colour pass's depth buffer."""
        if self._scene_gbuffer is None:
            size = (self.width, self.height)
            textures = [self.ctx.texture(size, 4, dtype="f2"), self.ctx.texture(size, 4, dtype="f2")]
            for tex in textures:  # path.frag's and edges.frag's gathers past the border clamp to it, never wrap
                tex.repeat_x = tex.repeat_y = False
            self._scene_gbuffer = self.ctx.framebuffer(  # half floats: enough for lines, half the bandwidth
                color_attachments=textures, depth_attachment=self.depth)
        return self._scene_gbuffer

    def _scene_gbuffer_pass(self, objects: list[SceneObject], camera: Camera) -> None:
        """Front-most normals and depth of all objects in a pass of their own: the pre-pass and
        the screen-space passes' input at once, where a colour pass may discard fragments."""
        with self.timed("gbuffer (pre-pass)"):
            self._draw_gbuffer(self._scene_gbuffer_fbo(), self._gbuffer_items(objects), camera)

    def _colour_targets(self) -> moderngl.Framebuffer:
        """The colour pass's framebuffer with the scene G-buffer's textures as extra targets
        (sumie.frag writes normals and depth there), the G-buffer cleared for the frame."""
        if self._mrt_fbo is None:
            normal, depth = self._scene_gbuffer_fbo().color_attachments
            self._mrt_fbo = self.ctx.framebuffer(color_attachments=[self.fbo.color_attachments[0], normal, depth],
                                                 depth_attachment=self.depth)
            self._gbuffer_clear = self.ctx.framebuffer(color_attachments=[normal, depth])
        self._gbuffer_clear.use()
        self._gbuffer_clear.clear(0.0, 0.0, 0.0, 0.0)
        return self._mrt_fbo

    @staticmethod
    def gbuffer_in_colour_pass(objects: list[SceneObject]) -> bool:
        """Whether the screen-space passes' normals and depth can come from the colour pass
        itself (extra targets: 0.75-0.94x the full frame, the same image): not where sumie.frag
        may discard fragments (alpha skip, with or without blending: the average-colour alpha is
        computed either way), which a pass of their own still sees."""
        return not any(o.style.alpha_skip > 0 for o in objects)

    def _depth_prepass(self, objects: list[SceneObject], camera: Camera) -> None:
        """Depth alone into the colour pass's depth buffer: the pre-pass when no screen-space
        pass needs the G-buffer's normals (writing them cost as much as the colour pass)."""
        if self._depth_fbo is None:
            self._depth_fbo = self.ctx.framebuffer(depth_attachment=self.depth)
        with self.timed("depth pre-pass"):
            self._draw_gbuffer(self._depth_fbo, self._gbuffer_items(objects), camera,
                               frag="depth.frag")

    @staticmethod
    def _gbuffer_items(objects: list[SceneObject]) -> list[tuple[GpuMesh, np.ndarray, bool, bool]]:
        """(mesh, model, culling, body only) of each object, for _draw_gbuffer."""
        return [(o.gpu, o.model, o.style.culling, o.style.thin_strokes) for o in objects]

    def _draw_gbuffer(self, fbo: moderngl.Framebuffer, items: list[tuple[GpuMesh, np.ndarray, bool, bool]],
                      camera: Camera, frag: str = "gbuffer.frag", defines: dict[str, int] | None = None,
                      uniforms: dict[str, float] | None = None) -> None:
        """`frag` (gbuffer.frag: front-most normals and depth) with its `defines` and `uniforms`
        for (mesh, model, culling, body only) items into `fbo`."""
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        program = self.programs.get("sumie.vert", frag, defines)
        for name, value in (uniforms or {}).items():
            program[name].value = value
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.depth_func = "<"
        self.ctx.disable(moderngl.BLEND)
        program["view"].write(mat4_bytes(camera.view()))
        program["proj"].write(mat4_bytes(camera.projection(self.width / self.height)))
        for gpu, model, culling, body in items:
            program["model"].write(mat4_bytes(model))
            (self.ctx.enable if culling else self.ctx.disable)(moderngl.CULL_FACE)
            vao = gpu.vao(self.ctx, program, body=body)
            if vao is not None:
                vao.render(moderngl.TRIANGLES)

    def _colour_pass(self, obj: SceneObject, camera: Camera, light: Light, paper_on_surface: bool) -> None:
        """The dissertation's pass for one object (listing 8 with listing 6's GL state), laying
        the paper on its surface for the ink pass when `paper_on_surface`."""
        style = obj.style
        defines = style_defines(style, obj.gpu.mesh.texture is not None, paper_on_surface)
        program = self.programs.get("sumie.vert", "sumie.frag", defines)
        self._set_uniforms(program, style, camera, light, obj.model)
        makers = {"brush_texture": lambda: self.textures.flat(f"brush-{style.brush}"),
                  "mesh_texture": lambda: obj.gpu.texture, "tone_texture": lambda: self.textures.flat("tone"),
                  "surface_paper": self.textures.surface_paper}
        bind_sampled(program, makers, SAMPLER_UNITS)
        self.ctx.enable(moderngl.DEPTH_TEST)
        if style.alpha:
            self.ctx.enable(moderngl.BLEND)
            self.ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        else:
            self.ctx.disable(moderngl.BLEND)
        if style.culling:
            self.ctx.enable(moderngl.CULL_FACE)
            self.ctx.cull_face = "back"
        else:
            self.ctx.disable(moderngl.CULL_FACE)
        vao = obj.gpu.vao(self.ctx, program, body=style.thin_strokes)
        if vao is not None:
            vao.render(moderngl.TRIANGLES)

    @current
    def draw_scene(self, objects: list[SceneObject], camera: Camera, light: Light = Light(),
                   effects: Style | None = None) -> None:
        """Render a frame of several objects (no readback). `effects` (default: the first
        object's style) holds the scene-wide switches: depth pre-pass and screen-space passes.
        With them off this is exactly the faithful pipeline."""
        effects = effects or objects[0].style
        # The pre-pass only where it can change the frame (Style.shows_through): without it the
        # depth test alone keeps the front-most surface (tested), and the pre-pass drew all
        # geometry again (92 ms a frame on the 1.7M-face airplane).
        prepass = effects.depth_prepass and any(o.style.shows_through for o in objects)
        own_pass = effects.post_effects and not self.gbuffer_in_colour_pass(objects)
        if own_pass:
            self._scene_gbuffer_pass(objects, camera)  # also the pre-pass
        elif prepass:
            self._depth_prepass(objects, camera)
        # The paper after the objects where nothing blends over it and no earlier pass wrote depth
        # (a discarded fragment leaves the cleared depth, so the paper shows there as before):
        # the same image, without shading paper under the objects (a third of the bunny's skybox).
        paper_last = not (prepass or own_pass or any(o.style.alpha for o in objects))
        paper_on_surface = effects.post_effects and effects.paper_space == "object" and not own_pass
        seen, bands = None, None
        if effects.post_effects:
            if self._post is None:
                self._post = PostPasses(self.ctx, self.programs, self.width, self.height, self.textures)
                self._post.timed = self.timed
            seen = self._post.footprint(effects, camera, [o.gpu.screen_extremes(o.model, camera) for o in objects])
            bands = seen.bands(self._post.margin(effects))
        self.fbo.use()
        if not prepass:
            self.fbo.clear(1.0, 1.0, 1.0, 1.0, depth=1.0)
        if not paper_last:
            with self.timed("paper (skybox)"):
                self._draw_paper(camera, effects)  # covers every pixel, so the pre-pass depth needs no colour clear
        if effects.post_effects and not own_pass:
            self._colour_targets().use()
        self.ctx.depth_func = "<=" if prepass else "<"
        with self.timed("colour (sumie.frag)"):
            for obj in objects:
                self._colour_pass(obj, camera, light, paper_on_surface)
        self.ctx.depth_func = "<"
        if paper_last:
            # ink.frag writes every pixel of its bands, reading no paper drawn there (strokes.frag
            # gives paper no ink wherever it lies): the paper outside them alone, the same image.
            within = outside(bands, self.width, self.height) if effects.ink_effects else None
            self.fbo.use()
            with self.timed("paper (skybox)"):
                self._draw_paper(camera, effects, behind=True, within=within)
        self._result = self.fbo
        if effects.post_effects:
            normal, depth = self._scene_gbuffer_fbo().color_attachments
            paths = self._stroke_vertices(objects, camera, light, effects) if effects.contour_strokes else None
            self._result = self._post.run(
                effects, camera, light, [o.model for o in objects],
                [o.gpu.radius * float(np.linalg.norm(o.model[:3, 0])) for o in objects], seen, bands,
                colour_fbo=self.fbo,
                g_normal=normal, g_depth=depth,
                brush=self.textures.flat(f"brush-{effects.brush}"), paths=paths,
                paper_on_surface=paper_on_surface)

    def _stroke_vertices(self, objects: list[SceneObject], camera: Camera, light: Light,
                         effects: Style) -> tuple[np.ndarray, np.ndarray]:
        """Every object's brush strokes along its contours this frame, as indexed triangles
        (paths.py), each object with its own width, taper and pressure; one draw call for all."""
        from toolkit.rendering.paths import StrokeStyle, join_triangles, stroke_vertices

        view, proj = camera.view(), camera.projection(self.width / self.height)
        pieces = []
        with self.timed("strokes (CPU)"):
            for obj in objects:
                s = obj.style
                to_light = np.asarray(light.position) - obj.model[:3, 3]
                shape = StrokeStyle(s.line_width, s.taper, s.pressure, s.stroke_jitter, s.stroke_length,
                                    s.stroke_gaps, s.atmosphere, s.crease_angle, self.seed)
                thin = obj.gpu.thin_parts if s.thin_strokes else None
                pieces.append(stroke_vertices(obj.gpu.edge_graph, obj.model, view, proj, (self.width, self.height),
                                              to_light / max(np.linalg.norm(to_light), 1e-9), shape, thin))
            return join_triangles(pieces)

    def draw(self, gpu: GpuMesh, style: Style, camera: Camera, light: Light = Light(),
             model: np.ndarray | None = None, *, front_only: bool = False) -> None:
        """Render one mesh (no readback). front_only forces the depth pre-pass: only the
        front-most surface is shaded, the reference for measuring back-face leak (the same frame
        where nothing can show through: `Style.shows_through`)."""
        if front_only and not style.depth_prepass:
            style = style.updated(depth_prepass=True)
        obj = SceneObject(gpu, style, np.eye(4) if model is None else model)
        self.draw_scene([obj], camera, light)

    @property
    def result(self) -> moderngl.Framebuffer:
        """The framebuffer holding the last frame (the viewer blits it to its window)."""
        return self._result

    def _readback(self, fbo: moderngl.Framebuffer, components: int, dtype: str, attachment: int = 0,
                  rect: tuple[int, int, int, int] | None = None, *, copy: bool = True) -> np.ndarray:
        """The one place pixels come back: (H, W, components), top row first; only the pixel
        rectangle `rect` (x, y, w, h from the bottom left) when given. copy=False: a read-only
        view of the bytes read (rows reversed), for a caller that copies what it keeps anyway."""
        x, y, w, h = rect or (0, 0, self.width, self.height)
        raw = fbo.read(viewport=(x, y, w, h), components=components, attachment=attachment, dtype=dtype, alignment=1)
        kind = {"f1": np.uint8, "f4": np.float32}[dtype]
        pixels = np.frombuffer(raw, kind).reshape(h, w, components)[::-1]
        return pixels.copy() if copy else pixels

    @current
    def read(self) -> np.ndarray:
        """The last frame as (H, W, 3) uint8, top row first."""
        return self._readback(self._result, 3, "f1")

    def render(self, gpu: GpuMesh, style: Style, camera: Camera, light: Light = Light(),
               model: np.ndarray | None = None, *, front_only: bool = False) -> np.ndarray:
        """Draw one frame and read it back."""
        self.draw(gpu, style, camera, light, model, front_only=front_only)
        return self.read()

    @current
    def gbuffer(self, gpu: GpuMesh, camera: Camera, model: np.ndarray | None = None, *,
                facing_z: float = FACING_Z) -> GBuffer:
        """Render the reference buffers of the front-most surface (culling off, no blending):
        truth.frag's depth, face id and facing, one RG32F target (RGBA32F for face ids that a
        float32 channel cannot hold exactly)."""
        wide = gpu.mesh.face_count >= EXACT_IDS
        fbo = self._truth_fbo(wide)
        model = np.eye(4) if model is None else model
        self._draw_gbuffer(fbo, [(gpu, model, False, False)], camera, frag="truth.frag",
                           defines={"WIDE_IDS": int(wide)}, uniforms={"facing_z": facing_z})
        # Only the mesh's screen rectangle comes back; everything outside it is off the object.
        x, y, w, h = footprint(camera, [gpu.screen_extremes(model, camera)], self.width, self.height).rect(2)
        out = GBuffer(np.full((self.height, self.width), np.inf, np.float32),
                      np.full((self.height, self.width), -1, np.int64), np.zeros((self.height, self.width), bool))
        if w == 0 or h == 0:  # wholly off screen
            return out
        # Each value copied once into the frame-sized arrays; ids + 1 are exact integers, 0 off the object.
        truth = self._readback(fbo, 4 if wide else 2, "f4", 0, (x, y, w, h), copy=False)
        box = slice(self.height - y - h, self.height - y), slice(x, x + w)
        if wide:
            on, out.facing[box] = truth[..., 3] > 0, truth[..., 3] > 1.5
            ids = truth[..., 1].astype(np.int64) + (truth[..., 2].astype(np.int64) << 24)
        else:
            on, out.facing[box] = truth[..., 1] != 0, truth[..., 1] > 0
            ids = np.abs(truth[..., 1]).astype(np.int64)
        out.depth[box] = np.where(on, truth[..., 0], np.inf)
        out.face_id[box] = ids - 1
        return out

    def _truth_fbo(self, wide: bool) -> moderngl.Framebuffer:
        """gbuffer()'s target, RG32F or (`wide`) RGBA32F, with its depth buffer (made once each)."""
        if wide not in self._truth_fbos:
            size = (self.width, self.height)
            self._truth_fbos[wide] = self.ctx.framebuffer(
                color_attachments=[self.ctx.texture(size, 4 if wide else 2, dtype="f4")],
                depth_attachment=self.ctx.depth_texture(size))
        return self._truth_fbos[wide]

    @current
    def visible_edges(self, gpu: GpuMesh, camera: Camera, segments: np.ndarray, *,
                      model: np.ndarray | None = None) -> np.ndarray:
        """(H, W) bool: pixels of object-space `segments` (S, 2, 3) that the mesh does not hide.

        The mesh is drawn depth-only (culling off) with a slope-scaled polygon offset, then the
        segments as 1-px lines with a depth test: the object-space half of the line truth."""
        if self._lines_fbo is None:
            size = (self.width, self.height)
            self._lines_fbo = self.ctx.framebuffer(color_attachments=[self.ctx.renderbuffer(size, 1)],
                                                   depth_attachment=self.ctx.depth_renderbuffer(size))
        program = self.programs.get("feature_lines.vert", "feature_lines.frag")
        program["model"].write(mat4_bytes(np.eye(4) if model is None else model))
        program["view"].write(mat4_bytes(camera.view()))
        program["proj"].write(mat4_bytes(camera.projection(self.width / self.height)))
        self._lines_fbo.use()
        self._lines_fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.disable(moderngl.BLEND | moderngl.CULL_FACE)
        self.ctx.depth_func = "<"
        program["value"].value, program["pull"].value = 0.0, 0.0
        self.ctx.polygon_offset = 1.0, 1.0
        gpu.vao(self.ctx, program).render(moderngl.TRIANGLES)
        self.ctx.polygon_offset = 0.0, 0.0
        if len(segments):
            program["value"].value, program["pull"].value = 1.0, 1e-3
            vbo = self.ctx.buffer(np.ascontiguousarray(segments, np.float32).tobytes())
            vao = self.ctx.vertex_array(program, [(vbo, "3f", "in_position")])
            self.ctx.depth_func = "<="
            vao.render(moderngl.LINES)
            self.ctx.depth_func = "<"
            vao.release()
            vbo.release()
        return self._readback(self._lines_fbo, 1, "f1")[..., 0] > 127

    @current
    def finish(self) -> None:
        """Wait for the GPU (frame timing synchronises here)."""
        self.ctx.finish()

    @current
    def release(self) -> None:
        """Free every GL object this renderer made (textures, framebuffers, programs, passes);
        meshes it uploaded are the caller's (GpuMesh.release). The context stays."""
        # moderngl rebinds the last bound framebuffer when it makes a new one: bind framebuffer 0
        # first, or the next renderer on this context would rebind a deleted one (GL error).
        self.ctx.detect_framebuffer(0).use()
        self.textures.release()
        for obj in [self.depth, self.fbo,
                    *self._sky_vaos.values(), *self.fbo.color_attachments]:
            obj.release()
        for fbo in (*self._truth_fbos.values(), self._scene_gbuffer, self._lines_fbo, self._depth_fbo):
            if fbo is not None:
                for attachment in [*fbo.color_attachments, fbo.depth_attachment]:
                    if attachment is not None and attachment is not self.depth:
                        attachment.release()
                fbo.release()
        for fbo in (self._mrt_fbo, self._gbuffer_clear):  # attachments released with their owners
            if fbo is not None:
                fbo.release()
        if self._post is not None:
            self._post.release()
        self.programs.release()
        self._truth_fbos.clear()
        self._scene_gbuffer = self._lines_fbo = self._depth_fbo = self._post = None
        self._mrt_fbo = self._gbuffer_clear = None

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc) -> None:
        self.release()
