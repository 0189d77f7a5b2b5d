"""Per-pass GPU times for `sumie bench --passes`: GL timer queries on a GPU that answers them,
else wall time between glFinish calls. On llvmpipe the brackets are used even though its
queries answer: they time its deferred command submission, not the rasterisation (a 1024x768
colour pass read 0.4 ms there against 20 ms between glFinish calls)."""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager

import moderngl

NO_RESULT = 2 ** 32 - 1  # what llvmpipe's GL_TIME_ELAPSED gives back through moderngl


def timer_queries_work(ctx: moderngl.Context) -> bool:
    """Whether GL_TIME_ELAPSED queries time the GPU here: not on a software rasteriser, and a
    query around a small clear must return a plausible time."""
    if any(soft in ctx.info["GL_RENDERER"].lower() for soft in ("llvmpipe", "softpipe", "swrast")):
        return False
    query = ctx.query(time=True)
    fbo = ctx.simple_framebuffer((64, 64))
    with query:
        fbo.use()
        fbo.clear(0.5, 0.5, 0.5, 1.0)
    ctx.finish()
    elapsed = query.elapsed
    fbo.release()
    return 0 < elapsed < NO_RESULT


class PassTimer:
    """Collects milliseconds per named pass over frames; `method` says how they were measured."""

    def __init__(self, ctx: moderngl.Context) -> None:
        self.ctx = ctx
        self.method = "GL timer query" if timer_queries_work(ctx) else "glFinish-bracketed wall time"
        self.times: dict[str, list[float]] = defaultdict(list)

    @contextmanager
    def measure(self, name: str) -> Iterator[None]:
        if self.method == "GL timer query":
            query = self.ctx.query(time=True)
            with query:
                yield
            self.times[name].append(query.elapsed / 1e6)
            return
        self.ctx.finish()
        start = time.perf_counter()
        yield
        self.ctx.finish()
        self.times[name].append((time.perf_counter() - start) * 1e3)

    def medians(self) -> dict[str, float]:
        """Median ms of each pass, in the order the passes first ran."""
        import statistics  # here: every render imports this module, only the bench takes medians

        return {name: statistics.median(values) for name, values in self.times.items()}
