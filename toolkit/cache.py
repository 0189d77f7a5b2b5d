"""Where built artefacts are cached, and what invalidates them: the sources that made them."""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import cache
from pathlib import Path

import numpy as np

PACKAGE = Path(__file__).resolve().parent


def cache_dir() -> Path:
    """$SUMIE_CACHE or ~/.cache/sumie."""
    return Path(os.environ.get("SUMIE_CACHE", Path.home() / ".cache" / "sumie"))


@cache
def source_hash(*modules: str) -> str:
    """Short hash of the named toolkit modules' source: a cache key part that changes whenever
    the code producing a cached artefact does, so a stale cache is never reused."""
    h = hashlib.sha256()
    for name in modules:
        h.update((PACKAGE / f"{name}.py").read_bytes())
    return h.hexdigest()[:12]


@cache
def code_hash() -> str:
    """Short hash of every toolkit module and shader: part of each experiment cell's key, so a
    result made by other code is never reused."""
    from toolkit.resources import SHADER_DIR

    h = hashlib.sha256()
    for path in sorted([*PACKAGE.rglob("*.py"), *SHADER_DIR.glob("*.[vf][er]*")]):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:12]


def file_hash(*paths: Path) -> str:
    """Short hash of files' bytes (a mesh file, a reference folder's images)."""
    h = hashlib.sha256()
    for path in paths:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def array_hash(*arrays: np.ndarray | None) -> str:
    """Short SHA-256 of arrays' bytes and shapes (None skipped): a cache key part for data."""
    h = hashlib.sha256()
    for arr in arrays:
        if arr is not None:
            h.update(np.ascontiguousarray(arr).tobytes())
            h.update(str(arr.shape).encode())
    return h.hexdigest()[:16]


@contextmanager
def cache_write() -> Iterator[None]:
    """A block writing one cache entry (atomically, with toolkit.files): a cache that cannot be
    written only slows the next run, it never fails this one. Every cache write goes through it."""
    from toolkit.errors import ToolkitError

    try:
        yield
    except ToolkitError:  # atomic_path's one-line "cannot write": nothing half-written is left
        pass


def cached_array(kind: str, key: str, build: Callable[[], np.ndarray]) -> np.ndarray:
    """`build()`'s array, kept in the cache as `kind/key.npy`: read when there, else built and
    written atomically (`cache_write`); one that cannot be read (not ours: writes are atomic)
    is built again. `key` must name everything that made the array (its inputs' and code's
    hashes)."""
    from toolkit.files import atomic_path

    path = cache_dir() / kind / f"{key}.npy"
    if path.is_file():
        try:
            return np.load(path)
        except (OSError, ValueError):
            pass
    array = build()
    with cache_write(), atomic_path(path) as tmp:
        np.save(tmp, array)
    return array
