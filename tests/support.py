"""Helpers several test modules share: the tiny experiment config and a run's worker processes."""

from __future__ import annotations

from pathlib import Path

TINY = """
name = "tiny"
meshes = ["sphere-482", "cartoon-airplane"]
recipes = ["none", "lowpoly-fix"]
[render]
width = 96
height = 72
frames = 2
warmup = 1
[sweep]
"style.wobble" = [0.0, 1.0]
[report]
thumbnail = 48
"""
TIMING = {"frame_ms", "eval_s", "preprocess_s"}


def spawned_children(pid: int) -> list[int]:
    """Spawned worker processes of `pid` (pool or cluster workers, not multiprocessing's resource tracker)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmdline = (stat.parent / "cmdline").read_bytes()
        except OSError:
            continue
        if int(fields[1]) == pid and b"spawn_main" in cmdline and b"resource_tracker" not in cmdline:
            found.append(int(stat.parent.name))
    return sorted(found)
