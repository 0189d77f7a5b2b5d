"""keep_freed_memory: frame-sized temporaries reuse mapped pages instead of faulting new ones."""

import os
import subprocess
import sys
import textwrap

import pytest

# A fresh interpreter (glibc's default thresholds): minor page faults per |a[1:] - a[:-1]| of a
# 700x700 float64 array (two 3.9 MB temporaries, under the 4 MB from which NumPy asks for huge
# pages), before and after keep_freed_memory. Before, both are mapped anew each time (about
# 1,900 faults of 4 KB pages, measured); after, the freed blocks are reused (none).
FAULTS = textwrap.dedent("""
    import resource, numpy as np
    from toolkit.allocator import keep_freed_memory

    a = np.random.default_rng(0).random((701, 700))

    def faults_per_op(n=20):
        np.abs(a[1:] - a[:-1])  # the first results may map their pages either way
        start = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for _ in range(n):
            np.abs(a[1:] - a[:-1])
        return (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - start) / n

    before = faults_per_op()
    print(before, keep_freed_memory(), faults_per_op())
""")


@pytest.mark.skipif(not sys.platform.startswith("linux") or not os.confstr("CS_GNU_LIBC_VERSION"),
                    reason="glibc's thresholds")
def test_freed_frame_sized_blocks_are_reused_not_faulted_in_again():
    out = subprocess.run([sys.executable, "-c", FAULTS], capture_output=True, text=True, check=True).stdout.split()
    before, applied, after = float(out[0]), out[1], float(out[2])
    assert applied == "True"
    assert before > 900  # at least one of the two 3.9 MB results mapped anew each time
    assert after < 10
