"""Where cells run: in this process, in a pool of local processes, or on a Dask cluster.

Dask distributed, not Ray: a pure-Python wheel whose local cluster starts in about half a
second with spawned workers, runs unchanged against a real scheduler's address, and already
reschedules a task whose worker died. Every engine calls the same `cell_result`, so rows are
the same whichever runs them."""

from __future__ import annotations

import multiprocessing as mp
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Protocol

from toolkit.errors import ToolkitError
from toolkit.experiment.cells import cell_result
from toolkit.experiment.config import Cell, Experiment
from toolkit.experiment.worker import evaluation_profile, install_inputs, profile_for
from toolkit.rendering.gl import EGL_DEVICE_ENV

ENGINES = ("local", "dask")


@dataclass(frozen=True)
class Engine:
    """How to run cells: `kind` local or dask, `workers` processes (a local cluster's size),
    `address` of a running Dask scheduler to join, `egl_devices` one local worker per device."""

    kind: str = "local"
    workers: int = 1
    address: str | None = None
    egl_devices: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in ENGINES:
            raise ToolkitError("--engine", f"unknown engine {self.kind!r} (known: {', '.join(ENGINES)})")
        if self.kind == "local" and (self.address or self.egl_devices):
            raise ToolkitError("--engine local", "--address and --egl-devices need --engine dask")
        if self.address:
            _check_address(self.address)

    @property
    def size(self) -> int:
        """Workers this engine starts (a joined cluster's own size is not known in advance)."""
        return len(self.egl_devices) or self.workers


def _check_address(address: str) -> None:
    """A scheduler address Dask can parse and resolve, checked before a run writes anything
    (`--address nonsense` was a ValueError traceback after the output folder was made)."""
    from distributed.comm import resolve_address

    try:
        resolve_address(address)
    except (ValueError, OSError) as exc:  # a missing port or unknown scheme; a host no resolver knows
        raise ToolkitError(f"--address {address}", f"not a Dask scheduler address ({exc})") from None


class Session(Protocol):
    """An open engine: `rows(cells)` yields their rows as they finish (each may carry a
    `thumbnail` array), as often as asked; workers, contexts and sent inputs persist between
    calls. `size` is how many cells run at once; `close` stops the workers it started."""

    size: int

    def rows(self, cells: list[Cell]) -> Iterator[dict]: ...

    def gl_renderers(self) -> list[str]: ...

    def close(self) -> None: ...


class InProcess:
    """Cells one after another in this process (its own GL context)."""

    size = 1

    def __init__(self, experiment: Experiment) -> None:
        self.experiment = experiment
        profile_for(experiment)  # read once, for every cell: a bad target painting fails here, before any

    def rows(self, cells: list[Cell]) -> Iterator[dict]:
        return (cell_result(self.experiment, cell) for cell in cells)

    def gl_renderers(self) -> list[str]:
        return _renderer_of_this_process()

    def close(self) -> None:
        """Nothing to stop: the context stays for the next run in this process."""


@contextmanager
def open_engine(engine: Engine, experiment: Experiment) -> Iterator[Session]:
    """A session on `engine` for cells of `experiment`, closed (workers stopped) on exit."""
    if engine.kind == "dask":
        session: Session = DaskSession(engine, experiment)
    elif engine.workers > 1:
        session = ProcessPool(experiment, engine.workers)
    else:
        session = InProcess(experiment)
    try:
        yield session
    finally:
        session.close()


def _renderer_of_this_process() -> list[str]:
    """The GL renderer string of this process's worker context, [] before it rendered a cell."""
    from toolkit.experiment.worker import _WORKER

    return [_WORKER["info"]["GL_RENDERER"]] if "info" in _WORKER else []


class ProcessPool:
    """Spawned local processes. A worker that dies (killed, out of memory) is one error naming
    its cell: rows finished before it are kept."""

    def __init__(self, experiment: Experiment, workers: int) -> None:
        from concurrent.futures import ProcessPoolExecutor

        self.experiment, self.size = experiment, workers
        # The profile made here, once, as a cluster's client sends it: not by every worker (and a bad
        # target painting fails here, before any cell).
        self.pool = ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=install_inputs,
                                        initargs=({}, evaluation_profile(experiment), experiment))

    def rows(self, cells: list[Cell]) -> Iterator[dict]:
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        pending = {self.pool.submit(cell_result, self.experiment, cell): cell for cell in cells}
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                cell = pending.pop(future)
                try:
                    yield future.result()
                except BrokenProcessPool:
                    for other in pending:
                        other.cancel()
                    raise ToolkitError(f"cell {cell.key} ({cell.mesh}, {cell.part})",
                                       "a worker process died (killed or out of memory); finished cells are "
                                       "kept, run again to resume") from None

    def gl_renderers(self) -> list[str]:
        """Not asked of the pool's processes: they share this machine's driver, which the
        manifest's `gl` already names."""
        return []

    def close(self) -> None:
        self.pool.shutdown(cancel_futures=True)


# ---- Dask ------------------------------------------------------------------------------------

def dask_cell(experiment: Experiment, cell: Cell, inputs: dict[str, Any], profile: dict) -> dict:
    """A cluster task: install the inputs the client sent by content, then run the cell on this
    worker's GL thread (its EGL context, renderer and resident meshes persist between tasks)."""
    from toolkit.experiment.worker import install_inputs, on_gl_thread

    install_inputs(inputs, profile, experiment)
    return on_gl_thread(cell_result, experiment, cell)


def _times_lost(dask_scheduler, key: str) -> int:
    """On the scheduler: how many workers died while running this task (it was rescheduled)."""
    task = dask_scheduler.tasks.get(key)
    return int(task.suspicious) if task is not None else 0


def _cluster(engine: Engine):
    """A local cluster of spawned single-threaded workers, one per EGL device when given."""
    import dask
    from distributed import Nanny, Scheduler, SpecCluster

    dask.config.set({"distributed.worker.multiprocessing-method": "spawn",  # never fork a GL process
                     "distributed.scheduler.worker-saturation": 1.0,  # a cell per worker thread, the rest queued
                     "logging.distributed": "error"})
    devices: list[int | None] = list(engine.egl_devices) or [None] * engine.workers
    workers = {f"sumie-{i}": {"cls": Nanny, "options": {
        "nthreads": 1, "host": "127.0.0.1", "silence_logs": 40,
        "env": {EGL_DEVICE_ENV: str(d)} if d is not None else {}}} for i, d in enumerate(devices)}
    scheduler = {"cls": Scheduler, "options": {"host": "127.0.0.1", "dashboard_address": None}}
    return SpecCluster(workers=workers, scheduler=scheduler, silence_logs=40)


def _connect(engine: Engine):
    """(client, cluster or None): joined to `address`, or to a new local cluster."""
    from distributed import Client

    if engine.address:
        try:
            return Client(engine.address, timeout=10), None
        except (OSError, TimeoutError) as exc:
            raise ToolkitError(f"--address {engine.address}", f"cannot reach a Dask scheduler ({exc})") from None
    cluster = _cluster(engine)
    return Client(cluster), cluster


class DaskSession:
    """Cells on a Dask cluster. Meshes (ground truth included) and the profile travel to workers
    once, scattered under their content hashes; a cell whose worker died is rescheduled by the
    scheduler and reported here; a cell that kills every worker it meets is one error."""

    def __init__(self, engine: Engine, experiment: Experiment) -> None:
        self.experiment = experiment
        self.client, self.cluster = _connect(engine)
        self.size = len(self.client.scheduler_info()["workers"]) or 1
        [self.profile] = self.client.scatter([evaluation_profile(experiment)], broadcast=True)
        self.inputs: dict[str, Any] = {}  # name -> future of its mesh or scene table, under its content hash

    def _send(self, cells: list[Cell]) -> dict[str, Any]:
        """Futures of every input the cells need, by the name cells use: meshes (ground truth and
        a scene's objects included) under their fingerprints, scene files as their tables."""
        from toolkit.experiment.config import scene_meshes, subject_fingerprint
        from toolkit.experiment.worker import scene_table, source_mesh
        from toolkit.rendering.scene import is_scene

        ground = self.experiment.evaluation.ground_truth
        names = {c.mesh for c in cells} | {ground.get(c.mesh, c.mesh) for c in cells}
        names |= {m for n in names if is_scene(n) for m in scene_meshes(n)}
        new = {}
        for name in sorted(names - set(self.inputs)):
            data = scene_table(name) if is_scene(name) else source_mesh(name)
            new[f"{'scene' if is_scene(name) else 'mesh'}-{subject_fingerprint(name)}"] = (name, data)
        if new:
            sent = self.client.scatter({key: data for key, (_, data) in new.items()})
            self.inputs.update({name: sent[key] for key, (name, _) in new.items()})
        return dict(self.inputs)

    def rows(self, cells: list[Cell]) -> Iterator[dict]:
        from distributed import as_completed
        from distributed.scheduler import KilledWorker

        inputs = self._send(cells)
        futures = {self.client.submit(dask_cell, self.experiment, cell, inputs, self.profile, key=f"cell-{cell.key}",
                                      pure=False): cell for cell in cells}
        for future in as_completed(futures):
            cell = futures[future]
            try:
                row = future.result()
            except KilledWorker:
                raise ToolkitError(f"cell {cell.key} ({cell.mesh}, {cell.part})",
                                   "killed every worker that ran it (crash or out of memory); finished cells "
                                   "are kept, run again to resume") from None
            lost = self.client.run_on_scheduler(_times_lost, key=future.key)
            if lost:
                print(f"sumie: warning: cell {cell.key} ({cell.mesh}, {cell.part}): its worker was lost mid-cell "
                      f"{lost} time(s); rescheduled on another worker", file=sys.stderr, flush=True)
                row = {**row, "_retries": lost}
            future.release()
            yield row

    def gl_renderers(self) -> list[str]:
        """The GL renderer of every worker that ran a cell (for the manifest: which GPUs)."""
        return sorted({r for rs in self.client.run(_renderer_of_this_process).values() for r in rs})

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()
