"""Wavefront OBJ and MTL, parsed as their specs say: whitespace-separated tokens, polygon faces
with v/vt/vn corners and negative indices, smoothing groups, several `mtllib` names, `map_Kd`
options before the file name.

Written by hand because pymeshlab's OBJ reader keeps neither per-corner normals nor smoothing
groups (a flat-shaded export becomes a smooth blob), and because a texture path must be checked
before any library opens it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from toolkit.errors import ToolkitError

# map_Kd options and how many arguments each takes (-o/-s/-t take 1 to 3 numbers).
MAP_OPTIONS = {"-blendu": 1, "-blendv": 1, "-bm": 1, "-boost": 1, "-cc": 1, "-clamp": 1, "-imfchan": 1,
               "-mm": 2, "-texres": 1, "-type": 1, "-o": 3, "-s": 3, "-t": 3}


@dataclass
class ObjData:
    """An OBJ's geometry: triangles as per-corner indices (-1 where a corner has none)."""

    positions: np.ndarray                    # (P, 3) float64
    uvs: np.ndarray                          # (T, 2) float64
    normals: np.ndarray                      # (N, 3) float64
    corners: np.ndarray                      # (M, 3, 3) int64: position, uv, normal index per corner
    smoothing: np.ndarray                    # (M,) int64: smoothing group, 0 = off (flat)
    mtllibs: list[str] = field(default_factory=list)
    has_smoothing: bool = False
    material: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # (M,) index into material_names (usemtl), -1 before any
    material_names: list[str] = field(default_factory=list)


def _lines(path: Path):
    """(line number, tokens) without comments, joining backslash continuations."""
    pending: list[str] = []
    start = 0
    for number, raw in enumerate(_text(path).splitlines(), 1):
        text = raw.split("#", 1)[0].rstrip()
        if not pending:
            start = number
        if text.endswith("\\"):
            pending.append(text[:-1])
            continue
        tokens = " ".join([*pending, text]).split()
        pending = []
        if tokens:
            yield start, tokens


def _text(path: Path) -> str:
    """The file as text: UTF-8 whatever the locale, a byte-order mark skipped (exporters on
    Windows write one), UTF-16 where its mark says so (PowerShell's `>` writes it)."""
    data = path.read_bytes()
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        return data.decode("utf-16", errors="replace")
    if b"\0" in data[:65536]:
        raise ToolkitError(str(path), "binary data, not an OBJ text file")
    return data.decode("utf-8-sig", errors="replace")


def _floats(where: str, tokens: list[str], count: int) -> list[float]:
    try:
        values = [float(t) for t in tokens[:count]]
    except ValueError:
        raise ToolkitError(where, f"expected {count} numbers, got {' '.join(tokens)!r}") from None
    if len(values) < count:
        raise ToolkitError(where, f"expected {count} numbers, got {len(values)}")
    return values


def _index(where: str, text: str, count: int) -> int:
    """A 1-based (or negative, relative) OBJ index as 0-based; -1 for an empty slot."""
    if text == "":
        return -1
    try:
        i = int(text)
    except ValueError:
        raise ToolkitError(where, f"bad index {text!r}") from None
    resolved = i - 1 if i > 0 else count + i
    if i == 0 or not 0 <= resolved < count:
        raise ToolkitError(where, f"face index out of range (1..{count}): {i}")
    return resolved


def read_obj(path: Path) -> ObjData:
    """Parse an OBJ file; every defect is one ToolkitError naming the file and line."""
    positions: list[list[float]] = []
    uvs: list[list[float]] = []
    normals: list[list[float]] = []
    corners: list[list[tuple[int, int, int]]] = []
    smoothing: list[int] = []
    mtllibs: list[str] = []
    material: list[int] = []
    names: dict[str, int] = {}
    group, seen_s, current = 0, False, -1
    for number, tokens in _lines(path):
        where = f"{path}: line {number}"
        key, args = tokens[0], tokens[1:]
        if key == "v":
            xyz = _floats(where, args, 3)
            if not np.isfinite(xyz).all():
                raise ToolkitError(where, "vertex position is NaN or infinite")
            positions.append(xyz)
        elif key == "vt":
            uvs.append((_floats(where, args, 2) if len(args) >= 2 else [*_floats(where, args, 1), 0.0]))
        elif key == "vn":
            normals.append(_floats(where, args, 3))
        elif key == "f":
            if len(args) < 3:
                raise ToolkitError(where, "a face needs at least 3 corners")
            polygon = []
            for corner in args:
                parts = (corner.split("/") + ["", ""])[:3]
                polygon.append((_index(where, parts[0], len(positions)), _index(where, parts[1], len(uvs)),
                                _index(where, parts[2], len(normals))))
            for k in range(1, len(polygon) - 1):  # fan triangulation (exact for convex polygons)
                corners.append([polygon[0], polygon[k], polygon[k + 1]])
                smoothing.append(group)
                material.append(current)
        elif key == "s":
            seen_s = True
            value = args[0] if args else "off"
            group = 0 if value in ("off", "0") else (int(value) if value.isdigit() else 1)
        elif key == "mtllib":
            mtllibs.extend(args)
        elif key == "usemtl":
            current = names.setdefault(" ".join(args), len(names))
    return ObjData(np.array(positions, float).reshape(-1, 3), np.array(uvs, float).reshape(-1, 2),
                   np.array(normals, float).reshape(-1, 3), np.array(corners, np.int64).reshape(-1, 3, 3),
                   np.array(smoothing, np.int64), mtllibs, seen_s, np.array(material, np.int64), list(names))


def mtllib_names(path: Path) -> list[str]:
    """The material library names an OBJ's `mtllib` lines give, without parsing its geometry."""
    return [name for match in re.finditer(r"^[ \t]*mtllib[ \t]+([^\r\n#]*)", _text(path), re.MULTILINE)
            for name in match.group(1).split()]


def material_textures(mtl: Path) -> list[tuple[str, str]]:
    """(material, diffuse texture file name) of each map_Kd in an MTL file, in file order,
    options skipped (a name may hold spaces)."""
    found = []
    material = ""
    for _, tokens in _lines(mtl):
        if tokens[0] == "newmtl":
            material = " ".join(tokens[1:])
        if tokens[0] != "map_Kd":
            continue
        args, i = tokens[1:], 0
        while i < len(args) and args[i] in MAP_OPTIONS:
            most = MAP_OPTIONS[args[i]]
            i += 1
            taken = 0
            while taken < most and i < len(args) - 1 and (_is_number(args[i]) or most == 1 and taken == 0):
                i += 1
                taken += 1
        if i < len(args):
            found.append((material, " ".join(args[i:])))
    return found


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
