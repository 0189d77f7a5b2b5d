"""Painting-likeness: how typical an image's ink statistics are among real sumi-e paintings.

Style features only (no content, no downloaded weights), measured at one scale (longest side
`FEATURE_SIDE`), standardised by the references' median and MAD, and scored as the mean
distance to the `K` nearest references. The score is conformal: the fraction of references
that lie farther from the rest (leave-one-out) than this image lies from them, so 1 = more
typical than every reference and the references' own scores spread evenly over [0, 1].
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from skimage import morphology

from toolkit.evaluation import metrics as ev

FEATURE_SIDE = 512
K = 3                 # nearest references averaged into a distance
SOLID = 0.3           # ink density that counts as part of a stroke (pale washes included)
INSIDE_PERCENTILE = 10  # inside_references: likeness at or above this percentile of the references' own
FEATURES = ("coverage", "ink_tone_p25", "ink_tone_p50", "ink_tone_p90", "stroke_width_median",
            "stroke_width_spread", "width_variation", "edge_softness", "lbp_nonuniform", "lbp_entropy",
            "empty_cells", "cell_coverage_std")


def at_feature_scale(image: np.ndarray) -> np.ndarray:
    """The image scaled (area filter) so its longest side is at most FEATURE_SIDE."""
    import cv2

    scale = FEATURE_SIDE / max(image.shape[:2])
    return cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA) if scale < 1 else image


def style_features(density: np.ndarray, valid: np.ndarray, grey: np.ndarray) -> dict[str, float]:
    """The FEATURES of one image from its ink density, counted mask and grey image (same scale).

    coverage: fraction inked (density > ev.INK); ink_tone_p*: density quantiles of inked pixels;
    stroke_width_*: 2 x distance to paper along the skeleton of density >= SOLID (median px,
    IQR / median); width_variation: median coefficient of variation of width within 7 px
    along strokes; edge_softness: median width (px) of ink boundaries, local contrast over
    gradient; lbp_*: uniform LBP (P=8, R=1) on inked pixels, non-uniform fraction and entropy
    (bits); empty_cells / cell_coverage_std: a 4 x 4 grid's nearly empty cells and spread."""
    inked = valid & (density > ev.INK)
    tone = np.percentile(density[inked], [25, 50, 90]) if inked.any() else np.zeros(3)
    # Width, skeleton and edge filters read at most 4 px past the solid ink: on its box they
    # give the same values at the cost of the box.
    box = ev.bounding_slices(density >= SOLID, 4)
    solid = valid[box] & (density[box] >= SOLID)
    width = 2.0 * distance_to_paper(solid)
    skeleton = morphology.skeletonize(solid)
    widths = width[skeleton]
    median = float(np.median(widths)) if widths.size else 0.0
    spread = float(np.subtract(*np.percentile(widths, [75, 25])) / median) if median > 0 else 0.0
    return {"coverage": ev.coverage(density, valid), "ink_tone_p25": float(tone[0]),
            "ink_tone_p50": float(tone[1]), "ink_tone_p90": float(tone[2]),
            "stroke_width_median": median, "stroke_width_spread": spread,
            "width_variation": _width_variation(width, skeleton),
            "edge_softness": edge_softness(density[box], valid[box]),
            **_texture(grey, inked), **_composition(density, valid)}


def distance_to_paper(solid: np.ndarray) -> np.ndarray:
    """(H, W) float64: each solid pixel's Euclidean distance to the nearest pixel that is not,
    SciPy's distance_transform_edt's values exactly. By OpenCV's exact transform (Felzenszwalb
    and Huttenlocher's; 6-8x faster), whose float32 result is within 1e-6 px of sqrt(dx^2 + dy^2)
    but moves in its last bits with OpenCV's thread count (a pool thread runs it serially):
    snapped to the integer squared distance it approximates, then its float64 root, as SciPy's.
    Exact while d^2's rounding stays below 0.5 (distances under ~2,000 px; the features' images
    are at most FEATURE_SIDE). SciPy's own where no pixel is paper (OpenCV returns 2^64 there)."""
    import cv2

    if solid.all():  # empty too
        return ndimage.distance_transform_edt(solid)
    near = cv2.distanceTransform(np.ascontiguousarray(solid).view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return np.sqrt(np.rint(np.square(near, dtype=np.float64)))


def _width_variation(width: np.ndarray, skeleton: np.ndarray, *, window: int = 7) -> float:
    s = skeleton.astype(float)
    count = ndimage.uniform_filter(s, window)
    if not skeleton.any():
        return 0.0
    mean = ndimage.uniform_filter(width * s, window)[skeleton] / count[skeleton]
    mean_sq = ndimage.uniform_filter(width ** 2 * s, window)[skeleton] / count[skeleton]
    std = np.sqrt(np.maximum(mean_sq - mean ** 2, 0.0))
    return float(np.median(std / np.maximum(mean, 1e-6)))


def edge_softness(density: np.ndarray, valid: np.ndarray) -> float:
    """Median width in px of ink boundaries: local contrast (5 x 5 range) over gradient
    magnitude, on the 1-px ring around density >= SOLID where the contrast exceeds 0.2.
    About 1 for a hard edge, larger for ink that fades into the paper."""
    import cv2

    solid = density >= SOLID
    ring = valid & (ev.grow(solid) ^ ev.shrink(solid))
    # The 5 x 5 range by OpenCV's grey dilation and erosion: SciPy's maximum/minimum_filter
    # with their 'reflect' border, the same values
    square = np.ones((5, 5), np.uint8)
    contrast = (cv2.dilate(density, square, borderType=cv2.BORDER_REFLECT)
                - cv2.erode(density, square, borderType=cv2.BORDER_REFLECT))
    sel = ring & (contrast > 0.2)
    if not sel.any():
        return 0.0
    # The gradient magnitude only on the pixels selected (the same values, a fraction of the frame's hypot)
    gradient = np.hypot(ndimage.sobel(density, 0)[sel], ndimage.sobel(density, 1)[sel]) / 8.0
    return float(np.median(np.clip(contrast[sel] / np.maximum(gradient, 1e-3), 0.0, 20.0)))


def _texture(grey: np.ndarray, inked: np.ndarray) -> dict[str, float]:
    if not inked.any():
        return {"lbp_nonuniform": 0.0, "lbp_entropy": 0.0}
    box = ev.bounding_slices(inked, 2)  # LBP (R = 1) reads 1 px around the pixels it counts
    grey, inked = grey[box], inked[box]
    codes = uniform_lbp((grey * 255).astype(np.uint8))
    hist = np.bincount(codes[inked], minlength=10)[:10] / inked.sum()
    nz = hist[hist > 0]
    return {"lbp_nonuniform": float(hist[9]), "lbp_entropy": float(-(nz * np.log2(nz)).sum())}


def uniform_lbp(image: np.ndarray) -> np.ndarray:
    """Uniform LBP codes (P = 8, R = 1; 0-8 ones in a pattern with at most two changes, else 9)
    of a uint8 image: skimage.feature.local_binary_pattern(image, 8, 1, "uniform")'s codes, equal
    (tested), as whole-array steps; skimage's per-pixel loop took 24 of the 68 ms of a frame's
    tone features. Its sampling is kept exactly: the points at 2 pi i / 8 rounded to 5 decimals,
    bilinear with zeros outside (the diagonals' weights follow each row's and column's own
    rounding), a point at or above the centre a one, changes counted without wrapping around."""
    h, w = image.shape
    centre = image.astype(np.float64)
    padded = np.zeros((h + 2, w + 2))
    padded[1:-1, 1:-1] = centre

    def moved(dy: int, dx: int) -> np.ndarray:  # out[r, c] = image[r + dy, c + dx], 0 outside
        return padded[1 + dy:1 + dy + h, 1 + dx:1 + dx + w]

    angles = 2 * np.pi * np.arange(8) / 8
    rp, cp = np.round(-np.sin(angles), 5), np.round(np.cos(angles), 5)
    bits = []
    for dy, dx in zip(rp, cp):
        if dy == round(dy) and dx == round(dx):
            sample = moved(int(dy), int(dx))
        else:
            r, c = np.arange(h) + dy, np.arange(w) + dx
            oy, ox = int(np.floor(dy)), int(np.floor(dx))
            dr, dc = (r - np.floor(r))[:, None], (c - np.floor(c))[None, :]
            top = (1 - dc) * moved(oy, ox) + dc * moved(oy, ox + 1)
            bottom = (1 - dc) * moved(oy + 1, ox) + dc * moved(oy + 1, ox + 1)
            sample = (1 - dr) * top + dr * bottom
        bits.append((sample - centre >= 0).view(np.uint8))
    changes = sum(bits[i] ^ bits[i + 1] for i in range(7))
    return np.where(changes <= 2, sum(bits), np.uint8(9)).astype(np.intp)


def _composition(density: np.ndarray, valid: np.ndarray, *, grid: int = 4) -> dict[str, float]:
    h, w = density.shape
    cells = [ev.coverage(density[i * h // grid:(i + 1) * h // grid, j * w // grid:(j + 1) * w // grid],
                         valid[i * h // grid:(i + 1) * h // grid, j * w // grid:(j + 1) * w // grid])
             for i in range(grid) for j in range(grid)]
    return {"empty_cells": float(np.mean(np.array(cells) < 0.02)), "cell_coverage_std": float(np.std(cells))}


def _matrix(profile: dict, exclude: str | None = None) -> tuple[list[str], np.ndarray]:
    names = [n for n in profile["images"] if n != exclude]
    return names, np.array([[profile["images"][n]["features"][f] for f in FEATURES] for n in names], float)


# The smallest step a feature can take: stroke widths come from a distance transform on the
# pixel grid (2, 2.83, 4 ... px) and empty cells count whole cells of the 4 x 4 grid. Most
# references share one value of each, so their MAD is 0; without this floor one step (a
# slightly rescaled copy of a painting) was 8 standard units away.
RESOLUTION = {"stroke_width_median": 1.0, "empty_cells": 1 / 16}


def _standardise(refs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    centre = np.median(refs, axis=0)
    mad = 1.4826 * np.median(np.abs(refs - centre), axis=0)
    floor = np.array([RESOLUTION.get(f, 1e-3) for f in FEATURES])
    return centre, np.maximum(mad, np.maximum(0.05 * np.abs(centre), floor))


def _distance(z: np.ndarray, others: np.ndarray, k: int = K) -> float:
    d = np.sort(np.linalg.norm(others - z, axis=1) / np.sqrt(len(FEATURES)))
    return float(d[:k].mean())


def reference_spread(profile: dict, exclude: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Each reference's leave-one-out distance to the others, and its own likeness among them."""
    _, refs = _matrix(profile, exclude)
    centre, scale = _standardise(refs)
    z = np.clip((refs - centre) / scale, -10, 10)
    loo = np.array([_distance(z[i], np.delete(z, i, axis=0)) for i in range(len(z))])
    own = np.array([float(np.mean(np.delete(loo, i) > loo[i])) for i in range(len(loo))])
    return loo, own


def painting_likeness(features: dict[str, float], profile: dict, *, exclude: str | None = None) -> dict[str, float]:
    """painting_likeness in [0, 1], its distance, and inside_references (1 when the likeness is
    at least the INSIDE_PERCENTILE-th percentile of the references' own leave-one-out scores).
    `exclude` leaves one reference out (scoring a reference against the rest)."""
    _, refs = _matrix(profile, exclude)
    centre, scale = _standardise(refs)
    z_refs = np.clip((refs - centre) / scale, -10, 10)
    z = np.clip((np.array([features[f] for f in FEATURES]) - centre) / scale, -10, 10)
    distance = _distance(z, z_refs)
    loo, own = (np.asarray(profile["spread"][k]) for k in ("loo", "own")) if exclude is None and "spread" in profile \
        else reference_spread(profile, exclude)
    likeness = float(np.mean(loo > distance))
    return {"painting_likeness": likeness, "likeness_distance": distance,
            "inside_references": float(likeness >= np.percentile(own, INSIDE_PERCENTILE))}


def likeness_to(features: dict[str, float], targets: dict[str, dict[str, float]], profile: dict) -> dict[str, float]:
    """How close an image's style is to chosen paintings (`targets`: name -> features), in the
    profile's standardised feature space: target_distance = mean distance to the K (or fewer)
    nearest targets; target_likeness = fraction of the profile's other paintings that lie
    farther from the targets than the image does (1 = closer than every other painting). When
    the targets are every painting of the profile there are no others: then the targets
    themselves, each against the rest of them (leave-one-out), are what the image is ranked
    among (it was NaN, with numpy warnings, for `sumie tune --reference` on the whole folder)."""
    _, refs = _matrix(profile)
    centre, scale = _standardise(refs)

    def z(f: dict[str, float]) -> np.ndarray:
        return np.clip((np.array([f[name] for name in FEATURES]) - centre) / scale, -10, 10)

    z_targets = np.array([z(f) for f in targets.values()])
    k = min(K, len(targets))
    distance = _distance(z(features), z_targets, k)
    others = [_distance(z(v["features"]), z_targets, k) for n, v in profile["images"].items() if n not in targets]
    if not others and len(z_targets) > 1:
        others = [_distance(z_targets[i], np.delete(z_targets, i, axis=0), min(K, len(z_targets) - 1))
                  for i in range(len(z_targets))]
    return {"target_distance": distance,
            "target_likeness": float(np.mean(np.array(others) > distance)) if others else 0.0}
