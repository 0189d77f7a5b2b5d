"""Where the package's own files are, installed or in a checkout: GLSL shaders and data."""

from __future__ import annotations

from pathlib import Path

DATA_DIR = Path(__file__).resolve().parent / "data"


def shader_dir() -> Path:
    """Where the GLSL files are: inside the installed package (toolkit/_glsl, from a wheel), else
    the checkout's shaders/ (an editable install or a source tree, where hot reload edits them)."""
    package = Path(__file__).resolve().parent  # a wheel installs files (importlib.resources: 6 ms of start-up)
    installed = package / "_glsl"
    return installed if installed.is_dir() else package.parent / "shaders"


SHADER_DIR = shader_dir()
