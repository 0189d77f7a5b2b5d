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
