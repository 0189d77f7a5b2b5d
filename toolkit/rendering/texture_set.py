"""The renderer's own textures (paper, stains, tone ramp, brushes), each uploaded at first use.

A process then makes only the textures its styles sample: a faithful frame needs no surface
paper or stains, and each texture costs its upload and mip levels at start-up.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping

import moderngl
import numpy as np

from toolkit.mesh import textures
from toolkit.rendering.mipmaps import is_power_of_two, mip_chain, mipmapped_texture


TextureSource = moderngl.Texture | moderngl.TextureCube | Callable[[], moderngl.Texture | moderngl.TextureCube]


def bind_sampled(program: moderngl.Program, textures: Mapping[str, TextureSource], units: Mapping[str, int]) -> None:
    """Bind each texture `program` samples to its unit and set its sampler; one the defines
    compiled out is neither made (a function given makes it: TextureSet's) nor bound. All are
    made before any is bound: making one binds it on moderngl's upload unit only, but in order."""
    used = {name: tex() if callable(tex) else tex for name, tex in textures.items() if name in program}
    for name, tex in used.items():
        tex.use(units[name])
        program[name].value = units[name]


def fit_texture(image: np.ndarray, limit: int) -> np.ndarray:
    """`image` scaled (area filter) so neither side exceeds `limit` texels."""
    side = max(image.shape[:2])
    if side <= limit:
        return image
    import warnings  # here, not at import: only an oversized texture needs them (cv2 takes 50 ms)

    import cv2

    warnings.warn(f"texture of {image.shape[1]}x{image.shape[0]} exceeds the GL limit of {limit}: scaled down",
                  stacklevel=3)
    scale = limit / side
    size = (max(1, min(limit, round(image.shape[1] * scale))), max(1, min(limit, round(image.shape[0] * scale))))
    return cv2.resize(image, size, interpolation=cv2.INTER_AREA)


def upload_texture(ctx: moderngl.Context, image: np.ndarray) -> moderngl.Texture:
    """An RGB or RGBA uint8 image (top row first) as a repeating, mipmapped texture; one larger than the
    driver's limit is scaled down to it (with a warning), never left black."""
    image = fit_texture(image, int(ctx.info["GL_MAX_TEXTURE_SIZE"]))
    return mipmapped_texture(ctx, image[::-1])


def paper_with_stains(paper: np.ndarray, stains: np.ndarray) -> np.ndarray:
    """(2H, 2W, 4) uint8: the (H, W, 3) paper tiled 2x2 in rgb and the stains' first channel,
    resampled to that size, in alpha. sumie.frag's surface paper samples the stains at half the
    paper's frequency, so one fetch of this tile at half the paper's coordinates reads both: the
    paper's texels, texel grid and (power-of-two) mip levels are the tile's own, so its values
    are the plain paper texture's, bit for bit; the stains are bilinearly resampled: where they
    are magnified a fetch is within a level of theirs on average (their sharp foxing spots up to
    14 levels), where minified it is theirs exactly (`paper_stains_levels`)."""
    tiled = np.tile(paper, (2, 2, 1))
    return np.dstack([tiled, periodic_resize(stains[..., 0], tiled.shape[:2])])


def paper_stains_levels(joint: np.ndarray, stains: np.ndarray) -> list[np.ndarray] | None:
    """Mip levels 1.. of `paper_with_stains`'s tile: the paper's own levels tiled, and in alpha,
    from the level whose size is the stains' own, the stains' levels (a fetch there picks the
    level the stains texture's own fetch picked, as the tile has 4x its texels per unit: the
    same texels and weights). None where the sizes are not powers of two in that ratio (the
    driver then builds the levels)."""
    h, w = stains.shape[:2]
    if not (is_power_of_two(h) and is_power_of_two(w) and joint.shape[:2] == (4 * h, 4 * w)):
        return None
    levels = mip_chain(joint)
    own = [stains[..., :1], *(level for level in mip_chain(np.ascontiguousarray(stains[..., :1])))]
    for level, alpha in zip(levels[1:], own):  # level 2 of the tile has the stains' size
        level[..., 3] = alpha[..., 0]
    return levels


def periodic_resize(image: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """A tiling (H, W) uint8 image resampled bilinearly to `shape`, wrapping at its edges, texel
    centres placed as a GL texture's. By hand: OpenCV's resize clamps at the borders (a tile
    wraps), and importing it costs 50 ms of a start."""
    out = image.astype(np.float32)
    for axis, size in enumerate(shape):
        n = out.shape[axis]
        x = (np.arange(size) + 0.5) * (n / size) - 0.5
        left = np.floor(x).astype(np.int64)
        weight = (x - left).astype(np.float32).reshape((-1, 1) if axis == 0 else (1, -1))
        a, b = np.take(out, left % n, axis=axis), np.take(out, (left + 1) % n, axis=axis)
        out = a + (b - a) * weight
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


class TextureSet:
    """textures.RENDERER_TEXTURES by name, as 2D textures (`flat`) or six-faced cube maps (`cube`,
    the dissertation's skybox), on one context; `overrides` replace catalogue images."""

    def __init__(self, ctx: moderngl.Context, overrides: dict[str, np.ndarray] | None, seed: int) -> None:
        self.ctx, self.seed = ctx, seed
        self._overrides = overrides or {}
        self._images: dict[str, np.ndarray] = {}
        self._made: dict[tuple[str, str], moderngl.Texture | moderngl.TextureCube] = {}

    def image(self, name: str) -> np.ndarray:
        """The (H, W, 3) uint8 image: the override, else the seeded catalogue texture (read once)."""
        if name not in self._images:
            self._images[name] = self._overrides[name] if name in self._overrides else textures.built(name, self.seed)
        return self._images[name]

    def flat(self, name: str) -> moderngl.Texture:
        """`name` as a repeating, mipmapped 2D texture (made once; the context must be current)."""
        if (name, "flat") not in self._made:
            self._made[name, "flat"] = upload_texture(self.ctx, self.image(name))
        return self._made[name, "flat"]

    def paper_stains(self) -> moderngl.Texture:
        """The paper and its stains in one tile (`paper_with_stains`), for the surface paper:
        three fetches a fragment instead of six. Built once per paper and stains and kept in
        the cache."""
        if ("paper+stains", "flat") not in self._made:
            from toolkit.cache import array_hash, cached_array, source_hash

            paper, stains = self.image("paper"), self.image("stains")
            key = f"{array_hash(paper, stains)}-{source_hash('rendering/texture_set')}"
            joint = cached_array("paper-stains", key, lambda: paper_with_stains(paper, stains))
            joint = fit_texture(joint, int(self.ctx.info["GL_MAX_TEXTURE_SIZE"]))  # a large user paper
            flipped = np.ascontiguousarray(joint[::-1])  # first row at v = 0, as upload_texture's
            levels = paper_stains_levels(flipped, np.ascontiguousarray(stains[::-1]))
            self._made["paper+stains", "flat"] = mipmapped_texture(self.ctx, flipped, levels)
        return self._made["paper+stains", "flat"]

    def cube(self, name: str) -> moderngl.TextureCube:
        """`name`'s square tile on all six faces of a bilinear cube map (made once)."""
        if (name, "cube") not in self._made:
            image = self.image(name)
            side = min(image.shape[:2])
            face = np.ascontiguousarray(image[:side, :side])
            cube = self.ctx.texture_cube((side, side), 3, None)
            for i in range(6):  # one face written six times, not six copies joined (5 ms at start-up)
                cube.write(i, face)
            cube.filter = (moderngl.LINEAR, moderngl.LINEAR)
            self._made[name, "cube"] = cube
        return self._made[name, "cube"]

    @functools.cached_property
    def paper_stats(self) -> tuple[float, float]:
        """Mean and twice the spread of the paper's luminance (ink.frag centres its grain on them)."""
        lum = self.image("paper").astype(np.float64) @ [0.2126, 0.7152, 0.0722] / 255
        return float(lum.mean()), float(2 * lum.std())

    @functools.cached_property
    def paper_mean(self) -> tuple[float, float, float]:
        """The paper tile's mean RGB in [0, 1]: channel by channel (the same sums of integers as a
        mean over the (N, 3) pixel rows, whose short rows cost 8x: 5 ms of every ink start)."""
        paper = self.image("paper")
        return tuple(float(paper[..., k].mean(dtype=np.float64)) / 255 for k in range(3))

    def release(self) -> None:
        """Free the textures made so far."""
        for texture in self._made.values():
            texture.release()
        self._made.clear()
