"""Where the package's own files are, installed or in a checkout: GLSL shaders and data."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

DATA_DIR = Path(__file__).resolve().parent / "data"


def shader_dir() -> Path:
    """Where the GLSL files are: inside the installed package (toolkit/_glsl, from a wheel), else
    the checkout's shaders/ (an editable install or a source tree, where hot reload edits them)."""
    installed = files("toolkit") / "_glsl"
    if installed.is_dir():
        return Path(str(installed))
    return Path(__file__).resolve().parent.parent / "shaders"


SHADER_DIR = shader_dir()
