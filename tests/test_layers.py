"""The package's shape: data flows one way through the stage subpackages, with no import cycles.

Every `toolkit` import counts, function-local ones too (a local import that dodges a cycle is a
cycle). A stage may import its own modules and the stages before it in LAYERS.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "toolkit"
LAYERS = ["base", "mesh", "preprocessing", "rendering", "evaluation", "report", "experiment", "viewer", "cli", "api"]
# Shared by every stage: errors, atomic files, caches, images, package resources, the loggers, the
# camera model (the budget step of preprocessing measures edges in pixels at a view), the C
# allocator's policy, the work bounds every stage checks.
BASE = {"errors", "files", "cache", "images", "resources", "log", "camera", "data", "_glsl", "allocator", "limits"}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer(module: str) -> int:
    parts = module.split(".")
    if len(parts) == 1:
        return LAYERS.index("api")  # toolkit/__init__ and __main__ front the whole package
    head = parts[1]
    if head in ("__main__", "api"):
        return LAYERS.index("api")
    return LAYERS.index("base") if head in BASE else LAYERS.index(head)


def imports() -> dict[str, set[str]]:
    graph = {}
    for path in PACKAGE.rglob("*.py"):
        name = module_name(path)
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("toolkit"):
                found.add(node.module)
                found.update(f"{node.module}.{a.name}" for a in node.names
                             if (PACKAGE.parent / f"{node.module}.{a.name}".replace(".", "/")).with_suffix(".py").exists())
            elif isinstance(node, ast.Import):
                found.update(a.name for a in node.names if a.name.startswith("toolkit"))
        graph[name] = {m for m in found if m != name}
    return graph


def test_no_stage_imports_a_later_stage():
    back_edges = sorted(f"{a} -> {b}" for a, deps in imports().items() for b in deps
                        if layer(b) > layer(a) and b != "toolkit")
    assert back_edges == []


def test_no_import_cycles():
    graph = imports()
    seen, stack, cycles = set(), [], []

    def visit(node: str) -> None:
        if node in stack:
            cycles.append(" -> ".join(stack[stack.index(node):] + [node]))
            return
        if node in seen or node not in graph:
            return
        seen.add(node)
        stack.append(node)
        for dep in sorted(graph[node]):
            if dep != "toolkit":  # the package's lazy __init__ names, never imported back
                visit(dep)
        stack.pop()

    for module in sorted(graph):
        visit(module)
    assert cycles == []


def test_the_layer_map_covers_every_module():
    for module in imports():
        assert 0 <= layer(module) < len(LAYERS), module
