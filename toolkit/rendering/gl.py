"""The one way to get an OpenGL context: headless EGL, on llvmpipe or a GPU alike."""

from __future__ import annotations

import os

import moderngl
import numpy as np

from toolkit.errors import ToolkitError

EGL_DEVICE_ENV = "SUMIE_EGL_DEVICE"  # which EGL device (GPU) this process renders on
# The sonames the dynamic loader resolves (Mesa's and glvnd's alike). glcontext looks them up by
# ctypes.util.find_library unless given, which runs `ldconfig -p` twice: 6 ms of every start.
# Its $GLCONTEXT_LINUX_LIBGL / $GLCONTEXT_LINUX_LIBEGL still override them.
LIBGL, LIBEGL = "libGL.so.1", "libEGL.so.1"


def egl_device() -> int | None:
    """The EGL device index from $SUMIE_EGL_DEVICE, or None for the driver's first device."""
    value = os.environ.get(EGL_DEVICE_ENV, "").strip()
    if not value:
        return None
    if not value.isdigit():
        raise ToolkitError(EGL_DEVICE_ENV, f"expected an EGL device index (0, 1, ...), got {value!r}")
    return int(value)


def create_context(device: int | None = None) -> moderngl.Context:
    """A standalone GL 3.3+ context through EGL on `device` (an EGL device index; default
    $SUMIE_EGL_DEVICE, else the first); a ToolkitError if the driver or device is missing."""
    device = egl_device() if device is None else device
    options = {"libgl": LIBGL, "libegl": LIBEGL} | ({} if device is None else {"device_index": device})
    try:
        ctx = moderngl.create_context(standalone=True, backend="egl", require=330, **options)
    except Exception as exc:  # moderngl/glcontext raise plain Exceptions for missing EGL
        where = "OpenGL" if device is None else f"OpenGL (EGL device {device})"
        raise ToolkitError(where, f"cannot create a headless EGL context ({exc}); "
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
