"""Where built artefacts are cached, and what invalidates them: the sources that made them."""

from __future__ import annotations

import hashlib
import os
from functools import cache
from pathlib import Path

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
