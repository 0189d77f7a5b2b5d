"""Procedural textures: deterministic, tileable where they tile, the tone ramp as Kang's."""

from __future__ import annotations

import numpy as np

from toolkit.mesh import textures


def test_all_textures_deterministic():
    for name, build in textures.catalogue().items():
        np.testing.assert_array_equal(build(), build(), err_msg=name)


def test_paper_tiles_seamlessly():
    img = textures.paper().astype(float).mean(axis=2)
    seam = np.abs(img[:, 0] - img[:, -1]).mean()
    inner = np.abs(np.diff(img, axis=1)).mean()
    assert seam < 2.0 * inner  # the wrap-around step is like any neighbouring step


def test_tone_ramp_runs_black_to_white_monotonically():
    row = textures.tone()[8, :, 0].astype(int)
    assert row[0] <= 2 and row[-1] >= 253
    assert (np.diff(row) >= 0).all()


def test_brushes_differ_in_dryness():
    means = [textures.brush(**p).mean() for p in textures.BRUSH_PRESETS]
    assert means[0] < means[1] < means[2]  # drier brushes leave more paper


def test_cached_textures_equal_freshly_built_ones(tmp_path, monkeypatch):
    # The cache is keyed by name, seed and the textures module's code: a hit is the same image.
    monkeypatch.setenv("SUMIE_CACHE", str(tmp_path))
    for seed in (0, 3):
        first = textures.built("paper", seed)
        assert (tmp_path / "textures").is_dir()
        again = textures.built("paper", seed)
        assert np.array_equal(first, again) and np.array_equal(first, textures.catalogue(seed)["paper"]())
    assert not np.array_equal(textures.built("paper", 0), textures.built("paper", 3))


def test_paper_mean_is_the_mean_over_pixels_exactly(gl):
    # ink.frag's paper_mean uniform, now summed channel by channel: the same value as the mean
    # over the (N, 3) pixel rows it replaced, bit for bit, for two seeds and an override.
    from toolkit.rendering.texture_set import TextureSet

    override = np.random.default_rng(3).integers(0, 256, (64, 32, 3), dtype=np.uint8)
    for textures_, image in ((TextureSet(gl, None, 0), textures.built("paper", 0)),
                             (TextureSet(gl, None, 5), textures.built("paper", 5)),
                             (TextureSet(gl, {"paper": override}, 0), override)):
        expected = tuple(float(c) for c in image.reshape(-1, 3).mean(axis=0) / 255)
        assert textures_.paper_mean == expected


def test_periodic_resize_is_bilinear_interpolation_that_wraps():
    # Against SciPy's order-1 interpolation on the wrapped grid at the same texel centres.
    from scipy import ndimage

    from toolkit.rendering.texture_set import periodic_resize

    image = np.random.default_rng(2).integers(0, 256, (30, 20), dtype=np.uint8)
    for shape in ((120, 80), (64, 48), (30, 20)):
        rows, cols = ((np.arange(n) + 0.5) * (m / n) - 0.5 for n, m in zip(shape, image.shape))
        grid = np.meshgrid(rows, cols, indexing="ij")
        expected = ndimage.map_coordinates(image.astype(float), grid, order=1, mode="grid-wrap")
        assert np.abs(periodic_resize(image, shape).astype(float) - expected).max() <= 0.5 + 1e-3


def test_the_joint_paper_and_stains_tile_and_its_levels():
    # rgb: the paper tiled 2x2, at every level its own level tiled; alpha: the stains resampled,
    # and from the level of the stains' size on, the stains' own levels.
    from toolkit.rendering.mipmaps import mip_chain
    from toolkit.rendering.texture_set import paper_stains_levels, paper_with_stains

    paper, stains = textures.built("paper", 0), textures.built("stains", 0)
    joint = paper_with_stains(paper, stains)
    assert joint.shape == (2 * paper.shape[0], 2 * paper.shape[1], 4)
    assert np.array_equal(joint[..., :3], np.tile(paper, (2, 2, 1)))
    levels = paper_stains_levels(joint, stains)
    own_paper, own_stains = mip_chain(paper), [stains[..., 0], *(s[..., 0] for s in mip_chain(stains[..., :1]))]
    for k, level in enumerate(levels, start=1):
        assert np.array_equal(level[..., :3], np.tile(own_paper[k - 1] if k <= len(own_paper) else own_paper[-1],
                                                      (2, 2, 1))[:level.shape[0], :level.shape[1]])
        if k >= 2:
            assert np.array_equal(level[..., 3], own_stains[k - 2])
    assert paper_stains_levels(paper_with_stains(paper[:96], stains), stains) is None  # not 4x the stains: the driver's


def test_one_fetch_of_the_joint_tile_is_the_paper_fetch_bit_for_bit_and_the_stains_near_theirs(gl):
    # What sumie.frag's surface paper relies on: texture(paper_stains, p / 2) gives the paper
    # texture's texture(paper, p) exactly at every scale (16x magnified to 25x minified), and the
    # stains texture's texture(stains, p / 2).r exactly where it is minified, within a level on
    # average where it is magnified.
    import moderngl

    from toolkit.rendering.texture_set import TextureSet

    program = gl.program(vertex_shader="""#version 330
        void main() { gl_Position = vec4(vec2(gl_VertexID & 1, gl_VertexID >> 1) * 4.0 - 1.0, 0.0, 1.0); }""",
        fragment_shader="""#version 330
        uniform sampler2D paper, stains, joint;
        uniform float scale;
        layout(location = 0) out vec4 plain;
        layout(location = 1) out vec4 both;
        void main() {
            vec2 p = gl_FragCoord.xy * scale * vec2(1.0, 0.37 + 0.63 * gl_FragCoord.x / 128.0) + vec2(0.3, 0.7);
            plain = vec4(texture(paper, p).rgb, texture(stains, p * 0.5).r);
            both = texture(joint, p * 0.5);
        }""")
    size = (128, 128)
    fbo = gl.framebuffer([gl.texture(size, 4, dtype="f4"), gl.texture(size, 4, dtype="f4")])
    textures_ = TextureSet(gl, None, 0)
    try:
        for unit, texture in enumerate((textures_.flat("paper"), textures_.flat("stains"), textures_.paper_stains())):
            texture.use(unit)
        program["paper"], program["stains"], program["joint"] = 0, 1, 2
        vao = gl.vertex_array(program, [])
        for scale, exact_stains in ((0.0005, False), (0.002, False), (0.01, False), (0.03, True), (0.2, True)):
            program["scale"] = scale
            fbo.use()
            gl.disable(moderngl.BLEND)
            vao.render(moderngl.TRIANGLES, vertices=3)
            plain, both = (np.frombuffer(fbo.read(components=4, attachment=i, dtype="f4"), np.float32).reshape(128, 128, 4)
                           for i in (0, 1))
            assert np.array_equal(plain[..., :3], both[..., :3]), scale
            stain_error = np.abs(plain[..., 3] - both[..., 3]) * 255  # in levels
            if exact_stains:
                assert stain_error.max() == 0, scale
            else:  # measured 0.6-0.75 mean, 12-14 at most: the foxing spots are sharp, the resampled tile blurs them a little
                assert stain_error.mean() <= 1.0 and stain_error.max() <= 16.0, (scale, stain_error.mean(), stain_error.max())
        vao.release()
    finally:
        textures_.release()
        for tex in fbo.color_attachments:
            tex.release()
        fbo.release()
        program.release()
