"""GLSL program loading: files from shaders/, switches injected as #defines, programs cached.

Defines go right after #version followed by `#line 2`, so compiler errors cite the file's own
lines. A define the file never tests is an error, never a silent no-op.
"""

from __future__ import annotations

import re
from pathlib import Path

import moderngl

from toolkit.errors import ToolkitError
from toolkit.rendering.gl import make_current
from toolkit.resources import SHADER_DIR

_SWITCH = re.compile(r"^\s*#\s*(?:if|ifdef|ifndef|elif)\s+(\w+)", re.MULTILINE)


def switches_of(source: str) -> set[str]:
    """The preprocessor names a shader source tests."""
    return set(_SWITCH.findall(source))


def with_defines(source: str, defines: dict[str, int], path: Path) -> str:
    """Insert `#define NAME VALUE` lines after #version; unknown names raise ToolkitError."""
    unknown = set(defines) - switches_of(source)
    if unknown:
        raise ToolkitError(str(path), f"unknown define(s) {', '.join(sorted(unknown))}")
    first, _, rest = source.partition("\n")
    if not first.startswith("#version"):
        raise ToolkitError(str(path), "first line must be #version")
    lines = "".join(f"#define {k} {int(v)}\n" for k, v in sorted(defines.items()))
    return f"{first}\n{lines}#line 2\n{rest}"


_GLSL_ERROR = re.compile(r"\d+:(\d+)\(\d+\):\s*(error.*)")


def _locate(message: str, vpath: Path, fpath: Path) -> tuple[str, str]:
    """(file:line, problem) from a GLSL compiler log; `#line 2` keeps lines the file's own."""
    stage = vpath if "vertex_shader" in message.split("error")[0] else fpath
    found = _GLSL_ERROR.search(message)
    if found:
        return f"{stage}:{found.group(1)}", found.group(2).strip()
    return str(stage), "GLSL compile/link failed: " + " ".join(message.split())[:300]


class ProgramCache:
    """Compiled programs keyed by (vertex file, fragment file, defines)."""

    def __init__(self, ctx: moderngl.Context, shader_dir: Path = SHADER_DIR) -> None:
        self.ctx = ctx
        self.shader_dir = shader_dir
        self._programs: dict[tuple, moderngl.Program] = {}

    def get(self, vert: str, frag: str, defines: dict[str, int] | None = None) -> moderngl.Program:
        defines = defines or {}
        key = (vert, frag, tuple(sorted(defines.items())))
        if key not in self._programs:
            self._programs[key] = self.compile(vert, frag, defines)
        return self._programs[key]

    def compile(self, vert: str, frag: str, defines: dict[str, int]) -> moderngl.Program:
        """Compile from files now (no cache): hot reload uses this and keeps the old program on error."""
        vpath, fpath = self.shader_dir / vert, self.shader_dir / frag
        for p in (vpath, fpath):
            if not p.is_file():
                raise ToolkitError(str(p), "shader file not found")
        fsrc = with_defines(fpath.read_text(), defines, fpath) if defines else fpath.read_text()
        make_current(self.ctx)
        try:
            return self.ctx.program(vertex_shader=vpath.read_text(), fragment_shader=fsrc)
        except moderngl.Error as exc:
            raise ToolkitError(*_locate(str(exc), vpath, fpath)) from None

    def release(self) -> None:
        """Free every compiled program."""
        for program in self._programs.values():
            program.release()
        self._programs.clear()

    def reload(self) -> str | None:
        """Recompile every cached program from its files. All succeed and replace the old ones,
        or none does: the old programs stay and the first error (file:line) is returned."""
        fresh = {}
        for key in self._programs:
            vert, frag, defines = key
            try:
                fresh[key] = self.compile(vert, frag, dict(defines))
            except ToolkitError as exc:
                for program in fresh.values():
                    program.release()
                return str(exc)
        for key, program in fresh.items():
            self._programs[key] = program
        return None
