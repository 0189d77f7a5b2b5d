"""Where cells run: in this process, in a pool of local processes, or on a Dask cluster.

Dask distributed, not Ray: a pure-Python wheel whose local cluster starts in about half a
second with spawned workers, runs unchanged against a real scheduler's address, and already
reschedules a task whose worker died. Every engine calls the same `run_cell`, so rows are the
same whichever runs them."""

from __future__ import annotations

import multiprocessing as mp
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from toolkit.errors import ToolkitError
from toolkit.experiment.cells import cell_result
from toolkit.experiment.config import Cell, Experiment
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

    @property
    def size(self) -> int:
        """Workers this engine starts (a joined cluster's own size is not known in advance)."""
        return len(self.egl_devices) or self.workers


def run_cells(engine: Engine, experiment: Experiment, cells: list[Cell]) -> Iterator[dict]:
    """Rows of `cells` as they finish, on `engine` (each row may carry a `thumbnail` array)."""
    if engine.kind == "dask":
        yield from _on_dask(engine, experiment, cells)
    elif engine.workers > 1 and len(cells) > 1:
        yield from _in_processes(experiment, cells, engine.workers)
    else:
        yield from (cell_result(experiment, cell) for cell in cells)


def _pool_job(args: tuple[Experiment, Cell]) -> dict:
    return cell_result(*args)


def _in_processes(experiment: Experiment, cells: list[Cell], workers: int) -> Iterator[dict]:
    """Rows from `workers` spawned processes, as they finish. A worker that dies (killed, out of
    memory) is one error naming its cell: rows finished before it are kept."""
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
        pending = {pool.submit(_pool_job, (experiment, cell)): cell for cell in cells}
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


# ---- Dask ------------------------------------------------------------------------------------

def dask_cell(experiment: Experiment, cell: Cell, meshes: dict[str, Any], profile: dict) -> dict:
    """A cluster task: install the inputs the client sent by content, then run the cell on this
    worker's GL thread (its EGL context, renderer and resident meshes persist between tasks)."""
    from toolkit.experiment.worker import install_inputs, on_gl_thread

    install_inputs(meshes, profile)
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


def cell_inputs(experiment: Experiment, cells: list[Cell]) -> tuple[dict[str, Any], dict]:
    """Every mesh the cells name (ground truth included), keyed by name, and the profile."""
    from toolkit.evaluation.references import load_profile
    from toolkit.mesh.catalog import get_mesh

    names = {c.mesh for c in cells} | {experiment.evaluation.ground_truth.get(c.mesh, c.mesh) for c in cells}
    return {n: get_mesh(n) for n in sorted(names)}, load_profile(experiment.evaluation.references or None)


def _on_dask(engine: Engine, experiment: Experiment, cells: list[Cell]) -> Iterator[dict]:
    """Rows from a Dask cluster. Meshes and the profile travel to workers once, by content hash
    (scattered under their hashes); a cell whose worker died is rescheduled by the scheduler
    and reported here; a cell that kills every worker it meets is one error."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    from toolkit.mesh.catalog import mesh_fingerprint

    if not cells:
        return
    meshes, profile = cell_inputs(experiment, cells)
    client, cluster = _connect(engine)
    try:
        sent = client.scatter({f"mesh-{mesh_fingerprint(n)}": m for n, m in meshes.items()}, broadcast=False)
        by_name = {n: sent[f"mesh-{mesh_fingerprint(n)}"] for n in meshes}
        [profile_future] = client.scatter([profile], broadcast=True)
        futures = {client.submit(dask_cell, experiment, cell, by_name, profile_future, key=f"cell-{cell.key}",
                                 pure=False): cell for cell in cells}
        for future in as_completed(futures):
            cell = futures[future]
            try:
                row = future.result()
            except KilledWorker:
                raise ToolkitError(f"cell {cell.key} ({cell.mesh}, {cell.part})",
                                   "killed every worker that ran it (crash or out of memory); finished cells "
                                   "are kept, run again to resume") from None
            lost = client.run_on_scheduler(_times_lost, key=future.key)
            if lost:
                print(f"sumie: warning: cell {cell.key} ({cell.mesh}, {cell.part}): its worker was lost mid-cell "
                      f"{lost} time(s); rescheduled on another worker", file=sys.stderr, flush=True)
                row = {**row, "_retries": lost}
            future.release()
            yield row
    finally:
        client.close()
        if cluster is not None:
            cluster.close()

