"""Evaluation metrics: numbers instead of eyes. No GL, no mesh library: images and buffers only.

Conventions (scikit-image's): image first, tunables keyword-only, float images in [0, 1],
(H, W) grey or (H, W, 3) RGB. Every metric's formula is in its docstring and the README.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar

import numpy as np
from scipy import ndimage
from skimage import color, metrics, morphology

TONE_BINS = 32  # ink-density histogram: 32 equal bins on [0, 1]


def as_float(image: np.ndarray) -> np.ndarray:
    """uint8 or float image -> float64 in [0, 1]."""
    image = np.asarray(image)
    return image.astype(np.float64) / 255.0 if image.dtype == np.uint8 else image.astype(np.float64)


def seal_mask(image: np.ndarray, *, min_saturation: float = 0.35) -> np.ndarray:
    """Red seals and red inscriptions: saturated pixels with a red hue (HSV h < 0.05 or > 0.92).

    Yellowed silk is orange and unsaturated (s < 0.35), so it is not masked. The mask is
    dilated by 2 px (4-connected) to cover anti-aliased seal borders. HSV from OpenCV in
    float32 (scikit-image's float64 rgb2hsv cost 140 ms a 1024x768 image for the same mask),
    and only for pixels that can be red (`_maybe_red`): an ink render has none.
    """
    import cv2

    image = np.asarray(image)
    if image.ndim == 2:
        return np.zeros(image.shape, bool)
    candidates = _maybe_red(image, min_saturation)
    red = np.zeros(image.shape[:2], bool)
    if not candidates.any():
        return red
    pixels = image[candidates][:, None]  # HSV is per pixel: the same values as on the whole image
    rgb = pixels.astype(np.float32) / 255.0 if image.dtype == np.uint8 else pixels.astype(np.float32)
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)[:, 0]  # h in degrees [0, 360), s and v in [0, 1]
    red[candidates] = ((hsv[:, 0] < 0.05 * 360) | (hsv[:, 0] > 0.92 * 360)) & (hsv[:, 1] > min_saturation) & (hsv[:, 2] > 0.2)
    return grow(red, 2)


def _maybe_red(image: np.ndarray, min_saturation: float) -> np.ndarray:
    """(H, W) bool, a superset of seal_mask's red pixels before dilation: a hue within 60 degrees
    of red makes red the largest channel, and saturation s and value v > 0.2 bound it from below
    (margins of 1% absorb rounding); pixels failing this cannot pass the HSV test."""
    r, g, b = (image[..., k].astype(np.float32) for k in range(3))
    scale = 255.0 if image.dtype == np.uint8 else 1.0
    return (r >= g) & (r >= b) & (r > 0.19 * scale) & (r - np.minimum(g, b) > (min_saturation - 0.01) * r)


def lightness(image: np.ndarray) -> np.ndarray:
    """CIE L* / 100 (D65) of an RGB or grey image, float32. L* depends on luminance Y alone, so
    this is Y from the sRGB-linearised channels (a 256-entry table for uint8) and the L* curve:
    scikit-image's rgb2lab gives the same values through the whole Lab transform in float64."""
    import cv2

    image = np.asarray(image)
    if image.ndim == 2:
        image = image[..., None]
    if image.dtype == np.uint8:
        linear = cv2.LUT(image, _SRGB_LINEAR).reshape(image.shape)  # the table per channel: 4x NumPy's indexing
    else:
        c = image.astype(np.float32)
        linear = np.where(c > 0.04045, ((c + 0.055) / 1.055) ** 2.4, c / 12.92).astype(np.float32)
    y = np.ascontiguousarray(linear[..., 0] if linear.shape[-1] == 1 else linear @ _Y_FROM_RGB)
    # OpenCV's float32 pow: within 1 ulp of np.cbrt and 8x faster (lightness of 1024x768: 17.5 -> 8.4 ms)
    out = np.where(y > 0.008856, cv2.pow(y, 1.0 / 3.0), 7.787 * y + 16.0 / 116.0)  # float32, as each branch
    out *= 1.16
    out -= 0.16
    return out


_codes = np.arange(256) / 255.0
_SRGB_LINEAR = np.where(_codes > 0.04045, ((_codes + 0.055) / 1.055) ** 2.4, _codes / 12.92).astype(np.float32)
_Y_FROM_RGB = np.array([0.212671, 0.715160, 0.072169], np.float32)  # scikit-image's xyz_from_rgb, row Y


def bounding_slices(mask: np.ndarray, margin: int) -> tuple[slice, slice]:
    """Row and column slices of `mask`'s bounding box grown by `margin` pixels (clipped to the
    image): metrics whose every input lies in it give the same values on the crop, at the cost
    of the crop (the object covers a third of a default frame). The whole image where `mask` is
    empty: no box then holds what a metric reads, and filters fail on an empty crop."""
    rows, cols = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
    if not len(rows):
        return slice(None), slice(None)
    return (slice(max(rows[0] - margin, 0), rows[-1] + margin + 1),
            slice(max(cols[0] - margin, 0), cols[-1] + margin + 1))


INK = 0.1  # ink density above which a pixel counts as inked (coverage, inked-pixel tone)
PAPER_DEFAULT = 0.95  # paper lightness assumed when an image shows no paper at all


def paper_tone(lightness: np.ndarray, valid: np.ndarray, *, band: float = 0.1) -> float:
    """Paper lightness: the mode of the light pixels (L >= 0.35, dark silk included) in the frame's outer `band`.

    The mode, not a high percentile, so a brighter-than-paper object interior does not move
    it; the border band first, since paintings and renders leave paper at the edges; all light
    pixels next; `PAPER_DEFAULT` when fewer than 1% are light (an all-black image is all ink)."""
    h, w = lightness.shape
    bh, bw = max(int(h * band), 1), max(int(w * band), 1)
    edge = np.ones((h, w), bool)
    edge[bh:h - bh, bw:w - bw] = False
    light = valid & (lightness >= 0.35)
    for region in (light & edge, light):
        if region.sum() >= 0.01 * max(int(valid.sum()), 1):
            values = lightness[region]
            counts, edges = np.histogram(values, bins=65, range=(0.35, 1.0))
            counts = ndimage.uniform_filter1d(counts.astype(float), 3, mode="nearest")
            k = int(np.argmax(counts))
            near = values[(values >= edges[max(k - 1, 0)]) & (values <= edges[min(k + 2, len(edges) - 1)])]
            return float(np.median(near))  # the mode, refined below the bin width
    return PAPER_DEFAULT


def ink_density(image: np.ndarray, *, paper: float | None = None, border: float = 0.0,
                mask_seals: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Ink density in [0, 1] (paper = 0) and the mask of pixels that count.

    Parameters
    ----------
    image : ndarray of shape (H, W) or (H, W, 3), uint8 or float in [0, 1]
    paper : float, optional
        Paper lightness in [0, 1]; `paper_tone` of the image when not given.
    border : float
        Fraction trimmed from each side (mounting, scroll edges), 0 .. 0.45.
    mask_seals : bool
        Leave red seals and inscriptions out of the mask (`seal_mask`).

    Returns
    -------
    density : ndarray of shape (H, W), float32 in [0, 1]
        ``clip((P - L) / P, 0, 1)``, L the CIE L* lightness / 100 and P the paper tone.
    mask : ndarray of shape (H, W), bool
        The pixels that count.
    """
    light = lightness(image)
    valid = ~seal_mask(image) if mask_seals else np.ones(light.shape, bool)
    if border > 0:
        h, w = light.shape
        bh, bw = int(h * border), int(w * border)
        trim = np.zeros_like(valid)
        trim[bh:h - bh, bw:w - bw] = True
        valid &= trim
    p = paper_tone(light, valid) if paper is None else paper
    density = np.clip((p - light) / max(p, 1e-6), 0.0, 1.0)
    return density, valid


def coverage(density: np.ndarray, mask: np.ndarray) -> float:
    """Fraction of counted pixels carrying ink (density > INK)."""
    return float((density[mask] > INK).mean()) if mask.any() else 0.0


def tone_histogram(density: np.ndarray, *, mask: np.ndarray | None = None, bins: int = TONE_BINS) -> np.ndarray:
    """Normalised histogram of ink density over `bins` equal bins on [0, 1].

    Parameters
    ----------
    density : ndarray of shape (H, W), float in [0, 1]
    mask : ndarray of shape (H, W), bool, optional
        Pixels to count (e.g. the inked ones, density > INK); all when not given.
    bins : int

    Returns
    -------
    ndarray of shape (bins,), float64, summing to 1 (all zeros when nothing is counted)
    """
    values = density[mask] if mask is not None else density.ravel()
    hist, _ = np.histogram(values, bins=bins, range=(0.0, 1.0))
    return hist / max(hist.sum(), 1)


def tone_emd(h1: np.ndarray, h2: np.ndarray) -> float:
    """Earth mover's distance (Wasserstein-1) between two histograms on [0, 1].

    Parameters
    ----------
    h1, h2 : ndarray of shape (B,), float, each summing to 1

    Returns
    -------
    float in [0, 1]
        ``(1/B) * sum |CDF1 - CDF2|`` for equal bins of width 1/B; 0 for identical histograms.

    References
    ----------
    .. [1] Rubner, Tomasi, Guibas (2000), The Earth Mover's Distance as a Metric for Image
       Retrieval, IJCV 40(2).
    """
    return float(np.abs(np.cumsum(h1) - np.cumsum(h2)).sum() / len(h1))


def tone_chi2(h1: np.ndarray, h2: np.ndarray) -> float:
    """Symmetric chi-square distance: 0.5 * sum (h1 - h2)^2 / (h1 + h2), in [0, 1]."""
    s = h1 + h2
    return float(0.5 * np.sum(np.where(s > 0, (h1 - h2) ** 2 / np.where(s > 0, s, 1), 0)))


def tone_intersection(h1: np.ndarray, h2: np.ndarray) -> float:
    """Histogram intersection sum min(h1, h2): 1 for identical histograms (Swain, Ballard 1991)."""
    return float(np.minimum(h1, h2).sum())


_THINNED: ContextVar[dict | None] = ContextVar("thinned", default=None)  # `shared_thinning`'s results


@contextmanager
def shared_thinning() -> Iterator[None]:
    """Within the block, `thin` thins each distinct input once: strokes and drawn_lines thin the
    same ink of a render whenever every inked pixel lies near the object (12 ms a 1024x768
    frame). Keyed by the pixels' hash; nothing is kept after the block (measure_render's)."""
    token = _THINNED.set({})
    try:
        yield
    finally:
        _THINNED.reset(token)


def thin(ink: np.ndarray) -> np.ndarray:
    """scikit-image's skeletonize of a boolean image (read-only inside `shared_thinning`)."""
    memo = _THINNED.get()
    if memo is None:
        return morphology.skeletonize(ink)
    key = (ink.shape, hashlib.blake2b(np.packbits(ink)).digest())
    if key not in memo:
        memo[key] = morphology.skeletonize(ink)
        memo[key].setflags(write=False)
    return memo[key]


def grow(mask: np.ndarray, iterations: int = 1) -> np.ndarray:
    """Binary dilation by the 4-connected cross, `iterations` times, nothing set beyond the
    border: SciPy's binary_dilation with its defaults (the same pixels), by OpenCV."""
    return _cross_morphology("dilate", mask, iterations)


def shrink(mask: np.ndarray, iterations: int = 1) -> np.ndarray:
    """Binary erosion by the 4-connected cross, off pixels beyond the border: SciPy's
    binary_erosion with its defaults (the same pixels), by OpenCV."""
    return _cross_morphology("erode", mask, iterations)


def _cross_morphology(operation: str, mask: np.ndarray, iterations: int) -> np.ndarray:
    import cv2

    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    return getattr(cv2, operation)(mask.astype(np.uint8), cross, iterations=iterations,
                                   borderType=cv2.BORDER_CONSTANT, borderValue=0).astype(bool)


def components(mask: np.ndarray) -> tuple[np.ndarray, int]:
    """8-connected components of a boolean image: labels (H, W) int32, 0 off the mask and 1..n
    on it, and n. OpenCV's: the partition of scikit-image's label (connectivity 2) in a third of
    its time, numbered in another order, on which no metric here depends (tested)."""
    import cv2

    if mask.size == 0:  # OpenCV refuses an empty image
        return np.zeros(mask.shape, np.int32), 0
    n, labels = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8, ltype=cv2.CV_32S)
    return labels, n - 1


def _neighbours(skeleton: np.ndarray) -> np.ndarray:
    """Set 8-neighbours of each set pixel of a boolean image (0 off it), as uint8."""
    import cv2

    kernel = np.ones((3, 3), np.float32)
    kernel[1, 1] = 0
    pixels = skeleton.astype(np.uint8)
    counts = cv2.filter2D(pixels, -1, kernel, borderType=cv2.BORDER_CONSTANT)  # at most 8: exact in uint8
    return counts * pixels


def strokes(density: np.ndarray, *, threshold: float = 0.5, mask: np.ndarray | None = None) -> dict[str, float]:
    """Stroke statistics of the thinned ink (skimage skeletonize, 8-connected components).

    count: strokes (skeleton components of >= 3 px); length_median/mean: skeleton pixels per
    stroke divided by the image diagonal; endpoints_per_100px and junctions_per_100px:
    skeleton pixels with 1 and >= 3 neighbours per 100 skeleton pixels (fragmentation).
    """
    ink = density >= threshold
    if mask is not None:
        ink &= mask
    box = bounding_slices(ink, 1)  # thinning, labels and neighbour counts see nothing beyond
    skeleton = thin(ink[box])
    labels, _ = components(skeleton)
    counts = np.bincount(labels.ravel())
    kept = counts >= 3
    kept[0] = False  # the background
    sizes, keep = counts[kept], kept[labels]
    nb = _neighbours(keep)
    total = max(int(keep.sum()), 1)
    diag = float(np.hypot(*density.shape))
    return {
        "stroke_count": float(len(sizes)),
        "stroke_length_median": float(np.median(sizes) / diag) if len(sizes) else 0.0,
        "stroke_length_mean": float(sizes.mean() / diag) if len(sizes) else 0.0,
        "endpoints_per_100px": 100.0 * float(((nb == 1) & keep).sum()) / total,
        "junctions_per_100px": 100.0 * float(((nb >= 3) & keep).sum()) / total,
        "skeleton_px": float(keep.sum()),
    }


def contour_continuity(lines: np.ndarray, contour: np.ndarray, *, tolerance: float = 2.0) -> dict[str, float]:
    """How well one stroke follows the true contour.

    Parameters
    ----------
    lines, contour : ndarray of shape (H, W), bool
        Drawn line pixels (thin) and true contour pixels.
    tolerance : float
        A contour pixel is covered when a line pixel lies within this many pixels.

    Returns
    -------
    dict
        ``contour_covered_by_one``: fraction in [0, 1] of contour pixels covered by the single
        line component covering most of them; ``contour_covered_each``: the same for each
        contour (8-connected piece of the truth of at least MIN_CONTOUR_PX), by the line
        covering most of that contour, averaged weighted by length; ``contour_breaks_per_100px``:
        connected runs of uncovered contour pixels per 100 contour pixels.
    """
    n = max(int(contour.sum()), 1)
    box = bounding_slices(lines | contour, 0)  # every line component and contour pixel lies in it
    lines, contour = lines[box], contour[box]
    labels, n_lines = components(lines)
    if n_lines == 0:
        return {"contour_covered_by_one": 0.0, "contour_covered_each": 0.0,
                "contour_breaks_per_100px": 100.0 * components(contour)[1] / n}
    covered = contour & within(lines, tolerance)
    nearest = _nearest_labels(labels, np.nonzero(covered), tolerance)
    counts = np.bincount(nearest, minlength=n_lines + 1)
    gaps = components(contour & ~covered)[1]
    return {"contour_covered_by_one": float(counts.max() / n),
            "contour_covered_each": _covered_each(contour, covered, nearest, n_lines),
            "contour_breaks_per_100px": 100.0 * gaps / n}


def _nearest_labels(labels: np.ndarray, at: tuple[np.ndarray, np.ndarray], radius: float) -> np.ndarray:
    """The label of the nearest labelled pixel to each pixel (rows, cols) of `at`, every one of
    which has one within `radius`; of equidistant ones, the one in the lowest column, then row
    (the one SciPy's feature transform returns: equal on 1.5M pixels of random and drawn line
    images, tested). Offsets tried nearest first: on the covered pixels alone, not a transform
    of the whole box (20 -> 2 ms a 1024x768 frame)."""
    rows, cols = at
    r = int(np.floor(radius))
    offsets = sorted(((dy, dx) for dy in range(-r, r + 1) for dx in range(-r, r + 1) if dy * dy + dx * dx <= radius * radius),
                     key=lambda o: (o[0] ** 2 + o[1] ** 2, o[1], o[0]))
    padded = np.pad(labels, r)  # nothing labelled beyond the box
    out = np.zeros(len(rows), labels.dtype)
    for dy, dx in offsets:
        found = padded[rows + r + dy, cols + r + dx]
        take = (out == 0) & (found > 0)
        out[take] = found[take]
    return out


MIN_CONTOUR_PX = 10  # truth pieces shorter than this are specks, not contours a stroke should follow


def _covered_each(contour: np.ndarray, covered: np.ndarray, nearest: np.ndarray, n_lines: int) -> float:
    """Length-weighted mean over the contours of the share the best single line covers
    (`nearest`: the covering line of each covered pixel, in C order)."""
    pieces, _ = components(contour)
    length = np.bincount(pieces.ravel())
    by_line = np.bincount(pieces[covered].astype(np.int64) * (n_lines + 1) + nearest,
                          minlength=len(length) * (n_lines + 1)).reshape(len(length), n_lines + 1)
    kept = np.flatnonzero(length >= MIN_CONTOUR_PX)
    kept = kept[kept > 0]
    return float(by_line[kept].max(axis=1).sum() / length[kept].sum()) if len(kept) else 0.0


def edge_accuracy(lines: np.ndarray, truth: np.ndarray, *, tolerance: float = 2.0) -> dict[str, float]:
    """Precision, recall and F1 of drawn line pixels against true line pixels.

    Parameters
    ----------
    lines, truth : ndarray of shape (H, W), bool
    tolerance : float
        A drawn pixel is correct when a true pixel lies within this many pixels, and a true
        pixel is found when a drawn one does (no one-to-one matching, so dense strokes are
        not penalised twice).

    Returns
    -------
    dict
        ``precision``, ``recall``, ``f1`` in [0, 1]; all 1 when both are empty, 0 when one is.

    References
    ----------
    .. [1] Martin, Fowlkes, Malik (2004), Learning to detect natural image boundaries using
       local brightness, color, and texture cues, PAMI 26(5) (the BSDS benchmark, here with a
       distance transform instead of bipartite matching).
    """
    if not lines.any() or not truth.any():
        both_empty = not lines.any() and not truth.any()
        return {"precision": float(both_empty), "recall": float(both_empty), "f1": float(both_empty)}
    box = bounding_slices(lines | truth, 0)  # every pixel and its nearest partner lie in it
    lines, truth = lines[box], truth[box]
    precision = float(within(truth, tolerance)[lines].mean())
    recall = float(within(lines, tolerance)[truth].mean())
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    return {"precision": precision, "recall": recall, "f1": f1}


def within(pixels: np.ndarray, radius: float) -> np.ndarray:
    """Pixels at Euclidean distance <= `radius` from a set pixel: a dilation by the disc of
    integer offsets (dy, dx) with dy^2 + dx^2 <= radius^2, the same set as thresholding a
    distance transform at a small fraction of its cost."""
    import cv2

    r = int(np.floor(radius))
    dy, dx = np.mgrid[-r:r + 1, -r:r + 1]
    disc = (dy * dy + dx * dx <= radius * radius).astype(np.uint8)
    padded = cv2.copyMakeBorder(pixels.astype(np.uint8), r, r, r, r, cv2.BORDER_CONSTANT, value=0)
    return cv2.dilate(padded, disc)[r:r + pixels.shape[0], r:r + pixels.shape[1]].astype(bool)


def drawn_lines(density: np.ndarray, *, threshold: float = 0.5, mask: np.ndarray | None = None) -> np.ndarray:
    """Thin drawn line pixels: the skeleton of ink at or above `threshold`."""
    ink = density >= threshold
    if mask is not None:
        near = np.zeros_like(ink)
        box = bounding_slices(mask, 4)  # dilating by 3 reaches no further
        near[box] = grow(mask[box], 3)
        ink &= near
    out = np.zeros_like(ink)
    box = bounding_slices(ink, 1)
    out[box] = thin(ink[box])
    return out


def shading_fidelity(image: np.ndarray, reference: np.ndarray, *, mask: np.ndarray) -> dict[str, float]:
    """SSIM (Wang et al. 2004, 7x7 window) and PSNR of the object interior against a reference.

    Both images grey in [0, 1]; the SSIM map and squared error are averaged over `mask`
    eroded by 3 px (so outlines do not count). PSNR = 10 log10(1 / MSE), capped at 100 dB.
    """
    inner = np.zeros_like(mask)
    box = bounding_slices(mask, 1)  # eroding sees nothing past the mask's box
    inner[box] = shrink(mask[box], 3)
    box = bounding_slices(inner, 4)  # SSIM's 7x7 window reaches 3 px past the counted pixels
    if np.array_equal(image[box], reference[box]):  # what the formulas give for equal windows, exactly
        return {"ssim": 1.0, "psnr_db": 100.0}  # (tested), without filtering the frame five times
    a, b, inner = grey(image[box]), grey(reference[box]), inner[box]
    _, ssim_map = metrics.structural_similarity(a.astype(np.float32), b.astype(np.float32), data_range=1.0,
                                                full=True)  # float32: half the filtering, SSIM equal within 1e-5
    mse = float(((a - b) ** 2)[inner].mean()) if inner.any() else 0.0
    return {"ssim": float(ssim_map[inner].mean()) if inner.any() else 1.0,
            "psnr_db": 100.0 if mse == 0 else float(min(100.0, 10 * np.log10(1.0 / mse)))}


def faceting_index(image: np.ndarray, face_id: np.ndarray, *, region: np.ndarray | None = None) -> float:
    """Shading-gradient energy on projected mesh edges over that inside faces.

    Sobel gradient magnitude of the grey image, averaged over pixels whose 4-neighbour has a
    different face id (both on the object), divided by its mean over the other object pixels.
    About 1 for shading that ignores the tessellation; well above 1 when facets show.
    `region` restricts it (e.g. to surfaces facing the camera, n.v > 0.7, so outline strokes
    where projected triangles crowd at the silhouette do not count).
    """
    on = (face_id >= 0) if region is None else (face_id >= 0) & region
    box = bounding_slices(on, 2)  # the Sobel gradient of a counted pixel reads 1 px around it
    import cv2

    g, face_id, on = grey(image[box]).astype(np.float32), face_id[box], on[box]
    # OpenCV's Sobel: SciPy's kernels and border ('reflect'); in float32, where float64 buys
    # nothing: the index within 1e-6 of float64's on noise (tested), 5e-8 on renders
    gx, gy = (cv2.Sobel(g, cv2.CV_32F, dx, 1 - dx, ksize=3, borderType=cv2.BORDER_REFLECT) for dx in (0, 1))
    edge = np.zeros(on.shape, bool)
    # A pixel whose upper or left neighbour (in the frame) lies on another face.
    edge[1:] |= on[1:] & (face_id[:-1] >= 0) & (face_id[:-1] != face_id[1:])
    edge[:, 1:] |= on[:, 1:] & (face_id[:, :-1] >= 0) & (face_id[:, :-1] != face_id[:, 1:])
    inner = on & ~edge
    if not edge.any() or not inner.any():
        return 1.0
    # The magnitude only where it is averaged (the same values: hypot of the whole box was 40% of the call)
    return float(np.hypot(gx[edge], gy[edge]).mean(dtype=np.float64)
                 / max(np.hypot(gx[inner], gy[inner]).mean(dtype=np.float64), 1e-9))


def back_face_leak(image: np.ndarray, front_only: np.ndarray, *, mask: np.ndarray, tolerance: float = 8 / 255) -> float:
    """Fraction of object pixels whose colour differs (any channel > tolerance) from a render
    that shades only the front-most surface: colour that came from a surface behind it."""
    if not mask.any() or front_only is image:  # a frame differs from itself nowhere
        return 0.0
    box = bounding_slices(mask, 0)
    image, front_only, mask = image[box], front_only[box], mask[box]
    if image.dtype == np.uint8 and front_only.dtype == np.uint8:  # in levels: no float copies of the frames
        diff = np.abs(image.astype(np.int16) - front_only.astype(np.int16)) > round(tolerance * 255, 6)
    else:
        diff = np.abs(as_float(image) - as_float(front_only)) > tolerance
    diff = diff.any(-1) if diff.ndim == 3 else diff
    return float(diff[mask].mean())


def flicker(frames: list[np.ndarray]) -> float:
    """Mean absolute grey difference between consecutive frames."""
    greys = [grey(f) for f in frames]
    return float(np.mean([np.abs(a - b).mean() for a, b in zip(greys, greys[1:])])) if len(greys) > 1 else 0.0


def flicker_ratio(stylised: list[np.ndarray], plain: list[np.ndarray]) -> float:
    """Flicker of the stylised sequence over that of the plain shaded one (1 = no extra flicker)."""
    return flicker(stylised) / max(flicker(plain), 1e-9)


def temporal_ratio(warping_stylised: float, warping_plain: float) -> float:
    """Swimming: warping error of the stylised sequence over that of plain shading of the same
    motion (1 = texture and lines move with the surface as shading does; > 1 = they swim)."""
    return warping_stylised / max(warping_plain, 1e-9)


def warping_error(frames: list[np.ndarray], flows: list[np.ndarray], valid: list[np.ndarray]) -> float:
    """Mean |frame[t+1](x + flow) - frame[t](x)| over valid pixels, with exact renderer motion.

    flows[t] (H, W, 2) maps pixel (row, col) of frame t to its sub-pixel (row, col) offset
    in frame t+1; valid[t] marks pixels visible in both.
    """
    errors = []
    for a, b, flow, ok in zip(frames, frames[1:], flows, valid):
        ga, gb = grey(a), grey(b)
        rows, cols = np.mgrid[0:ga.shape[0], 0:ga.shape[1]].astype(float)
        warped = ndimage.map_coordinates(gb, [rows + flow[..., 0], cols + flow[..., 1]], order=1, mode="nearest")
        errors.append(np.abs(warped - ga)[ok].mean() if ok.any() else 0.0)
    return float(np.mean(errors)) if errors else 0.0


def grey(image: np.ndarray) -> np.ndarray:
    """Luminance (H, W) in [0, 1] of a grey or RGB image."""
    f = as_float(image)
    return color.rgb2gray(f) if f.ndim == 3 else f
