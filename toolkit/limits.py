"""How much work one command, step or run may ask for: each is refused, naming the limit and
the way past it, before any of the work starts (a typo's 1e8 must not run for days)."""

from __future__ import annotations

import os

MAX_FACES = 20_000_000  # about 1 GB of GPU buffers: beyond it, decimate first (SUMIE_MAX_FACES raises it)
MAX_CELLS = 20_000  # cells of a run, or trials of a study (SUMIE_MAX_CELLS raises it)
MAX_SMOOTH_STEPS = 10_000  # smoothing steps of one step: more changes nothing visible
MAX_TIMED_FRAMES = 10_000  # timed (or warm-up) frames of a cell, a bench or a trial


def max_faces() -> int:
    """The face limit in force: MAX_FACES, or the SUMIE_MAX_FACES environment variable."""
    return int(os.environ.get("SUMIE_MAX_FACES", MAX_FACES))


def cell_limit() -> int:
    """The most cells a run (or trials a study) may have: MAX_CELLS, or $SUMIE_MAX_CELLS."""
    return int(os.environ.get("SUMIE_MAX_CELLS", MAX_CELLS))
