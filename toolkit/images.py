"""Reading and writing raster images: the one place pixels meet files (RGB uint8, top row first)."""

from __future__ import annotations

import contextlib
import os
import struct
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from isal import isal_zlib  # ISA-L's deflate (zlib's format): 4-5x zlib 1.2's fastest level, files within 2-3%

from toolkit.errors import ToolkitError
from toolkit.files import atomic_path, check_writable

WRITABLE = {".png", ".jpg", ".jpeg"}
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
JPEG_SUFFIXES = (".jpg", ".jpeg")


def read_rgb(path: str | Path, *, what: str = "image", longest: int | None = None) -> np.ndarray:
    """An image file as (H, W, 3) uint8 RGB, transparent pixels as white paper. Missing or
    undecodable: one ToolkitError; a JPEG cut short (no end-of-image marker, which OpenCV
    decodes grey to the bottom): a warning, the only line (libjpeg's own is kept off the
    process's stderr). `longest`: the caller scales the image down to this longest side, so a
    JPEG of four times that or more is decoded at 1/2, 1/4 or 1/8 scale (libjpeg's DCT
    scaling), keeping at least twice `longest`: a 192-megapixel scan in 0.18 s, not 1.4 s and 600 MB."""
    import cv2

    path = Path(path)
    if not path.is_file():
        raise ToolkitError(str(path), f"{what} file not found")
    cut = path.suffix.lower() in JPEG_SUFFIXES and not path.read_bytes().rstrip(b"\0").endswith(b"\xff\xd9")
    flag = _decode_flag(path, longest)
    level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)  # its decoders' own messages: a second line
    try:
        with _stderr_silenced() if cut else contextlib.nullcontext():
            image = cv2.imread(str(path), flag)  # from a file: libjpeg ends a cut one with grey rows
    finally:
        cv2.utils.logging.setLogLevel(level)
    if image is None:
        raise ToolkitError(str(path), f"{what} is not a readable image")
    if cut:
        warnings.warn(f"{path}: truncated JPEG (no end marker): the missing rows decode as grey", stacklevel=2)
    if flag == cv2.IMREAD_UNCHANGED:
        image = _as_colour(image, str(path))
    return np.ascontiguousarray(image[:, :, ::-1])


def _decode_flag(path: Path, longest: int | None) -> int:
    """How to decode the file: a JPEG (no alpha) at a reduced scale where `longest` allows,
    every channel of an image that may have transparency, else as 8-bit BGR."""
    import cv2

    if path.suffix.lower() in JPEG_SUFFIXES:
        return _jpeg_scale(path, longest) if longest else cv2.IMREAD_COLOR
    return cv2.IMREAD_UNCHANGED if _has_alpha(path) else cv2.IMREAD_COLOR


def _jpeg_scale(path: Path, longest: int) -> int:
    """The imread flag that decodes a JPEG at the smallest of 1/8, 1/4, 1/2 and 1 of its size
    whose longest side is still at least 2 x `longest` (its header read by Pillow's JPEG
    reader, which asks no pixel limit of a header)."""
    import cv2
    from PIL import JpegImagePlugin

    try:
        with JpegImagePlugin.JpegImageFile(path) as image:
            side = max(image.size)
    except (OSError, SyntaxError, ValueError):  # no JPEG header Pillow reads: OpenCV decides, at full size
        return cv2.IMREAD_COLOR
    for factor, flag in ((8, cv2.IMREAD_REDUCED_COLOR_8), (4, cv2.IMREAD_REDUCED_COLOR_4), (2, cv2.IMREAD_REDUCED_COLOR_2)):
        if side >= 2 * longest * factor:
            return flag
    return cv2.IMREAD_COLOR


def _has_alpha(path: Path) -> bool:
    """Whether the file may have transparency (an alpha channel, or a palette or colour key
    with one), from its header alone: a brush stroke cut out on transparency stored black there,
    which IMREAD_COLOR kept as ink. True where Pillow will not say (an image past its pixel
    limit): the decode then tells by a fourth channel."""
    from PIL import Image, UnidentifiedImageError

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # a header read, not a decode
            with Image.open(path) as image:
                return image.mode in ("RGBA", "LA", "PA", "RGBa", "La") or "transparency" in image.info
    except Image.DecompressionBombError:
        return True
    except (UnidentifiedImageError, OSError, ValueError):  # not an image Pillow knows: OpenCV decides
        return False


def _as_colour(image: np.ndarray, where: str) -> np.ndarray:
    """An image decoded with every channel (IMREAD_UNCHANGED) as IMREAD_COLOR gives one: 8-bit
    BGR, grey spread to three channels, a fourth channel composited over white."""
    import cv2

    if image.dtype == np.uint16:
        image = high_byte(image)
    if image.dtype != np.uint8:  # a float or 32-bit TIFF: IMREAD_COLOR reads none of them either
        raise ToolkitError(where, f"unsupported {image.dtype} pixels (use 8 or 16 bits)")
    if image.ndim == 2:
        return cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    return over_white(image) if image.shape[2] == 4 else image


def high_byte(pixels: np.ndarray) -> np.ndarray:
    """16-bit pixels as 8, by their high byte (as IMREAD_COLOR reads a 16-bit file): files and
    arrays (the API's) alike."""
    return (pixels >> 8).astype(np.uint8)


def over_white(pixels: np.ndarray) -> np.ndarray:
    """8-bit colour with its alpha, (H, W, 4), composited over white paper as (H, W, 3): files
    and arrays (the API's) alike."""
    colour, alpha = pixels[..., :3].astype(np.float32), pixels[..., 3:].astype(np.float32) / 255
    return np.rint(colour * alpha + 255 * (1 - alpha)).astype(np.uint8)


@contextlib.contextmanager
def _stderr_silenced() -> Iterator[None]:
    """The process's stderr (file descriptor 2) sent to the null device: libjpeg prints its
    warnings there itself, past Python and OpenCV's log level (only around one decode)."""
    sys.stderr.flush()
    saved, null = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(null)


def check_output(path: str | Path) -> Path:
    """An image path we can write: a known extension, not a folder (checked before any work)."""
    path = Path(path)
    if path.is_dir():
        raise ToolkitError(str(path), "is a directory, not an image file to write")
    check_writable(path)
    if path.suffix.lower() not in WRITABLE:
        raise ToolkitError(str(path), f"unknown image extension '{path.suffix}' (use {', '.join(sorted(WRITABLE))})")
    return path


def encode_png(image: np.ndarray) -> bytes:
    """PNG bytes of a uint8 grey (H, W), RGB or RGBA image: rows with the Sub filter, deflated by
    ISA-L at its level 1 (PNG 1.2 spec, sections 9-11). By hand, not by cv2 or Pillow: importing
    cv2 costs a tenth of a render's start-up, and Pillow's adaptive filter encodes 3x slower;
    the files are within a few percent of OpenCV's (tested on renders: 5%)."""
    if image.dtype != np.uint8 or image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[2] not in (3, 4)):
        raise ValueError(f"PNG needs uint8 grey, RGB or RGBA, got {image.dtype} {image.shape}")
    height, width = image.shape[:2]
    channels = 1 if image.ndim == 2 else image.shape[2]
    rows = np.ascontiguousarray(image).reshape(height, width * channels)
    filtered = np.empty((height, width * channels + 1), np.uint8)
    filtered[:, 0] = 1  # filter type Sub: each byte minus the byte one pixel to its left
    filtered[:, 1:channels + 1] = rows[:, :channels]
    np.subtract(rows[:, channels:], rows[:, :-channels], out=filtered[:, channels + 1:])
    data = _zlib_stream(filtered.reshape(-1))
    colour_type = {1: 0, 3: 2, 4: 6}[channels]
    header = struct.pack(">IIBBBBB", width, height, 8, colour_type, 0, 0, 0)
    return PNG_SIGNATURE + _chunk(b"IHDR", header) + _chunk(b"IDAT", data) + _chunk(b"IEND", b"")


PARALLEL_FROM = 1 << 20  # bytes from which the two halves of a PNG's data are deflated at once
LEVEL = 1  # ISA-L's levels are 0-3: 1 as fast as 0 with files 15% smaller; 3 is 3x slower


def _zlib_stream(data: np.ndarray) -> bytes:
    """One zlib stream (RFC 1950) of `data`, deflated by ISA-L, its two halves compressed at the
    same time on two threads when large (it releases the GIL; 7.6 -> 5.3 ms for an ink frame at
    1024x768, 38 ms by zlib's run-length level 1 on one thread). By hand because the module
    deflates on one thread: the first half ends on a byte boundary (a sync flush), so the halves
    concatenate into one deflate stream."""
    if len(data) < PARALLEL_FROM:
        deflate = isal_zlib.compressobj(LEVEL, isal_zlib.DEFLATED, 15)
        return deflate.compress(data) + deflate.flush()
    import threading

    half = len(data) // 2
    first: list[bytes] = []

    def deflate_first() -> None:
        raw = isal_zlib.compressobj(LEVEL, isal_zlib.DEFLATED, -15)  # raw deflate: no header, no checksum
        first.append(raw.compress(data[:half]) + raw.flush(isal_zlib.Z_SYNC_FLUSH))

    worker = threading.Thread(target=deflate_first)
    worker.start()
    raw = isal_zlib.compressobj(LEVEL, isal_zlib.DEFLATED, -15)
    second = raw.compress(data[half:]) + raw.flush()
    worker.join()
    # Header 0x78 0x01: deflate, 32K window, the fastest level's flag, (0x7801 % 31 == 0); Adler-32 of all the data.
    return b"\x78\x01" + first[0] + second + struct.pack(">I", isal_zlib.adler32(data))


def _chunk(kind: bytes, body: bytes) -> bytes:
    """One PNG chunk: length, type, body, CRC-32 of type and body."""
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", isal_zlib.crc32(kind + body))


def write_png(path: str | Path, image: np.ndarray) -> None:
    """Write a uint8 grey, RGB or RGBA image atomically; the extension (.png, .jpg) picks the format."""
    path = check_output(path)
    with atomic_path(path) as tmp:
        if path.suffix.lower() == ".png":
            tmp.write_bytes(encode_png(image))
            return
        import cv2

        bgr = image[..., 2::-1] if image.ndim == 3 else image  # JPEG keeps no alpha
        if not cv2.imwrite(str(tmp), np.ascontiguousarray(bgr)):
            raise ToolkitError(str(path), "could not write image")
