"""Reading and writing raster images: the one place pixels meet files (RGB uint8, top row first)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from toolkit.errors import ToolkitError
from toolkit.files import atomic_path

WRITABLE = {".png", ".jpg", ".jpeg"}


def read_rgb(path: str | Path, *, what: str = "image") -> np.ndarray:
    """An image file as (H, W, 3) uint8 RGB. Missing or undecodable: one ToolkitError; a JPEG
    cut short (no end-of-image marker, which OpenCV decodes grey to the bottom): a warning."""
    import cv2

    path = Path(path)
    if not path.is_file():
        raise ToolkitError(str(path), f"{what} file not found")
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise ToolkitError(str(path), f"{what} is not a readable image")
    if path.suffix.lower() in (".jpg", ".jpeg") and not path.read_bytes().rstrip(b"\0").endswith(b"\xff\xd9"):
        warnings.warn(f"{path}: truncated JPEG (no end marker): the missing rows decode as grey", stacklevel=2)
    return np.ascontiguousarray(image[:, :, ::-1])


def check_output(path: str | Path) -> Path:
    """An image path we can write: a known extension, not a folder (checked before any work)."""
    path = Path(path)
    if path.is_dir():
        raise ToolkitError(str(path), "is a directory, not an image file to write")
    if path.suffix.lower() not in WRITABLE:
        raise ToolkitError(str(path), f"unknown image extension '{path.suffix}' (use {', '.join(sorted(WRITABLE))})")
    return path


def write_png(path: str | Path, image: np.ndarray) -> None:
    """Write an RGB(A) uint8 image atomically; the extension (.png, .jpg) picks the format."""
    import cv2

    path = check_output(path)
    bgr = image[..., ::-1] if image.ndim == 3 else image
    with atomic_path(path) as tmp:
        if not cv2.imwrite(str(tmp), np.ascontiguousarray(bgr)):
            raise ToolkitError(str(path), "could not write image")
