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
from toolkit.rendering.mipmaps import is_power_of_two, level_shapes, mip_chain, mipmapped_texture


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


def surface_paper_levels(paper: np.ndarray, stains: np.ndarray) -> list[np.ndarray]:
    """Levels 0.. of sumie.frag's surface tile, (2H, 2W, 2) uint16 at level 0 (top row first),
    which holds what its paper and stains textures gave, for one fetch where they took two: r the
    Rec. 709 luminance of the paper's own levels (a fetch of the RGB paper dotted with those
    weights, which filtering commutes with), tiled 2 x 2; g the stains' red over the whole tile,
    the stains' own level of each level's size where they have one (sumie.frag samples the tile at
    p / 2, the stains at half the paper's frequency: the tile's level k is the stains' level k - 2),
    else stretched from their nearest larger level (level 0 where the tile is larger) as a
    repeating bilinear texture samples it (SciPy's zoom), not box halvings of a stretched copy,
    which blur its spots. 16 bits: the luminance and the stretched stains unrounded (in 8 bits the
    rounded luminance, which the grain's normalisation amplifies, moved 2.5x as many pixels by more
    than 2 levels). Sides that are not powers of two: level 0 alone (the driver makes the rest)."""
    red = np.ascontiguousarray(stains[..., :1])
    if not all(is_power_of_two(n) for n in (*paper.shape[:2], *red.shape[:2])):
        return [_tile_level(_luminance16(paper), _stretched(red, (2 * paper.shape[0], 2 * paper.shape[1])))]
    own = [red, *mip_chain(red)]
    papers = [paper, *mip_chain(np.ascontiguousarray(paper))]
    levels: list[np.ndarray] = []
    for k, shape in enumerate(level_shapes(2 * paper.shape[0], 2 * paper.shape[1])):
        source = next((lv for lv in reversed(own) if lv.shape[0] >= shape[0] and lv.shape[1] >= shape[1]), own[0])
        stain = _stretched(source, shape)
        # The tile of the paper's level k while that is the tile's level k; past the paper's
        # shorter side, the last one halved (the few texels a tile seen from afar spreads over).
        if k < len(papers) and papers[k].shape[0] * 2 == shape[0] and papers[k].shape[1] * 2 == shape[1]:
            levels.append(_tile_level(_luminance16(papers[k]), stain))
        else:
            levels.append(np.stack([_box(levels[-1][..., 0], shape), stain], axis=-1))
    return levels


def _luminance16(level: np.ndarray) -> np.ndarray:
    """Rec. 709 luminance of an RGB uint8 level, in 16-bit units."""
    return np.rint(level.astype(np.float32) @ np.array([0.2126, 0.7152, 0.0722], np.float32) * np.float32(65535 / 255)
                   ).astype(np.uint16)


def _tile_level(luminance: np.ndarray, stain: np.ndarray) -> np.ndarray:
    """(2h, 2w, 2) uint16: the (h, w) luminance tiled 2 x 2 beside the tile's stain channel."""
    out = np.empty((*stain.shape, 2), np.uint16)
    out[..., 0] = np.tile(luminance, (2, 2))
    out[..., 1] = stain
    return out


def _box(level: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """A uint16 level's means over the blocks that make `shape` (a power-of-two halving)."""
    h, w = level.shape
    return np.rint(level.reshape(shape[0], h // shape[0], shape[1], w // shape[1]).mean(axis=(1, 3))).astype(np.uint16)


def _stretched(level: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """An (h, w, 1) uint8 level at `shape`, in 16-bit units: as a repeating bilinear texture
    samples it at the new texel centres (itself where the shapes match)."""
    if level.shape[:2] == tuple(shape):
        return level[..., 0].astype(np.uint16) * np.uint16(257)
    from scipy import ndimage  # only where the tile is built: a start reads it from the cache

    zoom = (shape[0] / level.shape[0], shape[1] / level.shape[1])
    out = ndimage.zoom(level[..., 0].astype(np.float32), zoom, output=np.float32, order=1, mode="grid-wrap",
                       grid_mode=True)
    return np.rint(out * np.float32(257)).clip(0, 65535).astype(np.uint16)


def upload_texture(ctx: moderngl.Context, image: np.ndarray) -> moderngl.Texture:
    """A uint8 image (H, W, C), top row first, as a repeating, mipmapped texture; one larger than the
    driver's limit is scaled down to it (with a warning), never left black."""
    image = fit_texture(image, int(ctx.info["GL_MAX_TEXTURE_SIZE"]))
    return mipmapped_texture(ctx, image[::-1])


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

    def surface_paper(self) -> moderngl.Texture:
        """`surface_paper_levels` of the set's paper and stains as one repeating RG texture
        (made once; the levels are cached, keyed by what made them). A paper whose 2 x 2 tile
        would pass the driver's size limit is scaled down first, with a warning, as any texture."""
        if ("surface-paper", "flat") not in self._made:
            from toolkit.cache import array_hash, cached_array, source_hash

            paper = fit_texture(self.image("paper"), int(self.ctx.info["GL_MAX_TEXTURE_SIZE"]) // 2)
            stains = self.image("stains")
            made_by = (array_hash(paper, stains) if {"paper", "stains"} & set(self._overrides)
                       else f"seed{self.seed}-{source_hash('mesh/textures')}")
            levels = cached_array("textures", f"surface-paper-{made_by}-{source_hash('rendering/texture_set')}",
                                  lambda: np.concatenate([lv.ravel() for lv in surface_paper_levels(paper, stains)]))
            self._made["surface-paper", "flat"] = self._tile_texture(levels, paper.shape[:2])
        return self._made["surface-paper", "flat"]

    def _tile_texture(self, flat: np.ndarray, paper_shape: tuple[int, int]) -> moderngl.Texture:
        """The surface tile's levels, stored end to end in `flat`, as a mipmapped texture (rows
        reversed, as upload_texture's: the first row at v = 0)."""
        h, w = 2 * paper_shape[0], 2 * paper_shape[1]
        shapes = level_shapes(h, w) if len(flat) > h * w * 2 else [(h, w)]  # level 0 alone: sides not powers of two
        ends = np.cumsum([a * b * 2 for a, b in shapes])
        levels = [np.ascontiguousarray(part.reshape(*shape, 2)[::-1]) for part, shape in zip(np.split(flat, ends[:-1]), shapes)]
        return mipmapped_texture(self.ctx, levels[0], levels[1:] if len(levels) > 1 else None)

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
