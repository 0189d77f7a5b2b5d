"""The one way to get an OpenGL context: headless EGL, on llvmpipe or a GPU alike."""

from __future__ import annotations

import moderngl
import numpy as np

from toolkit.errors import ToolkitError


def create_context() -> moderngl.Context:
    """A standalone GL 3.3+ context through EGL; a ToolkitError if the driver is missing."""
    try:
        ctx = moderngl.create_context(standalone=True, backend="egl", require=330)
    except Exception as exc:  # moderngl/glcontext raise plain Exceptions for missing EGL
        raise ToolkitError("OpenGL", f"cannot create a headless EGL context ({exc}); "
                           "install libegl1 and libgl1-mesa-dri") from None
    return ctx


def make_current(ctx: moderngl.Context) -> None:
    """Make `ctx` the current context. Several contexts may live in one process (tests, the
    viewer, a runner's worker) and GL calls go to whichever is current; moderngl's `with ctx:`
    does not nest (its exit leaves no context current), so this only ever enters."""
    ctx.__enter__()


def mat4_bytes(matrix: np.ndarray) -> bytes:
    """A 4x4 numpy matrix as the column-major float32 bytes GLSL's mat4 expects."""
    return np.asarray(matrix, np.float32).T.tobytes()


def renderer_info(ctx: moderngl.Context) -> dict[str, str]:
    """GL vendor, renderer and version strings, for manifests and reports."""
    return {k: str(ctx.info.get(k, "")) for k in ("GL_VENDOR", "GL_RENDERER", "GL_VERSION")}
