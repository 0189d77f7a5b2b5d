"""Procedural, seeded textures: torinoko paper, dry-brush strokes, Kang's tone ramp, orange peel.

All are uint8 RGB arrays; `load_texture` lets a user PNG replace any of them. Builders import
cv2 (and skimage) themselves: a start-up only reads the cached textures, and cv2 takes 50 ms.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.errors import ToolkitError
from toolkit.images import read_rgb


def check_seed(seed: Any) -> int:
    """`seed` as the generators take it (NumPy's seeds: an unsigned 32-bit int), else one error."""
    if not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed < 2 ** 32:
        raise ToolkitError("seed", f"expected an int in 0..2^32-1, got {seed!r}")
    return seed


def _periodic_noise(rng: np.random.Generator, size: int, sigma: float) -> np.ndarray:
    """Tileable smooth noise in [0, 1]: white noise low-passed in the Fourier domain (wraps exactly)."""
    white = rng.standard_normal((size, size))
    fy = np.fft.fftfreq(size)[:, None]
    fx = np.fft.fftfreq(size)[None, :]
    spectrum = np.fft.fft2(white) * np.exp(-2 * (np.pi * sigma) ** 2 * (fx ** 2 + fy ** 2))
    field = np.real(np.fft.ifft2(spectrum))
    return (field - field.min()) / max(np.ptp(field), 1e-12)


def paper(seed: int = 0, size: int = 512) -> np.ndarray:
    """Tileable torinoko (eggshell) paper: warm off-white, cloudy formation and gampi fibres."""
    import cv2
    rng = np.random.default_rng(seed)
    cloud = 0.6 * _periodic_noise(rng, size, 24) + 0.4 * _periodic_noise(rng, size, 4)
    fibres = np.zeros((size * 3, size * 3), np.float32)
    for _ in range(260):
        x, y = rng.uniform(size, 2 * size, 2)
        angle, length = rng.uniform(0, np.pi), rng.uniform(10, 60)
        bend = rng.uniform(-0.3, 0.3)
        t = np.linspace(-0.5, 0.5, 24)
        px = x + length * t * np.cos(angle + bend * t)
        py = y + length * t * np.sin(angle + bend * t)
        pts = np.stack([px, py], 1).astype(np.int32)
        cv2.polylines(fibres, [pts], False, float(rng.uniform(0.3, 1.0)), 1, cv2.LINE_AA)
    tiles = fibres.reshape(3, size, 3, size).sum(axis=(0, 2))  # fold the 3x3 canvas: fibres wrap
    from skimage.filters import gaussian

    fibre = gaussian(tiles, sigma=0.7, mode="wrap")
    grain = _periodic_noise(rng, size, 0.8)
    lum = 0.90 + 0.05 * cloud + 0.03 * np.clip(fibre, 0, 1) - 0.03 * grain
    tint = np.array([1.0, 0.975, 0.93])
    return np.clip(lum[..., None] * tint * 255, 0, 255).astype(np.uint8)


def stains(seed: int = 0, size: int = 256) -> np.ndarray:
    """Tileable age stains of old paper (grey: 255 = clean, darker = stained): broad tide-marked
    blotches, small foxing spots and uneven formation, what scanned paintings show on their paper."""
    rng = np.random.default_rng(seed + 7)
    broad = _periodic_noise(rng, size, 4) * 0.7 + _periodic_noise(rng, size, 1.5) * 0.3
    blotch = np.clip((broad - 0.62) / 0.2, 0, 1) ** 1.5
    foxing = np.clip((_periodic_noise(rng, size, 1.6) - 0.68) / 0.12, 0, 1) ** 0.7
    mottle = np.clip((_periodic_noise(rng, size, 0.5) - 0.5) / 0.3, 0, 1)  # uneven fibre formation
    stain = np.clip(0.4 * blotch + 0.55 * foxing + 0.35 * mottle, 0, 1)
    return np.repeat((255 * (1 - stain))[..., None], 3, axis=2).astype(np.uint8)


def brush(seed: int = 0, size: int = 256, *, streaks: int = 60, dryness: float = 0.5) -> np.ndarray:
    """A dry-brush stroke in the spirit of the dissertation's figure 2.7: dark streaks with gaps.

    Streaks run along u; `dryness` in [0, 1] sets how many bristle gaps break the ink.
    """
    import cv2
    rng = np.random.default_rng(seed)
    v = np.linspace(0, 1, size)[:, None]
    u = np.linspace(0, 1, size)[None, :]
    ink = np.zeros((size, size))
    for _ in range(streaks):
        centre, width = rng.uniform(0, 1), rng.uniform(0.004, 0.02)
        wander = 0.02 * np.sin(2 * np.pi * (u * rng.uniform(0.5, 2) + rng.uniform(0, 1)))
        start, stop = sorted(rng.uniform(0, 1, 2) * [0.4, 1] + [0, 0.1])
        along = np.clip((u - start) / 0.05, 0, 1) * np.clip((stop + 0.5 - u) / 0.1, 0, 1)
        ink = np.maximum(ink, np.exp(-((v - centre - wander) / width) ** 2) * along * rng.uniform(0.6, 1))
    gaps = cv2.resize(rng.uniform(0, 1, (size, 8)), (size, size), interpolation=cv2.INTER_CUBIC)
    ink *= np.clip((gaps - dryness * 0.6) * 3, 0, 1) ** 0.5
    lum = 1.0 - 0.92 * np.clip(ink * 1.4, 0, 1)
    return np.repeat((lum[..., None] * 255).astype(np.uint8), 3, axis=2)


BRUSH_PRESETS: tuple[dict, ...] = (
    {"seed": 11, "streaks": 90, "dryness": 0.2},   # wet, dense stroke
    {"seed": 12, "streaks": 50, "dryness": 0.55},  # medium dry brush
    {"seed": 13, "streaks": 30, "dryness": 0.85},  # very dry, kasure
)


def tone(size: int = 256, *, blur_sigma: float = 10.0) -> np.ndarray:
    """Kang et al.'s tone texture: black, dark grey, light grey, white bands along u, blurred.

    Band values follow table 3.1's main colours (0, 82, 188, 255); the Gaussian blur eases
    transitions (section 2.4.1). Blurred with BORDER_REPLICATE so u=0 stays black and u=1 white.
    """
    import cv2
    bands = np.repeat(np.array([0, 82, 188, 255], np.float32), size // 4)
    row = cv2.GaussianBlur(bands[None, :], (0, 0), blur_sigma, borderType=cv2.BORDER_REPLICATE)[0]
    img = np.repeat(row[None, :], 16, axis=0)
    return np.repeat(np.clip(img, 0, 255).astype(np.uint8)[..., None], 3, axis=2)


def orange_peel(seed: int = 0, size: int = 512) -> np.ndarray:
    """Orange peel (figure 4.8): orange base with dimpled oil glands, tileable."""
    import cv2
    rng = np.random.default_rng(seed)
    pores = np.zeros((size, size), np.float32)
    for x, y in rng.uniform(0, size, (2600, 2)):
        cv2.circle(pores, (int(x), int(y)), int(rng.integers(1, 4)), 1.0, -1, cv2.LINE_AA)
    from skimage.filters import gaussian

    pores = gaussian(pores, sigma=1.5, mode="wrap")
    shade = 0.8 + 0.2 * _periodic_noise(rng, size, 20) - 0.35 * np.clip(pores, 0, 1)
    base = np.array([0.98, 0.55, 0.12])
    return np.clip(shade[..., None] * base * 255, 0, 255).astype(np.uint8)


def bamboo_culm(seed: int = 0, size: int = 256) -> np.ndarray:
    """Bamboo culm texture: green with lengthwise fibre streaks and darker blotches."""
    import cv2
    rng = np.random.default_rng(seed)
    streak = cv2.resize(rng.uniform(0, 1, (1, size // 4)), (size, size), interpolation=cv2.INTER_CUBIC)
    blotch = _periodic_noise(rng, size, 12)
    shade = 0.75 + 0.15 * streak + 0.2 * blotch
    base = np.array([0.42, 0.62, 0.28])
    return np.clip(shade[..., None] * base * 255, 0, 255).astype(np.uint8)


# The renderer's own textures (the others are mesh textures of catalogue meshes).
RENDERER_TEXTURES = ("paper", "stains", "tone", *(f"brush-{i}" for i in range(len(BRUSH_PRESETS))))


def catalogue(seed: int = 0) -> dict[str, Callable[[], np.ndarray]]:
    """Every procedural texture by name, each deterministic; `seed` varies the paper and the
    brushes (seed 0 is the default set), the tone ramp has no randomness."""
    entries: dict[str, Callable[[], np.ndarray]] = {
        "paper": lambda: paper(seed), "stains": lambda: stains(seed), "tone": tone, "orange-peel": orange_peel, "bamboo-culm": bamboo_culm}
    for i, preset in enumerate(BRUSH_PRESETS):
        entries[f"brush-{i}"] = lambda p=preset: brush(**{**p, "seed": p["seed"] + 1000 * seed})
    return entries


def load_texture(path: str | Path) -> np.ndarray:
    """A user-supplied PNG/JPEG as uint8 RGB; one clear error if it is missing or unreadable."""
    return read_rgb(path, what="texture")


def built(name: str, seed: int = 0) -> np.ndarray:
    """A catalogue texture, built once per name, seed and code version and kept as .npy in the
    cache (building the renderer's set took about a quarter of a second at every start)."""
    from toolkit.cache import cached_array, source_hash

    return cached_array("textures", f"{name}-{seed}-{source_hash('mesh/textures')}", lambda: catalogue(seed)[name]())
