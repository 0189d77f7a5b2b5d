"""All metric groups for one render, given its renderer and a ground-truth mesh: shared by the
experiment runner and `sumie compare`. The metrics themselves (toolkit.metrics) need no GL;
this module gathers their inputs: buffers of the reference pass and reference renders."""

from __future__ import annotations

import functools
import time
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from toolkit.camera import Camera, Light
from toolkit.evaluation import metrics as ev
from toolkit.evaluation.likeness import likeness_to
from toolkit.evaluation.linetruth import LineTruth, image_lines
from toolkit.rendering.style import Style

if TYPE_CHECKING:
    from toolkit.mesh.core import Mesh
    from toolkit.rendering.renderer import GBuffer, GpuMesh

METRIC_GROUPS = ("tone", "strokes", "edges", "shading", "leak")
T = TypeVar("T")


class TruthCache:
    """One ground-truth mesh's reference buffers and line truth for the views it was judged from.
    The cells of a sweep judge their renders against the same mesh from the same camera, and would
    draw and trace the same truth again (at 1024x768 on the bunny: 36 ms of GL and 26 of CPU). The
    caller keeps one per truth mesh (the runner's worker, beside the resident mesh). Entries are
    read-only and kept while their arrays hold at most `max_bytes` together, the newest always
    (a 1024x768 view's buffers hold 19 MB, a 3840x2160 view's 200 MB)."""

    def __init__(self, max_bytes: int = 256 << 20) -> None:
        self.max_bytes = max_bytes
        self._entries: OrderedDict[Hashable, tuple[object, int]] = OrderedDict()

    def get(self, key: Hashable) -> object | None:
        """The entry made for `key`, or None."""
        if key not in self._entries:
            return None
        self._entries.move_to_end(key)
        return self._entries[key][0]

    def get_or_make(self, key: Hashable, make: Callable[[], T]) -> T:
        """The entry for `key`, made by `make` and kept when there is none."""
        value = self.get(key)
        if value is None:
            value = make()
            self.put(key, value)
        return value

    def put(self, key: Hashable, value: object) -> None:
        """Keep `value` (its arrays made read-only: every later cell reads the same ones), and
        drop the least recently used entries beyond `max_bytes`."""
        arrays = [a for a in vars(value).values() if isinstance(a, np.ndarray)]
        for array in arrays:
            array.setflags(write=False)
        self._entries[key] = (value, sum(a.nbytes for a in arrays))
        self._entries.move_to_end(key)
        while len(self._entries) > 1 and sum(n for _, n in self._entries.values()) > self.max_bytes:
            self._entries.popitem(last=False)


@ev.shared_thinning()  # one thinning of the lines when strokes and edges would thin the same ink
def measure_render(renderer, gpu, truth_gpu, image: np.ndarray, style: Style, camera: Camera, light: Light, *,
                   metrics: tuple[str, ...] = METRIC_GROUPS, profile: dict | None = None,
                   tolerance_px: float = 2.0, line_threshold: float = 0.5,
                   timings: dict[str, float] | None = None, image_is_render: bool = True,
                   truth_cache: TruthCache | None = None) -> dict[str, float]:
    """Metric groups for `image` (a render of `gpu`); `truth_gpu` is the ground-truth mesh.

    tone: the image itself; strokes and edges: a render of the edges alone (interior=False);
    shading: against the ground-truth mesh rendered in the same style; leak: against the
    front-only render. `image_is_render`: `image` is `renderer.render(gpu, style, camera,
    light)` itself (not a scene's frame), so a reference render that would draw the same frame
    again is not drawn: the truth mesh's when it is `gpu`, the front-only one when nothing can
    show through (`Style.shows_through`). `timings`, when given, receives each step's seconds (the
    metric timing table of the performance experiment; the steps on the pool overlap the others).
    `truth_cache`: `truth_gpu`'s own cache, whose buffers and line truth for this camera, frame
    size and crease angle are used when it has them and kept when it has not."""
    clock = _Clock(timings)
    # GL stays on this thread (the context's); the steps that read finished arrays alone (tone,
    # the line truth, shading) run on the pool beside it: one call's CPU work spread over two
    # cores instead of one (the values are the same functions' of the same arrays).
    with ThreadPoolExecutor(max_workers=2) as pool:
        tone = pool.submit(_tone, image, profile, clock) if "tone" in metrics else None
        row = _gl_groups(renderer, gpu, truth_gpu, image, style, camera, light, metrics=metrics,
                         tolerance_px=tolerance_px, line_threshold=line_threshold, clock=clock,
                         image_is_render=image_is_render, pool=pool, truth_cache=truth_cache)
        return {k: float(v) for k, v in {**(tone.result() if tone else {}), **row}.items()}


def _tone(image: np.ndarray, profile: dict | None, clock: _Clock) -> dict[str, float]:
    """The tone group: ink statistics of the image against the reference profile."""
    from toolkit.evaluation.references import describe_tone, load_profile, score

    with clock("tone: features, histogram, likeness"):
        tone, _, _ = describe_tone(image)  # strokes are measured on the edges-only render
        profile = profile or load_profile(None)
        row = score(tone, profile)
        if profile.get("targets"):  # paintings a style is tuned towards (evaluation.targets)
            row.update(likeness_to(tone["features"], profile["targets"], profile))
    return row


def _gl_groups(renderer, gpu, truth_gpu, image: np.ndarray, style: Style, camera: Camera, light: Light, *,
               metrics: tuple[str, ...], tolerance_px: float, line_threshold: float, clock: _Clock,
               image_is_render: bool, pool: ThreadPoolExecutor, truth_cache: TruthCache | None) -> dict[str, float]:
    """The groups that need GL (reference buffers and renders): strokes, edges, shading, leak.
    Every GL call is made here first; the line truth and the shading group go to `pool`."""
    drawn: dict[int, GBuffer] = {}
    view = (camera, renderer.width, renderer.height)  # what the truth's buffers depend on

    def buffers(mesh: GpuMesh) -> GBuffer:  # a mesh's reference buffers, drawn once and only for a group that reads them
        if id(mesh) not in drawn:
            draw = functools.partial(renderer.gbuffer, mesh, camera)
            cached = mesh is truth_gpu and truth_cache is not None
            drawn[id(mesh)] = truth_cache.get_or_make(("buffers", *view), draw) if cached else draw()
        return drawn[id(mesh)]

    truth_lines: Future | None = None
    shading = None
    if {"edges", "shading"} & set(metrics):
        with clock("truth buffers (GL + readback)"):
            truth = buffers(truth_gpu)
    lines_key = ("lines", *view, style.crease_angle)
    known = truth_cache.get(lines_key) if truth_cache is not None else None
    if "edges" in metrics and known is None:
        truth_lines = pool.submit(_line_truth, truth, truth_gpu.mesh, camera, style, renderer.height, clock)
    if "shading" in metrics:
        with clock("shading: reference render (GL + readback)"):
            same = image_is_render and truth_gpu is gpu
            reference = image if same else renderer.render(truth_gpu, style, camera, light)
        shading = pool.submit(_shading, image, reference, truth.mask, buffers(gpu), clock)
    if "leak" in metrics:
        with clock("leak: front-only render (GL + readback)"):
            same = image_is_render and not style.shows_through
            front = image if same else renderer.render(gpu, style, camera, light, front_only=True)
        own_mask = buffers(gpu).mask
    row: dict[str, float] = {}
    if {"strokes", "edges"} & set(metrics):
        # Edges are judged on the edges alone: the same style with listing 1's white interior,
        # so dark shading is not mistaken for drawn lines.
        with clock("lines-only render (GL + readback)"):
            lines_only = renderer.render(gpu, style.updated(interior=False), camera, light)
        with clock("ink density of the lines"):
            density, _ = ev.ink_density(lines_only)
    if "strokes" in metrics:
        with clock("strokes: skeleton, counts"):
            row.update(ev.strokes(density, threshold=line_threshold))
    if "edges" in metrics:
        with clock("edges: drawn lines"):
            lines = ev.drawn_lines(density, threshold=line_threshold, mask=truth.mask)
        gt = known if known is not None else truth_lines.result()
        if known is None and truth_cache is not None:
            truth_cache.put(lines_key, gt)
        with clock("edges: accuracy, continuity"):
            row.update({f"edge_{k}": v for k, v in ev.edge_accuracy(lines, gt.lines, tolerance=tolerance_px).items()})
            row.update(ev.contour_continuity(lines, gt.contour, tolerance=tolerance_px))
    if shading is not None:
        row.update(shading.result())
    if "leak" in metrics:
        with clock("leak: difference"):
            row["back_face_leak"] = ev.back_face_leak(image, front, mask=own_mask)
    return row


def _line_truth(truth: GBuffer, mesh: Mesh, camera: Camera, style: Style, height: int, clock: _Clock) -> LineTruth:
    """The true contour and crease pixels of the truth mesh's reference buffers."""
    with clock("edges: line truth"):
        return image_lines(truth.face_id, truth.depth, mesh, camera, crease_angle=style.crease_angle,
                           pixel_angle=camera.pixel_angle(height))


def _shading(image: np.ndarray, reference: np.ndarray, truth_mask: np.ndarray, own: GBuffer,
             clock: _Clock) -> dict[str, float]:
    """The shading group: SSIM and PSNR against the reference render, faceting on the own buffers."""
    with clock("shading: SSIM, PSNR, faceting"):
        row = ev.shading_fidelity(image, reference, mask=truth_mask)
        row["faceting_index"] = ev.faceting_index(image, own.face_id, region=own.facing)
    return row


class _Clock:
    """Adds each named block's wall seconds to `timings` (nothing when it is None)."""

    def __init__(self, timings: dict[str, float] | None) -> None:
        self.timings = timings

    @contextmanager
    def __call__(self, name: str) -> Iterator[None]:
        start = time.perf_counter()
        yield
        if self.timings is not None:
            self.timings[name] = self.timings.get(name, 0.0) + time.perf_counter() - start
