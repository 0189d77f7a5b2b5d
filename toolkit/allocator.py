"""The C allocator's policy for frame-sized arrays.

glibc hands every freed block above 128 KB back to the kernel (its mmap and trim thresholds),
so each frame-sized NumPy temporary is page-faulted in anew: on the 2-core VM the toolkit is
built on, a 700x700 float64 difference and its absolute value took 8.6 ms that way and 0.43 ms
in pages already mapped (a metric call faulted 11,000 pages). `keep_freed_memory` keeps freed
blocks in the heap for reuse; the price is that a process's resident memory stays at its peak
instead of shrinking after it. The toolkit's own
front-ends (the `sumie` command, every runner process) call it; a script using the API may.
Written by hand: no maintained package sets glibc's mallopt thresholds (one ctypes call each).
"""

from __future__ import annotations

import ctypes
import os

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3  # glibc's <malloc.h> parameter numbers
MMAP_THRESHOLD = 32 << 20  # glibc's largest: a block above it (a 2048x1536 float64 RGB frame) is mapped anew
TRIM_THRESHOLD = 1 << 30  # free memory at the heap's top kept up to this much before it is returned


def keep_freed_memory() -> bool:
    """Make glibc keep freed blocks up to `MMAP_THRESHOLD` for reuse (mallopt). Returns whether
    both thresholds were set: False where the C library is not glibc (nothing changes there)."""
    try:
        glibc = os.confstr("CS_GNU_LIBC_VERSION")  # glibc alone names itself here
    except (ValueError, OSError, AttributeError):  # no such name (macOS, musl) or no confstr (Windows)
        return False
    if not glibc:
        return False
    libc = ctypes.CDLL(None)
    mapped = bool(libc.mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD))
    return mapped and bool(libc.mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))
