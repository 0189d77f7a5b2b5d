"""The renderer beyond the dissertation: pre-pass, screen-space lines, ink effects, scenes, animation."""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np
import pytest
from skimage.morphology import skeletonize

from toolkit.camera import Camera, Light
from toolkit.evaluation import metrics as ev
from toolkit.evaluation.linetruth import image_lines
from toolkit.mesh.catalog import get_mesh, sample_meshes_dir
from toolkit.mesh.core import make_mesh
from toolkit.mesh.io import load_mesh
from toolkit.preprocessing.operations import op_normals
from toolkit.rendering.presets import preset_style
from toolkit.rendering.renderer import FACING_Z, SceneObject
from toolkit.rendering.scene import model_matrix
from toolkit.rendering.style import Style

ALPHA = Style(alpha=True, alpha_threshold=0.95, outline_texture=False, unlit_outline=0.0, lit_outline=0.0,
              cel_shader=False)
FRONT = Camera(yaw=0.0, pitch=0.0, distance=1.6)


def _quad(z: float):
    v = np.array([[-0.4, -0.4, z], [0.4, -0.4, z], [0.4, 0.4, z], [-0.4, 0.4, z]], float)
    return make_mesh(f"quad{z}", v, np.array([[0, 1, 2], [0, 2, 3]]))


@pytest.mark.parametrize("culling", [True, False])
def test_prepass_leaves_no_back_layer_in_a_two_layer_scene(gl, small_renderer, culling):
    r = small_renderer
    front, back = r.upload(_quad(0.2)), r.upload(_quad(-0.2))
    style = ALPHA.updated(culling=culling)
    light = Light((3.0, 0.0, 1.5))  # n.l ~ 0.45: a mid grey, so alpha ~ 0.55

    def render(objs, prepass):
        r.draw_scene([SceneObject(g, style) for g in objs], FRONT, light, style.updated(depth_prepass=prepass))
        return r.read().astype(int)

    alone = render([front], True)
    region = r.gbuffer(front, FRONT).mask
    for order in ([back, front], [front, back]):
        leak_with = (np.abs(render(order, True) - alone).max(-1) > 2)[region].mean()
        assert leak_with == 0.0
    leak_without = (np.abs(render([back, front], False) - alone).max(-1) > 2)[region].mean()
    assert leak_without > 0.5  # drawn back to front, the back quad shows through where it projects (~60%)


def test_every_object_gets_the_frames_surface_paper(gl, small_renderer):
    # The ink pass lays one paper for the frame; an object whose own style named another
    # paper_space wrote none into the G-buffer and came out black (API scenes; a scene file now
    # refuses the mismatch).
    from toolkit.rendering.scene import model_matrix

    r = small_renderer
    ink = preset_style("ink")
    gpus = [r.upload(get_mesh("sphere-482")), r.upload(get_mesh("bunny-2503"))]
    models = [model_matrix((-0.35, 0.0, 0.0), 0.0, 0.5), model_matrix((0.35, 0.0, 0.0), 0.0, 0.5)]

    def frame(first_style):
        r.draw_scene([SceneObject(gpus[0], first_style, models[0]), SceneObject(gpus[1], ink, models[1])],
                     Camera(), Light(), ink)
        return r.read()

    same = frame(ink)
    mixed = frame(ink.updated(paper_space="world"))
    assert np.array_equal(mixed, same)
    assert np.median(same[r.gbuffer(gpus[0], Camera(), model=models[0]).mask]) > 100  # paper grey, not black
    for gpu in gpus:
        gpu.release()


def _line_pixels(renderer, gpu, camera, style):
    """Lines alone: every faithful fragment discarded (alpha_skip 1), so only paper and the
    screen-space lines (drawn from the G-buffer) remain."""
    lined = renderer.render(gpu, style.updated(screen_edges=True, alpha=True, alpha_threshold=1.0,
                                               alpha_skip=1.0), camera, Light(tuple(camera.eye())))
    density, _ = ev.ink_density(lined)
    return skeletonize(density > 0.3)


@pytest.mark.parametrize("name", ["box", "sphere-482"])
def test_screen_space_contours_match_ground_truth(gl, ctx, name):
    from toolkit.rendering.renderer import Renderer

    renderer = Renderer(ctx, 256, 192)
    # The box with flat faces (crease-split normals), so its edges are creases in the normal buffer.
    mesh = op_normals(load_mesh(sample_meshes_dir() / "cube.obj"), {"crease": 30.0}) if name == "box" else get_mesh(name)
    gpu = renderer.upload(mesh)
    camera = Camera(yaw=35.0, pitch=25.0, distance=2.0)
    style = Style(unlit_outline=0.0, lit_outline=0.0, outline_texture=False, stroke_brush=False,
                  line_width=2.0, taper=0.0, pressure=0.0, crease_angle=60.0)
    lines = _line_pixels(renderer, gpu, camera, style)
    gb = renderer.gbuffer(gpu, camera)
    truth = image_lines(gb.face_id, gb.depth, mesh, camera, crease_angle=60.0,
                        pixel_angle=camera.pixel_angle(192))
    acc = ev.edge_accuracy(lines, truth.lines, tolerance=2.0)
    assert acc["precision"] >= 0.9 and acc["recall"] >= 0.9, acc
    if name == "sphere-482":  # one closed contour: covered by one stroke, no breaks
        cont = ev.contour_continuity(lines, truth.contour, tolerance=2.0)
        assert cont["contour_covered_by_one"] >= 0.9 and cont["contour_breaks_per_100px"] == 0.0


@pytest.mark.parametrize("part, on", [
    ("depth_prepass", True), ("screen_edges", True), ("bleed", 2.0), ("granulation", 0.8), ("atmosphere", 1.0),
])
def test_each_part_switched_off_renders_the_faithful_image(gl, small_renderer, part, on):
    gpu = small_renderer.upload(get_mesh("bunny"))
    base = Style(alpha=True, alpha_threshold=0.9, culling=False)  # where the pre-pass matters
    faithful = small_renderer.render(gpu, base, Camera())
    switched_on = small_renderer.render(gpu, base.updated(**{part: on}), Camera())
    assert np.abs(switched_on.astype(int) - faithful).max() > 8  # the part does something
    off = {"depth_prepass": False, "screen_edges": False}.get(part, 0.0)
    switched_off = small_renderer.render(gpu, base.updated(**{part: off}), Camera())
    assert np.array_equal(switched_off, faithful)


def test_atmosphere_lightens_the_distant_object(gl, small_renderer):
    gpu = small_renderer.upload(get_mesh("sphere-482"))
    style = Style(atmosphere=1.0, cel_shader=False)
    near, far = model_matrix((-0.4, 0.0, 0.4), scale=0.5), model_matrix((0.4, 0.0, -2.0), scale=0.5)
    small_renderer.draw_scene([SceneObject(gpu, style, near), SceneObject(gpu, style, far)], Camera(yaw=0, pitch=0), Light())
    image = small_renderer.read()
    small_renderer.draw_scene([SceneObject(gpu, style, near), SceneObject(gpu, style, far)], Camera(yaw=0, pitch=0),
                              Light(), style.updated(atmosphere=0.001))  # same passes, no haze
    plain = small_renderer.read()
    w = image.shape[1]
    paper = float(np.percentile(plain, 95))

    def ink_kept(cols: slice) -> float:  # ink with haze over ink without, in that part of the image
        return float((paper - image[:, cols].astype(float)).clip(0).sum() / (paper - plain[:, cols].astype(float)).clip(0).sum())

    near, far = ink_kept(slice(0, w // 3)), ink_kept(slice(w // 2, w))
    assert far < 0.85 and far < near - 0.1, (near, far)  # measured: near 0.98, far 0.78


def test_screen_paper_stays_put_world_paper_turns(gl, small_renderer):
    gpu = small_renderer.upload(get_mesh("sphere-482"))
    corner = (slice(0, 20), slice(0, 20))
    frames = {}
    for space in ("screen", "world"):
        style = Style(granulation=0.5, paper_space=space)
        frames[space] = [small_renderer.render(gpu, style, Camera(yaw=y))[corner].astype(int) for y in (0.0, 40.0)]
    assert np.array_equal(*frames["screen"])
    assert np.abs(frames["world"][0] - frames["world"][1]).max() > 2


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_animation_export_writes_the_stated_number_of_frames(tmp_path, suffix):
    import imageio.v2 as imageio

    from toolkit.cli.main import main

    out = tmp_path / f"spin{suffix}"
    assert main(["animate", "sphere-482", "-o", str(out), "--frames", "5", "--width", "64", "--height", "48"]) == 0
    if suffix == ".gif":
        assert len(imageio.mimread(out)) == 5
    else:
        import imageio_ffmpeg

        assert imageio_ffmpeg.count_frames_and_secs(str(out))[0] == 5


@pytest.mark.parametrize("fps, delay_ms", [(12, 80), (13, 80), (50, 20)])
def test_a_gif_plays_at_the_nearest_rate_its_delays_can_hold(tmp_path, fps, delay_ms):
    # Pillow floors a delay to whole 1/100 s: 13 fps was stored as 70 ms (14.3 fps), not 80 (12.5).
    from PIL import Image

    from toolkit.cli.main import main

    out = tmp_path / "spin.gif"
    assert main(["animate", "sphere-482", "-o", str(out), "--frames", "2", "--fps", str(fps),
                 "--width", "32", "--height", "24"]) == 0
    with Image.open(out) as gif:
        assert gif.info["duration"] == delay_ms


def test_an_mp4_keeps_the_size_asked_for(capfd, tmp_path):
    # Even sides that are no multiple of 8: imageio resized them (36x18 -> 40x24) with its own
    # warning line beside sumie's, while sumie reported the size asked for.
    import imageio.v2 as imageio

    from toolkit.cli.main import main

    out = tmp_path / "small.mp4"
    assert main(["animate", "sphere-482", "-o", str(out), "--frames", "2", "--width", "36", "--height", "18"]) == 0
    assert capfd.readouterr().err == ""
    with imageio.get_reader(out) as reader:
        assert reader.get_data(0).shape == (18, 36, 3)


def test_mp4_frames_reach_the_encoder_as_they_come(tmp_path):
    """A long MP4 takes constant memory: when the next frame is made, the ones before it have
    been encoded and freed (a gathered list kept them all: 100,000 frames ran out of memory)."""
    import weakref

    from toolkit.rendering.animation import write_video

    made, most_alive = [], 0

    def frames():
        nonlocal most_alive
        for i in range(8):
            most_alive = max(most_alive, sum(ref() is not None for ref in made))
            frame = np.full((48, 64, 3), 30 * i, np.uint8)
            made.append(weakref.ref(frame))
            yield frame
            del frame

    assert write_video(tmp_path / "long.mp4", frames(), fps=12) == 8
    assert most_alive <= 1, most_alive


def test_scene_file_renders_and_bad_scene_keys_are_named(tmp_path, capsys):
    from toolkit.cli.main import main

    out = tmp_path / "scene.png"
    scene = tmp_path.parent / "scene.toml"
    scene.write_text('[effects]\ndepth_prepass = true\n[[object]]\nmesh = "sphere-482"\nposition = [-0.3, 0, 0]\n'
                     '[[object]]\nmesh = "cow"\nposition = [0.4, 0, -0.5]\nstyle = { cel_shader = false }\n')
    assert main(["render", str(scene), "-o", str(out), "--width", "64", "--height", "48"]) == 0
    assert "scene of 2 objects" in capsys.readouterr().out
    scene.write_text('[[object]]\nmesh = "cow"\nstyle = { wobble = 9.0 }\n')
    assert main(["render", str(scene), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "object[0].style.wobble" in err and "out of range" in err


def test_screen_paper_alone_is_not_a_silent_no_op(gl, small_renderer):
    gpu = small_renderer.upload(get_mesh("sphere-482"))
    world = small_renderer.render(gpu, Style(), Camera())
    screen = small_renderer.render(gpu, Style(paper_space="screen"), Camera())
    assert np.abs(world.astype(int) - screen).max() > 2


def test_post_passes_cover_the_projected_mesh_not_its_bounding_sphere(gl, small_renderer):
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.region import footprint

    mesh = get_mesh("bunny")
    x, y, w, h = footprint(Camera(), [small_renderer.upload(mesh).extremes[:, :3]], 1024, 768).rect(0)
    assert w * h < 0.6 * 1024 * 768  # the sphere's rectangle was 97% of the frame
    # Every projected vertex lies inside it.
    cam = Camera()
    clip = np.c_[mesh.vertices, np.ones(len(mesh.vertices))] @ (cam.projection(1024 / 768) @ cam.view()).T
    px = np.clip((clip[:, :2] / clip[:, 3:] + 1) / 2 * [1024, 768], 0, [1024, 768])  # on screen
    assert px[:, 0].min() >= x and px[:, 0].max() <= x + w and px[:, 1].min() >= y and px[:, 1].max() <= y + h


def test_ink_from_an_earlier_frame_does_not_bleed_into_the_next(gl):
    # A tight rectangle leaves the ink target's texels outside it untouched: ink.frag reads
    # past its rectangle by the bleed radius, so the target is cleared each frame.
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.renderer import Renderer
    from toolkit.rendering.style import Style

    style = Style(depth_prepass=True, screen_edges=True, bleed=2.0, granulation=0.5)
    with Renderer(gl, 512, 384) as used, Renderer(gl, 512, 384) as fresh:
        used.render(used.upload(get_mesh("bunny")), style, Camera(yaw=40.0))
        after = used.render(used.upload(get_mesh("bamboo")), style, Camera()).astype(int)
        alone = fresh.render(fresh.upload(get_mesh("bamboo")), style, Camera()).astype(int)
    assert np.abs(after - alone).max() <= 1


def test_line_targets_hold_no_texels_of_an_earlier_frame(gl):
    """A frame after another equals the same frame drawn first. The line passes cover bands cut
    to the hull (region.py), and strokes.frag reads dist_h texels past them: those held an
    earlier view's lines until the target was cleared each frame (bunny10k: 164 levels)."""
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.renderer import Renderer
    from toolkit.rendering.style import Style

    style = Style(depth_prepass=True, screen_edges=True, bleed=2.0, granulation=0.5)
    with Renderer(gl, 320, 240) as used, Renderer(gl, 320, 240) as fresh:
        mesh = used.upload(get_mesh("bunny10k"))
        used.render(mesh, style, Camera(yaw=30.0))
        after = used.render(mesh, style, Camera(yaw=200.0))
        alone = fresh.render(fresh.upload(get_mesh("bunny10k")), style, Camera(yaw=200.0))
    assert np.array_equal(after, alone)


def test_post_targets_made_at_first_use_give_the_frames_of_a_fresh_renderer(gl):
    """The intermediate targets are made when a style first needs them (the ink preset uses
    neither screen edges nor the composed copy): an ink frame, then lines alone (both targets
    made mid-life), then ink again equal each frame drawn by a fresh renderer, and release
    frees what was made."""
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.presets import preset_style
    from toolkit.rendering.renderer import Renderer
    from toolkit.rendering.style import Style

    ink, lines = preset_style("ink"), Style(depth_prepass=True, screen_edges=True)
    mesh = get_mesh("bunny10k")
    with Renderer(gl, 320, 240) as used:
        gpu = used.upload(mesh)
        frames = [used.render(gpu, style, Camera(yaw=yaw)) for style, yaw in ((ink, 30.0), (lines, 200.0), (ink, 30.0))]
        gpu.release()
    for frame, (style, yaw) in zip(frames, ((ink, 30.0), (lines, 200.0), (ink, 30.0))):
        with Renderer(gl, 320, 240) as fresh:
            gpu = fresh.upload(mesh)
            assert np.array_equal(frame, fresh.render(gpu, style, Camera(yaw=yaw)))
            gpu.release()


def test_a_mesh_texture_is_uploaded_only_when_a_style_samples_it(gl):
    """`sumie render sphere-482` (its 512-texel texture unused by the default styles) uploaded
    and mipmapped the texture at every start: now a frame that does not sample it makes none,
    one that does (model texture, the tone texture's shading) makes it, and its frame is what a
    mesh whose texture was made before the first frame gives."""
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.presets import preset_style
    from toolkit.rendering.renderer import Renderer
    from toolkit.rendering.style import Style

    mesh = get_mesh("sphere-482")
    assert mesh.texture is not None
    with Renderer(gl, 160, 120) as renderer:
        lazy = renderer.upload(mesh)
        for style in (Style(), preset_style("ink")):
            renderer.render(lazy, style, Camera())
            assert "texture" not in vars(lazy)
        textured = Style(model_texture=True)
        frame = renderer.render(lazy, textured, Camera())
        assert "texture" in vars(lazy)
        eager = renderer.upload(mesh)
        _ = eager.texture  # made before any frame, as every upload did
        assert np.array_equal(frame, renderer.render(eager, textured, Camera()))
        assert not np.array_equal(frame, renderer.render(eager, Style(), Camera()))  # the texture shows
        for gpu in (lazy, eager):
            gpu.release()


def test_bands_hold_every_pixel_near_the_object_and_fewer_than_its_rectangle(gl, small_renderer):
    """Every object pixel grown by the margin lies in a band; the bands cover less than the
    rectangle where the silhouette is not a box (the passes cost per pixel covered)."""
    from scipy import ndimage

    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.region import footprint
    from toolkit.rendering.renderer import Renderer

    with Renderer(gl, 512, 384) as renderer:
        for name, camera in [("bunny", Camera()), ("bamboo", Camera(yaw=120.0, pitch=40.0)),
                             ("sphere-482", Camera(distance=0.9)), ("cartoon-airplane", Camera(yaw=250.0))]:
            gpu = renderer.upload(get_mesh(name))
            on = renderer.gbuffer(gpu, camera).face_id[::-1] >= 0  # rows bottom-up, as GL's y
            near = ndimage.binary_dilation(on, np.ones((13, 13), bool))  # margin 6 in x and y
            covered = np.zeros_like(on)
            seen = footprint(camera, [gpu.extremes[:, :3]], 512, 384)
            bands = seen.bands(6)
            for x, y, w, h in bands:
                covered[y:y + h, x:x + w] = True
            assert not (near & ~covered).any(), name
            x, y, w, h = seen.rect(6)
            assert covered.sum() <= w * h, name
            if name == "bunny":
                assert covered.sum() < 0.85 * w * h
            gpu.release()


def test_releasing_a_mesh_of_another_context_leaves_the_current_one_intact(gl):
    # A mesh released while another context was current deleted that context's objects with the
    # same GL names (the runner's worker renderer, released from a test or the API, took the
    # session renderer's stroke-pass vertex array: no strokes, GL_INVALID_OPERATION).
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.gl import create_context, make_current
    from toolkit.rendering.renderer import Renderer
    from toolkit.rendering.style import Style

    style = Style(depth_prepass=True, screen_edges=True)
    other = create_context()
    with Renderer(other, 64, 48) as elsewhere, Renderer(gl, 160, 120) as here:
        theirs = elsewhere.upload(get_mesh("sphere-482"))
        elsewhere.render(theirs, style, Camera())
        mine = here.upload(get_mesh("bunny"))
        before = here.render(mine, style, Camera())
        make_current(gl)
        theirs.release()  # the other context's names, while this one is current
        make_current(gl)
        _ = gl.error
        after = here.render(mine, style, Camera())
        assert gl.error == "GL_NO_ERROR"
        assert np.array_equal(after, before)
    other.release()
    make_current(gl)


def test_the_depth_only_pre_pass_gives_the_g_buffer_pre_pass_image(gl, small_renderer, monkeypatch):
    # depth_prepass without screen-space passes writes depth alone (0.72-0.74x the frame time at
    # 1024x768 here): the image must be the one the full G-buffer pre-pass gave.
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.style import Style

    style = Style(alpha=True, alpha_threshold=0.9, culling=False, depth_prepass=True)
    gpu = small_renderer.upload(get_mesh("bunny"))
    depth_only = small_renderer.render(gpu, style, Camera())
    monkeypatch.setattr(small_renderer, "_depth_prepass", small_renderer._scene_gbuffer_pass)
    with_normals = small_renderer.render(gpu, style, Camera())
    assert np.array_equal(depth_only, with_normals)
    assert not np.array_equal(depth_only, small_renderer.render(gpu, style.updated(depth_prepass=False), Camera()))


@pytest.mark.parametrize("style", [
    Style(depth_prepass=True, screen_edges=True, bleed=2.0, granulation=0.5),
    Style(screen_edges=True),
    Style(alpha=True, alpha_threshold=0.9, culling=False, screen_edges=True, bleed=1.0),
    Style(atmosphere=0.8, cel_shader=False),
    Style(alpha_threshold=0.9, alpha_skip=0.3, culling=False, screen_edges=True),  # discards without blending
], ids=["full", "lines-no-prepass", "alpha-lines", "atmosphere", "skip-without-blending"])
def test_the_colour_pass_g_buffer_gives_the_separate_passes_image(gl, small_renderer, monkeypatch, style):
    # Normals and depth now come from extra targets of the colour pass (the 855k airplane's full
    # frame 0.75x): the image must be the one a G-buffer pass of its own gave, bit for bit.
    gpu = small_renderer.upload(get_mesh("cartoon-airplane"))
    together = small_renderer.render(gpu, style, Camera(yaw=20))
    monkeypatch.setattr(small_renderer, "gbuffer_in_colour_pass", lambda objects: False)
    separate = small_renderer.render(gpu, style, Camera(yaw=20))
    assert np.array_equal(together, separate)


@pytest.mark.parametrize("camera", [Camera(yaw=60.0, pitch=10.0, distance=2.5), Camera(distance=0.06)])
def test_gbuffer_read_back_on_the_mesh_rectangle_equals_the_whole_frame(gl, small_renderer, camera):
    # gbuffer() reads back only the mesh's screen rectangle (the metric-speed pass); the rest
    # must be what the whole targets hold there: off the object. distance 0.06: the near plane cuts the mesh (the whole frame is read).
    gpu = small_renderer.upload(get_mesh("cow"))
    gb = small_renderer.gbuffer(gpu, camera)
    truth = small_renderer._readback(small_renderer._truth_fbos[False], 2, "f4")
    on = truth[..., 1] != 0
    assert 0 < on.sum() and np.array_equal(gb.mask, on)
    assert np.array_equal(gb.facing, truth[..., 1] > 0) and 0 < gb.facing.sum() < on.sum()
    assert np.array_equal(gb.depth, np.where(on, truth[..., 0], np.inf))
    assert np.array_equal(gb.face_id, np.where(on, np.rint(np.abs(truth[..., 1])).astype(np.int64) - 1, -1))


@pytest.mark.parametrize("mesh, camera", [("cow", Camera(yaw=60.0, pitch=10.0)), ("bunny", Camera()),
                                          ("sphere-482", Camera(yaw=30.0, pitch=40.0, distance=2.0))])
def test_reference_buffers_hold_what_full_normals_and_ids_gave(gl, small_renderer, mesh, camera):
    # truth.frag writes depth and the face id signed by facing (normal z > FACING_Z) to one
    # RG32F target; the definition it replaced: gbuffer.frag's normals and depth in two float32
    # targets, the facing mask taken from the normals read back. (The ids are checked against
    # the mesh's own geometry by test_linetruth's agreement of the two line truths.)
    gpu = small_renderer.upload(get_mesh(mesh))
    gb = small_renderer.gbuffer(gpu, camera)
    size = (small_renderer.width, small_renderer.height)
    ctx = small_renderer.ctx
    fbo = ctx.framebuffer(color_attachments=[ctx.texture(size, 4, dtype="f4"), ctx.texture(size, 4, dtype="f4")],
                          depth_attachment=ctx.depth_texture(size))
    small_renderer._draw_gbuffer(fbo, [(gpu, np.eye(4), False, False)], camera)
    normal, depth = (small_renderer._readback(fbo, 4, "f4", i) for i in (0, 1))
    on = normal[..., 3] > 0.5
    assert np.array_equal(gb.mask, on)
    assert np.array_equal(gb.facing, on & (normal[..., 2] > FACING_Z))
    assert np.array_equal(gb.depth, np.where(on, depth[..., 0], np.inf))
    assert np.all(gb.face_id[~on] == -1) and 0 <= gb.face_id[on].min() <= gb.face_id[on].max() < gpu.mesh.face_count
    assert ctx.error == "GL_NO_ERROR"
    fbo.release()


def test_reference_buffers_facing_follows_its_threshold(gl, small_renderer):
    # facing_z moves only the sign of the face ids: depth and ids stay, and a lower threshold
    # counts more pixels as facing (every front-most pixel of a closed sphere has n.z > -1).
    gpu = small_renderer.upload(get_mesh("sphere-482"))
    camera = Camera(yaw=30.0, pitch=20.0, distance=2.0)
    loose, default, strict = (small_renderer.gbuffer(gpu, camera, facing_z=z) for z in (-1.0, FACING_Z, 0.99))
    for other in (loose, strict):
        assert np.array_equal(other.face_id, default.face_id) and np.array_equal(other.depth, default.depth)
    assert loose.facing.sum() == loose.mask.sum() > default.facing.sum() > strict.facing.sum() > 0
    assert not (strict.facing & ~default.facing).any() and not (default.facing & ~loose.facing).any()


def test_reference_buffers_hold_face_ids_past_float32_integers(gl, small_renderer):
    # A float32 channel holds integers exactly below 2^24 (16,777,216): a mesh with more faces
    # (MAX_FACES allows 20M) had its ids rounded, so the line truth saw faces that are not there.
    # 2^24 + 5 faces: degenerate ones (no pixel, but each counts as a primitive), then one
    # visible triangle facing the eye, whose id must come back exactly. A Mesh built directly:
    # make_mesh would drop the degenerate faces. About 0.5 GB and 3 s.
    from toolkit.mesh.core import Mesh
    from toolkit.rendering.renderer import EXACT_IDS

    camera = Camera(yaw=0.0, pitch=0.0, distance=2.0)
    eye = camera.eye() / np.linalg.norm(camera.eye())
    side = np.cross(eye, [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)
    up = np.cross(side, eye)
    vertices = np.array([[0, 0, 0], -0.4 * side - 0.4 * up, 0.4 * side - 0.4 * up, 0.5 * up], np.float32)
    faces = np.zeros((EXACT_IDS + 5, 3), np.int32)
    faces[-1] = (1, 2, 3)
    mesh = Mesh("ids", vertices, faces, np.tile(eye.astype(np.float32), (4, 1)))
    gpu = small_renderer.upload(mesh)
    gb = small_renderer.gbuffer(gpu, camera)
    gpu.release()
    del faces, mesh, gpu
    h, w = gb.mask.shape
    assert gb.mask[h // 2, w // 2] and 0.05 * h * w < gb.mask.sum() < 0.5 * h * w
    assert np.all(gb.face_id[gb.mask] == EXACT_IDS + 4)
    assert np.all(gb.facing[gb.mask]) and np.allclose(gb.depth[gb.mask], 2.0, atol=0.2)


DARK_PAPER = np.random.default_rng(5).integers(4, 16, (64, 64, 3), dtype=np.uint8)


@pytest.mark.parametrize("mesh, style, paper", [
    ("cow", Style(depth_prepass=True, screen_edges=True, bleed=2.0, granulation=0.5, paper_age=0.8), None),
    ("bamboo", preset_style("ink"), None), ("sphere-482", preset_style("ink", paper_age=0.7, paper_tone="silk"), None),
    ("cow", preset_style("ink"), DARK_PAPER),
])
def test_a_frame_does_not_depend_on_the_scissor_bands(gl, ctx, monkeypatch, mesh, style, paper):
    # The post passes run on bands of rows around the objects (an optimisation); a background
    # pixel inside a band takes ink.frag's paper, one outside the skybox's. They must be the same
    # texel, or the band edges show (they did: up to 34 pixels of a 512x384 frame by one level;
    # on a dark paper strokes.frag read the skybox's 8-bit rounding as ink, past its 1% dead zone).
    import toolkit.rendering.region as region
    from toolkit.camera import framed
    from toolkit.rendering.renderer import Renderer

    renderer = Renderer(ctx, 512, 384, texture_set=None if paper is None else {"paper": paper})
    gpu = renderer.upload(get_mesh(mesh))
    frames = []
    for yaw in (0.0, 200.0):
        camera = framed(Camera(yaw=yaw), gpu.radius, style.frame_fill) if style.frame_fill else Camera(yaw=yaw)
        banded = renderer.render(gpu, style, camera)
        with monkeypatch.context() as m:
            m.setattr(region.Footprint, "bands", lambda self, margin, count=region.BANDS: [(0, 0, self.width, self.height)])
            whole = renderer.render(gpu, style, camera)
        frames.append((banded, whole))
    renderer.release()
    for banded, whole in frames:
        assert np.array_equal(banded, whole), f"{(banded != whole).any(axis=-1).sum()} pixels differ"


def test_a_prepass_that_cannot_change_the_frame_is_skipped(gl, small_renderer, monkeypatch):
    # Without blending or alpha skip the depth test alone keeps the front-most surface: the
    # pre-pass drew all geometry again for nothing (92 ms a frame on the 1.7M-face airplane).
    gpu = small_renderer.upload(get_mesh("cow"))
    for style in (Style(depth_prepass=True, screen_edges=True, bleed=2.0), preset_style("ink")):
        calls = []
        monkeypatch.setattr(small_renderer, "_depth_prepass", lambda *a: calls.append(a))
        skipped = small_renderer.render(gpu, style, Camera())
        monkeypatch.undo()
        assert not calls
        assert np.array_equal(skipped, small_renderer.render(gpu, style.updated(depth_prepass=False), Camera()))
    blended = Style(alpha=True, alpha_threshold=0.9, culling=False, depth_prepass=True)
    calls = []
    real = small_renderer._depth_prepass
    monkeypatch.setattr(small_renderer, "_depth_prepass", lambda *a: (calls.append(a), real(*a)))
    small_renderer.render(gpu, blended, Camera())
    assert len(calls) == 1  # where blending shows the back, it still runs
    gpu.release()


def _on_boundary(points: np.ndarray, polygon: np.ndarray, tolerance: float) -> np.ndarray:
    """Whether each point lies within `tolerance` pixels of the closed polygon's edges."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    ab = b - a
    t = np.clip(((points[:, None] - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0, 1)
    return (np.linalg.norm(points[:, None] - (a + t[..., None] * ab), axis=-1) <= tolerance).any(axis=1)


def _point_sets():
    """Point sets a footprint can bring: noise, a disc's rim (every point a vertex), a grid
    (collinear points on every side), repeats, a line, tiny sets, and projected meshes."""
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.region import footprint

    rng = np.random.default_rng(7)
    angle = rng.uniform(0, 2 * np.pi, 500)
    grid = np.stack(np.meshgrid(np.arange(-3.0, 40), np.arange(5.0, 30)), -1).reshape(-1, 2)
    yield "noise", rng.normal(300, 80, (20_000, 2))
    yield "rim", np.c_[np.cos(angle), np.sin(angle)] * 200 + 256
    yield "grid", grid
    yield "repeats", np.repeat(rng.uniform(0, 50, (30, 2)), 4, axis=0)
    yield "line", np.c_[np.arange(20.0), 2 * np.arange(20.0) + 1]
    yield "two", np.array([[1.0, 2.0], [5.0, 3.0]])
    for name in ("bunny", "cow", "cartoon-airplane", "sphere-482"):
        vertices = get_mesh(name).vertices.astype(np.float64)
        for yaw, pitch in ((30.0, 15.0), (0.0, 0.0), (90.0, 0.0), (240.0, 15.0), (0.0, 90.0)):
            yield f"{name} {yaw} {pitch}", footprint(Camera(yaw=yaw, pitch=pitch), [vertices], 1024, 768).points


def test_screen_hull_is_opencvs_polygon():
    """The footprint's hull, by hand since OpenCV's import cost 50 ms of every ink start (a
    Footprint's bands follow from it): the same vertices as cv2.convexHull (an independent
    implementation, Sklansky's scan), counter-clockwise, every point inside; where a vertex is
    one hull's alone it lies on the other's edge, within 1e-6 pixels (three points on a line
    within rounding)."""
    import cv2

    from toolkit.rendering.region import convex_hull

    for name, points in _point_sets():
        mine = convex_hull(points)
        theirs = cv2.convexHull(points.astype(np.float32)).reshape(-1, 2).astype(np.float64)
        if len(theirs) < 3:  # cv2 returns the extreme points of a line or pair
            assert len(mine) < 3, name
            continue
        assert len(mine) == len(set(map(tuple, mine))) >= 3, name
        area = 0.5 * np.sum(mine[:, 0] * np.roll(mine[:, 1], -1) - np.roll(mine[:, 0], -1) * mine[:, 1])
        assert area > 0, name  # counter-clockwise with y up, as cv2's
        ours, others = set(map(tuple, mine)), set(map(tuple, theirs))
        assert len(ours ^ others) <= 2, name
        if ours - others:
            assert _on_boundary(np.array(sorted(ours - others)), theirs, 1e-6).all(), name
        if others - ours:
            assert _on_boundary(np.array(sorted(others - ours)), mine, 1e-6).all(), name
        # Every point inside: left of (or on) each counter-clockwise edge, within rounding.
        a, b = mine, np.roll(mine, -1, axis=0)
        p = points.astype(np.float32).astype(np.float64)
        side = (b - a)[:, 0] * (p[:, None, 1] - a[:, 1]) - (b - a)[:, 1] * (p[:, None, 0] - a[:, 0])
        assert side.min() >= -1e-6 * np.abs(p).max() ** 2, name


def _clipped_extent(polygon: np.ndarray, y_lo: float, y_hi: float) -> tuple[float, float]:
    """x-extent of a convex polygon cut to the rows y_lo..y_hi, by Sutherland-Hodgman clipping
    against the two lines (an independent construction of what the bands need)."""
    def clip(points, keep, at):
        out = []
        for a, b in zip(points, points[1:] + points[:1]):
            if keep(a):
                out.append(a)
            if keep(a) != keep(b):
                t = (at - a[1]) / (b[1] - a[1])
                out.append((a[0] + t * (b[0] - a[0]), at))
        return out

    points = clip([tuple(p) for p in polygon.tolist()], lambda p: p[1] >= y_lo, y_lo)
    points = clip(points, lambda p: p[1] <= y_hi, y_hi) if points else []
    return (min(p[0] for p in points), max(p[0] for p in points)) if points else (np.inf, -np.inf)


def test_band_extents_are_the_hull_clipped_to_each_slab():
    """The bands' x-extents, all slabs at once (a loop per band cost 1.9 ms a frame), against
    clipping the hull to each slab: equal within rounding, and none for a slab it misses; the
    slabs run past the hull on both sides and through its vertices' own rows."""
    from toolkit.rendering.region import _hull_extents, convex_hull

    for name, points in _point_sets():
        hull = convex_hull(points)
        if len(hull) < 3:
            continue
        y0, y1 = hull[:, 1].min(), hull[:, 1].max()
        lo = np.concatenate([np.linspace(y0 - 30, y1 + 10, 23), hull[:3, 1], [np.floor(y0)]])
        hi = lo + np.concatenate([np.full(23, 7.0), [0.0, 2.5, 40.0], [0.0]])
        lows, highs = _hull_extents(hull, lo, hi)
        for k in range(len(lo)):
            want = _clipped_extent(hull, lo[k], hi[k])
            if np.isinf(want[0]):
                assert lows[k] > highs[k], (name, k)
            else:
                assert abs(lows[k] - want[0]) <= 1e-9 * 2048 and abs(highs[k] - want[1]) <= 1e-9 * 2048, (name, k)


def test_a_meshs_hull_points_give_the_bands_of_all_its_vertices(gl, small_renderer):
    """Above HULL_FROM vertices the footprint projects the mesh's 3D hull (the bunny's 1,640
    of 28,088 vertices, 2.2 ms less a frame): the same rectangle and bands as every vertex, from
    near, far, above and below."""
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.region import footprint
    from toolkit.rendering.renderer import HULL_FROM

    for name in ("bunny", "airplane"):
        gpu = small_renderer.upload(get_mesh(name))
        vertices = gpu.mesh.vertices.astype(np.float64)
        assert len(vertices) > HULL_FROM and len(gpu.extremes) < len(vertices) / 10, name
        for yaw, pitch, distance in ((30.0, 15.0, 1.5), (200.0, -60.0, 0.5), (95.0, 85.0, 3.0), (0.0, 0.0, 0.9)):
            camera = Camera(yaw=yaw, pitch=pitch, distance=distance)
            every, hull = (footprint(camera, [p], 1024, 768) for p in (vertices, gpu.extremes[:, :3]))
            for margin in (0, 6, 14):
                assert every.rect(margin) == hull.rect(margin) and every.bands(margin) == hull.bands(margin), name
        gpu.release()


def test_a_large_hulls_silhouette_holds_every_projected_hull_vertex(gl, small_renderer):
    """Above SILHOUETTE_FROM hull points a frame projects only those on the hull's silhouette
    from the eye (sphere-58082: about 1,100 of 58,082; its screen hull cost 12 ms a frame): the
    screen hull of those equals that of all of them from eyes all round, near and far, with the
    mesh turned, scaled and moved; an eye within twice the near distance gets all of them."""
    from toolkit.camera import Camera
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.region import convex_hull, footprint

    gpu = small_renderer.upload(get_mesh("sphere-58082"))
    assert gpu.silhouette is not None
    turned = np.eye(4)
    turned[:3, :3] = 0.6 * np.array([[np.cos(0.7), 0, np.sin(0.7)], [0, 1, 0], [-np.sin(0.7), 0, np.cos(0.7)]])
    turned[:3, 3] = (0.8, -0.2, 0.3)
    rng = np.random.default_rng(3)
    for model in (np.eye(4), turned):
        every = (gpu.extremes @ model.T)[:, :3]
        for yaw, pitch, distance in zip(rng.uniform(0, 360, 40), rng.uniform(-89, 89, 40), rng.uniform(0.8, 4.0, 40)):
            camera = Camera(yaw=float(yaw), pitch=float(pitch), distance=float(distance))
            seen = gpu.screen_extremes(model, camera)
            assert len(seen) < len(every) / 10
            assert np.array_equal(convex_hull(footprint(camera, [seen], 1024, 768).points),
                                  convex_hull(footprint(camera, [every], 1024, 768).points))
    close = Camera(distance=0.4)  # the near plane cuts the sphere: the footprint covers the frame
    assert len(gpu.screen_extremes(np.eye(4), close)) == len(gpu.extremes)
    assert footprint(close, [gpu.screen_extremes(np.eye(4), close)], 64, 48).points is None
    gpu.release()


class SamplesPassed:
    """A pass timer's stand-in that counts each pass's samples passing the depth test instead."""

    def __init__(self, ctx) -> None:
        self.ctx, self.samples = ctx, {}

    @contextmanager
    def measure(self, name: str):
        query = self.ctx.query(samples=True)
        with query:
            yield
        self.samples[name] = query.samples


@pytest.mark.parametrize("style,where", [
    (Style(), "background"), (Style(alpha_skip=0.05), "background"), (preset_style("ink"), "outside the bands"),
    (Style(screen_edges=True, bleed=2.0), "outside the bands"), (Style(screen_edges=True), "background"),
    (Style(alpha=True), "every pixel"), (Style(alpha_skip=0.05, depth_prepass=True), "every pixel")])
def test_paper_is_shaded_under_the_objects_only_where_they_can_show_it(gl, small_renderer, style, where):
    # Where nothing blends and no pass wrote depth before the colour pass, the paper is drawn after
    # the objects, on the pixels they left (their depth still cleared), and where ink.frag follows
    # only outside its bands (it writes every pixel of them): the same image (the faithful frames
    # bit for bit, tested elsewhere; the bands below) without shading paper that is drawn over.
    from toolkit.rendering.region import footprint

    r = small_renderer
    gpu = r.upload(get_mesh("bunny"))
    r.timer = SamplesPassed(gl)
    try:
        r.render(gpu, style, Camera())
    finally:
        samples, r.timer = r.timer.samples["paper (skybox)"], None
    depth = np.frombuffer(r.depth.read(), np.float32).reshape(r.height, r.width)
    background = depth == 1.0
    assert 0 < background.sum() < 0.9 * depth.size
    banded = np.zeros_like(background)
    if r._post is not None:
        for x, y, w, h in footprint(Camera(), [gpu.extremes[:, :3]], r.width, r.height).bands(r._post.margin(style)):
            banded[y:y + h, x:x + w] = True
    want = {"every pixel": depth.size, "background": background.sum(), "outside the bands": (background & ~banded).sum()}
    assert samples == want[where]
    assert where != "outside the bands" or 0 < samples < 0.9 * background.sum()
    gpu.release()


def test_outside_the_bands_is_every_other_pixel_once():
    from toolkit.rendering.region import Footprint, outside

    w, h = 1024, 768
    cases = [[], [(0, 0, w, h)], [(0, 0, 0, 0)], [(10, 700, 50, 68), (3, 0, 1021, 20), (0, 20, 40, 30)]]
    cases += [Footprint(points, w, h).bands(margin) for (_, points), margin in zip(_point_sets(), range(0, 99, 4))]
    for bands in cases:
        count = np.zeros((h, w), int)
        rest = outside(bands, w, h)
        assert all(bw > 0 and bh > 0 and 0 <= x and x + bw <= w and 0 <= y and y + bh <= h for x, y, bw, bh in rest)
        for x, y, bw, bh in bands + rest:
            count[y:y + bh, x:x + bw] += 1
        assert (count == 1).all(), bands
