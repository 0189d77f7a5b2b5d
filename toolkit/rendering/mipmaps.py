"""Mipmapped textures with their levels built on the CPU.

glGenerateMipmap filters with the driver's own, implementation-defined kernel (so a texture
could differ between llvmpipe and a GPU), and on llvmpipe its first call in a process compiles
a blit shader: 110-170 ms of a 0.8 s `sumie render`. For power-of-two images the levels are
built here instead, with the filter llvmpipe itself uses (texel pairs averaged along x, then
along y, each rounded half up: equal to its levels texel for texel, tested) and uploaded one by
one; other sizes keep the driver's mipmaps.
"""

from __future__ import annotations

import ctypes
import functools
import os

import moderngl
import numpy as np

from toolkit.rendering.gl import LIBGL

GL_TEXTURE_2D, GL_UNPACK_ALIGNMENT = 0x0DE1, 0x0CF5
GL_LAYOUTS = {1: 0x1903, 2: 0x8227, 3: 0x1907, 4: 0x1908}  # GL_RED, GL_RG, GL_RGB, GL_RGBA by components
# Normalised integer textures by texel type: moderngl's dtype, GL's type, the internal formats by components.
TEXEL_TYPES = {np.dtype(np.uint8): ("f1", 0x1401, {1: 0x8229, 2: 0x822B, 3: 0x8051, 4: 0x8058}),   # R8 .. RGBA8
               np.dtype(np.uint16): ("nu2", 0x1403, {1: 0x822A, 2: 0x822C, 3: 0x8054, 4: 0x805B})}  # R16 .. RGBA16


def halve(level: np.ndarray) -> np.ndarray:
    """The next mip level of a (H, W, C) uint8 level with even sides (or a side of 1).

    On rows of W * C bytes: every texel averaged with its right neighbour in one contiguous
    pass, the even texels' averages taken by `np.take`, then row pairs averaged; a per-texel
    step over C-long channel rows ran 4-6x slower (NumPy loops over the short axis)."""
    h, w, c = level.shape
    rows = level.reshape(h, w * c)
    if w > 1:
        pairs = _mean_up(rows[:, :-c], rows[:, c:])
        rows = np.take(pairs, (np.arange(w // 2)[:, None] * (2 * c) + np.arange(c)).ravel(), axis=1)
    if h > 1:
        rows = _mean_up(rows[0::2], rows[1::2])
    return rows.reshape(max(h // 2, 1), max(w // 2, 1), c)


def _mean_up(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(a + b + 1) >> 1 of uint8 arrays without widening them: (a | b) - ((a ^ b) >> 1)."""
    return (a | b) - ((a ^ b) >> 1)


def mip_chain(image: np.ndarray) -> list[np.ndarray]:
    """Levels 1.. of a power-of-two (H, W, C) uint8 image, down to 1x1."""
    levels, level = [], image
    while level.shape[0] > 1 or level.shape[1] > 1:
        level = halve(level)
        levels.append(np.ascontiguousarray(level))
    return levels


def is_power_of_two(n: int) -> bool:
    return n > 0 and n & (n - 1) == 0


@functools.cache
def _gl_entry_points() -> tuple | None:
    """glTexImage2D and glPixelStorei from the libGL that glcontext loads, or None without one.
    moderngl 5 writes only levels that glGenerateMipmap allocated, hence the raw calls."""
    try:
        lib = ctypes.CDLL(os.environ.get("GLCONTEXT_LINUX_LIBGL") or LIBGL)
        tex_image = lib.glTexImage2D
        pixel_store = lib.glPixelStorei
    except (OSError, AttributeError):
        return None
    tex_image.argtypes = [ctypes.c_uint, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_int,
                          ctypes.c_int, ctypes.c_uint, ctypes.c_uint, ctypes.c_void_p]
    tex_image.restype = None
    pixel_store.argtypes = [ctypes.c_uint, ctypes.c_int]
    pixel_store.restype = None
    return tex_image, pixel_store


def _upload_levels(texture: moderngl.Texture, levels: list[np.ndarray]) -> bool:
    """Define mip levels 1.. of a normalised 8- or 16-bit texture; False where raw GL is not
    reachable or refused."""
    entry = _gl_entry_points()
    if entry is None:
        return False
    tex_image, pixel_store = entry
    texture.use(texture.ctx.default_texture_unit)  # moderngl's own unit for uploads: no draw's binding moves
    pixel_store(GL_UNPACK_ALIGNMENT, 1)
    if not levels:  # a 1x1 texture: level 0 is its whole chain
        return True
    _, texel, internal = TEXEL_TYPES[levels[0].dtype]
    for i, level in enumerate(levels, start=1):
        tex_image(GL_TEXTURE_2D, i, internal[texture.components], level.shape[1], level.shape[0], 0,
                  GL_LAYOUTS[texture.components], texel, level.ctypes.data)
    return texture.ctx.error == "GL_NO_ERROR"  # a driver that refused a level builds them itself


def level_shapes(height: int, width: int) -> list[tuple[int, int]]:
    """(H, W) of levels 0.. of a power-of-two texture, down to 1x1."""
    shapes = [(height, width)]
    while shapes[-1] != (1, 1):
        shapes.append((max(shapes[-1][0] // 2, 1), max(shapes[-1][1] // 2, 1)))
    return shapes


def mipmapped_texture(ctx: moderngl.Context, image: np.ndarray,
                      levels: list[np.ndarray] | None = None) -> moderngl.Texture:
    """A repeating, trilinear texture of an (H, W, C) uint8 image, C 1-4 (its first row at v = 0);
    `levels`: its levels 1.. where they are not the image's halvings (power-of-two sides only; a
    uint16 image, normalised, only with them)."""
    image = np.ascontiguousarray(image)
    texture = ctx.texture((image.shape[1], image.shape[0]), image.shape[2], image.tobytes(),
                          dtype=TEXEL_TYPES[image.dtype][0])
    pot = is_power_of_two(image.shape[0]) and is_power_of_two(image.shape[1])
    if not (pot and _upload_levels(texture, mip_chain(image) if levels is None else levels)):
        texture.build_mipmaps()
    texture.repeat_x = texture.repeat_y = True
    texture.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    return texture
