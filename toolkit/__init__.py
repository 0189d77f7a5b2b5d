"""sumie toolkit: real-time sumi-e rendering of 3D meshes (preprocess, render, evaluate).

The short path::

    import toolkit
    img = toolkit.renderer("bunny", style={"screen_edges": True}).image   # (768, 1024, 3) uint8

`Renderer` draws many frames with one context; `preprocess`, `evaluate` and `run` are the
other stages. Names load on first use, so `import toolkit` stays light. `keep_freed_memory()`
makes a script's frame-sized NumPy temporaries as cheap as the `sumie` command's (allocator.py).
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__version__ = "0.1.0"
__all__ = ["Camera", "Light", "Mesh", "RenderResult", "Renderer", "Style", "ToolkitError", "as_mesh",
           "create_context", "evaluate", "keep_freed_memory", "load_mesh", "preprocess", "render", "run"]

_WHERE = {"render": "api", "preprocess": "api", "evaluate": "api", "run": "api", "as_mesh": "api",
          "RenderResult": "api", "Renderer": "rendering.renderer", "Style": "rendering.style",
          "Camera": "camera", "Light": "camera", "Mesh": "mesh.core", "load_mesh": "mesh.io",
          "ToolkitError": "errors", "create_context": "rendering.gl", "keep_freed_memory": "allocator"}


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'toolkit' has no attribute {name!r}")
    return getattr(import_module(f"toolkit.{_WHERE[name]}"), name)


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
