"""Rendering: style, camera, shaders, the renderer, post passes, scenes, timing."""
