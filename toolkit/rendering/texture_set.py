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
from toolkit.rendering.mipmaps import mipmapped_texture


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
    """An RGB uint8 image (top row first) as a repeating, mipmapped texture; one larger than the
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
