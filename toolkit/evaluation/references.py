"""Reference paintings: a derived profile (histograms, style features and stroke statistics,
never the images), leave-one-out spreads, and an image's tone and likeness scores against the set."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from toolkit.errors import ToolkitError
from toolkit.evaluation import likeness as lk
from toolkit.evaluation import metrics as ev
from toolkit.resources import DATA_DIR

SHIPPED_PROFILE = DATA_DIR / "reference_profile.json"


IMAGE_SUFFIXES = {".jpg", ".jpeg", ".png"}




BORDER = 0.03   # trimmed from each side of a painting photograph (mounting, scroll edges)
MIN_PAINTING_SIDE = 64  # px of a reference's shorter side: a smaller image holds no strokes to measure
MIN_REFERENCES = 5  # paintings in a profile: a likeness ranks an image among their leave-one-out distances


def read_image(path: Path) -> np.ndarray:
    """An image to score, RGB, at the feature scale (longest side at most lk.FEATURE_SIDE)."""
    from toolkit.images import read_rgb

    return lk.at_feature_scale(read_rgb(path, longest=lk.FEATURE_SIDE))


def painting_tone(path: Path) -> tuple[dict, np.ndarray, np.ndarray]:
    """describe_tone of a reference painting's file, refusing an image that describes no
    painting: too small to hold strokes at the feature scale (a whole handscroll, 20:1, is a
    strip of 25 px there), or without ink (a blank or uniform image made a profile that scored
    a blank render as a painting)."""
    image = read_image(path)
    h, w = image.shape[:2]
    if min(h, w) < MIN_PAINTING_SIDE:
        raise ToolkitError(str(path), f"{w}x{h} px at the feature scale (at most {lk.FEATURE_SIDE} px a side): "
                           f"too small or too narrow for a reference painting (at least {MIN_PAINTING_SIDE} px "
                           "a side there; crop a section)")
    tone, density, valid = describe_tone(image, border=BORDER)
    if tone["coverage"] == 0:
        raise ToolkitError(str(path), "no ink on it (coverage 0): a blank or uniform image is no reference painting")
    return tone, density, valid


def describe_tone(image: np.ndarray, *, border: float = 0.0) -> tuple[dict, np.ndarray, np.ndarray]:
    """Inked-pixel tone histogram, coverage and style features of one image (at the feature
    scale), with the ink density and mask they came from."""
    image = lk.at_feature_scale(image)
    density, valid = ev.ink_density(image, border=border)
    features = lk.style_features(density, valid, ev.grey(image))
    tone = {"hist": ev.tone_histogram(density, mask=valid & (density > ev.INK)).round(6).tolist(),
            "coverage": features["coverage"], "features": features}
    return tone, density, valid


def describe(image: np.ndarray, *, border: float = 0.0) -> dict:
    """Tone histogram, coverage, style features and stroke statistics of one image."""
    return _with_strokes(*describe_tone(image, border=border))


def _with_strokes(tone: dict, density: np.ndarray, valid: np.ndarray) -> dict:
    """A describe_tone result with the stroke statistics of its ink."""
    return {**tone, **ev.strokes(density, mask=valid)}


def build_profile(folder: Path) -> dict:
    """The profile of every image in `folder`, with the MANIFEST's hash for provenance."""
    if not folder.is_dir():
        raise ToolkitError(str(folder), "references folder not found")
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise ToolkitError(str(folder), "no reference images (.jpg/.png) found")
    images = {p.name: _with_strokes(*painting_tone(p)) for p in files}
    _check_paintings(folder, images)
    manifest = folder / "MANIFEST.tsv"
    return {"bins": ev.TONE_BINS, "max_side": lk.FEATURE_SIDE, "border": BORDER, "code": profile_code(),
            "manifest_sha256": hashlib.sha256(manifest.read_bytes()).hexdigest() if manifest.is_file() else None,
            "command": f"sumie profile-references {folder} -o toolkit/data/reference_profile.json",
            "images": images}


def _check_paintings(folder: Path, images: dict[str, dict]) -> None:
    """Enough distinct paintings for their leave-one-out ranks: with one, every statistic was NaN
    (and a numpy warning); with few, a likeness takes a handful of values; a painting given twice
    (the same ink statistics under two names) counted twice, each copy at distance 0 from the other."""
    seen: dict[str, str] = {}
    for name, described in images.items():
        same = json.dumps([described["hist"], described["features"]], sort_keys=True)
        if same in seen:
            raise ToolkitError(str(folder / name), f"the same painting as {seen[same]} (identical ink statistics): "
                               "keep one copy")
        seen[same] = name
    if len(images) < MIN_REFERENCES:
        raise ToolkitError(str(folder), f"{len(images)} reference painting(s): at least {MIN_REFERENCES} are needed "
                           "(each is ranked among the others)")


def profile_code() -> str:
    """Hash of the code that turns a painting into profile numbers: a shipped profile made by
    other code would score every image against stale numbers, so it is refused."""
    from toolkit.cache import source_hash

    return source_hash("evaluation/metrics", "evaluation/likeness", "evaluation/references", "images")


def load_profile(folder: str | None) -> dict:
    """A folder's profile when given, else the shipped one (so a fresh machine can score)."""
    if folder:
        profile = build_profile(Path(folder))
    else:
        profile = json.loads(SHIPPED_PROFILE.read_text())
        if profile.get("code") != profile_code():
            raise ToolkitError(str(SHIPPED_PROFILE), "made by other evaluation code than this (stale); rebuild it: "
                               f"{profile.get('command', 'sumie profile-references DIR -o ' + str(SHIPPED_PROFILE))}")
    profile["leave_one_out"] = leave_one_out(profile).tolist()  # once, not per scored image
    loo, own = lk.reference_spread(profile)
    profile["spread"] = {"loo": loo.tolist(), "own": own.tolist()}
    return profile


def target_features(path: str | Path) -> dict[str, dict[str, float]]:
    """Style features of the painting(s) a style is tuned towards: one image, or a folder's."""
    path = Path(path)
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    elif path.is_file() and path.suffix.lower() in IMAGE_SUFFIXES:
        files = [path]
    else:
        raise ToolkitError(str(path), "target painting not found (an image .jpg/.png, or a folder of them)")
    if not files:
        raise ToolkitError(str(path), "no target paintings (.jpg/.png) in the folder")
    return {p.name: painting_tone(p)[0]["features"] for p in files}


def leave_one_out(profile: dict) -> np.ndarray:
    """Each reference's median EMD to all the others."""
    hists = [np.array(v["hist"]) for v in profile["images"].values()]
    return np.array([np.median([ev.tone_emd(h, o) for j, o in enumerate(hists) if j != i])
                     for i, h in enumerate(hists)])


def tone_scores(hist: np.ndarray, profile: dict, *, exclude: str | None = None) -> dict[str, float]:
    """EMD, chi-square and intersection of the inked-pixel tone histogram against each
    reference: medians and EMD quartiles."""
    refs = {k: np.array(v["hist"]) for k, v in profile["images"].items() if k != exclude}
    emd = np.array([ev.tone_emd(hist, h) for h in refs.values()])
    return {"tone_emd_median": float(np.median(emd)), "tone_emd_p25": float(np.percentile(emd, 25)),
            "tone_emd_p75": float(np.percentile(emd, 75)),
            "tone_chi2_median": float(np.median([ev.tone_chi2(hist, h) for h in refs.values()])),
            "tone_intersection_median": float(np.median([ev.tone_intersection(hist, h) for h in refs.values()]))}


def score(tone: dict, profile: dict, *, exclude: str | None = None) -> dict[str, float]:
    """Coverage, tone distances and painting-likeness of a `describe_tone` result."""
    return {"coverage": tone["coverage"], **tone_scores(np.array(tone["hist"]), profile, exclude=exclude),
            **lk.painting_likeness(tone["features"], profile, exclude=exclude)}
