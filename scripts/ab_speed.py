"""Two code versions timed side by side: this checkout against a base commit, round by round
(base, head, head, base, ...) in fresh processes, so the VM's drift moves both alike.

Per round and version: start-up (`sumie render sphere-482`, faithful and ink, and the ink
preset on two large meshes, against a bare moderngl process), frame ms (`bench_meshes`,
1024x768) of faithful, full and ink on the bunny, bamboo and the 855k airplane, the metric total
of one 1024x768 bunny render, and the CPU parts (process CPU ms of the ink preset's stroke
geometry, of a frame's tone features, line truth and faceting index). Reported: each version's
medians and the median of the rounds' head/base ratios.

Usage: .venv/bin/python scripts/ab_speed.py BASE_COMMIT [--rounds 5] [--out results/performance/same_vm]
       [--parts-only]  (the CPU parts alone: the ink preset's stroke geometry, a frame's tone features,
                        line truth and faceting index)
       [--startup-only]  (start-up alone: each process STARTS times a round, their medians' ratios)
       [--host-only]  (frames at 64x48, where a frame costs its host work: uniforms, footprint,
                       draw calls; what sets the frame rate on a GPU)
       [--metrics-only]  (the metric total of one 1024x768 bunny render alone, wall and process CPU)
       [--run-only]  (a whole experiment, `sumie run experiments/scaling.toml`, into a fresh folder)
       [--frames-only]  (frames alone, at 1024x768 and 2048x1536, and full and ink x faithful)
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from performance import BARE, FULL, installed_env

ROOT = Path(__file__).resolve().parents[1]
MESHES = ("bunny", "bamboo", "cartoon-airplane-855k")
STARTS = 3  # processes of each kind per round with --startup-only
LARGE = ("sphere-58082", "cartoon-airplane-855k")  # above HULL_FROM vertices: start-up with their 3D hull


# Every timed process runs its version as that version's front-ends (the `sumie` command, a runner
# process) do: with the allocator policy they set, where the version has one (toolkit.allocator).
# Looked up in the version's own tree: the checkout's editable install would import a submodule
# the base tree lacks from the checkout instead.
FRONT_END = """from pathlib import Path
import toolkit
if (Path(toolkit.__file__).parent / "allocator.py").is_file():
    from toolkit.allocator import keep_freed_memory
    keep_freed_memory()
"""


def frames_code(meshes: tuple[str, ...], width: int, height: int, frames: int, warmup: int, label: str = "") -> str:
    """Code that prints the median frame ms of faithful, full and ink on `meshes` (bench_meshes),
    run inside each version's tree (its toolkit on the path): only APIs both versions have."""
    return FRONT_END + f"""import json
from toolkit.camera import Camera, Light
from toolkit.rendering.bench import bench_meshes
from toolkit.rendering.presets import preset_style
from toolkit.rendering.style import Style
out = {{}}
for name, style in (("faithful", Style()), ("full", Style(**{FULL!r})), ("ink", preset_style("ink"))):
    for row in bench_meshes({list(meshes)!r}, style, Camera(), Light(), {width}, {height}, frames={frames}, warmup={warmup}):
        out[f"{{row['mesh']}} {{name}}{label}"] = row["median_ms"]
print("RESULT " + json.dumps(out))"""


FRAMES = frames_code(MESHES, 1024, 768, frames=8, warmup=2)
# --frames-only: per mesh and size, the three styles' frames interleaved in one process, each
# frame's wall and process CPU time (performance.interleaved_frames; on this VM wall time moves
# with the host's load, CPU time less), medians of 7.
FRAME_SIZES = FRONT_END + f"""import json, sys
sys.path.insert(0, {str(Path(__file__).resolve().parent)!r})
from performance import interleaved_frames
out = {{}}
for (mesh, size, style), (wall, cpu) in interleaved_frames({list(MESHES)!r}, [(1024, 768), (2048, 1536)], frames=7).items():
    out[f"{{mesh}} {{style}} at {{size}}"] = wall
    out[f"{{mesh}} {{style}} at {{size}} CPU"] = cpu
print("RESULT " + json.dumps(out))"""
# Frames at 64x48 (median of 30): rasterising so few pixels costs little, so a frame's time is
# its host work (its Python, the footprint, the driver's per-draw cost), which on a GPU is what
# sets the frame rate (no GPU timing here: none was lent).
HOST = frames_code(("sphere-482", "bunny", "sphere-58082"), 64, 48, frames=30, warmup=3, label=" at 64x48")

# The CPU parts alone, in process CPU seconds (median of 9 calls): the ink preset's stroke
# geometry per mesh (and its edge graph's one build), a bunny frame's tone features, and the
# metric call's line truth and faceting index on three meshes, whose
# changes a frame's or the metric call's wall time (GL and the VM's noise) can hide.
PARTS = FRONT_END + f"""import json, statistics, time
import numpy as np
from toolkit.camera import Camera, Light
from toolkit.evaluation.references import describe_tone
from toolkit.mesh.catalog import get_mesh
from toolkit.rendering.gl import create_context
from toolkit.rendering.presets import preset_style
from toolkit.rendering.renderer import Renderer, SceneObject
from toolkit.rendering.style import Style
def cpu_ms(f):
    f()
    times = []
    for _ in range(9):
        start = time.process_time(); f(); times.append(time.process_time() - start)
    return statistics.median(times) * 1e3
renderer, ink, out = Renderer(create_context(), 1024, 768), preset_style("ink"), {{}}
for name in {list(MESHES)!r}:
    obj = SceneObject(renderer.upload(get_mesh(name)), ink, np.eye(4))
    start = time.process_time()
    obj.gpu.edge_graph  # built once per mesh, at its first ink frame
    out[f"{{name}} edge graph build CPU"] = (time.process_time() - start) * 1e3
    out[f"{{name}} ink strokes CPU"] = cpu_ms(lambda: renderer._stroke_vertices([obj], Camera(), Light(), ink))
bunny = renderer.upload(get_mesh("bunny"))
for label, style in (("faithful", Style()), ("ink", ink)):
    image = renderer.render(bunny, style, Camera())
    out[f"bunny {{label}} tone features CPU"] = cpu_ms(lambda: describe_tone(image))
from toolkit.evaluation import metrics as ev
from toolkit.evaluation.linetruth import image_lines
for name in ("bunny", "bamboo", "sphere-482"):  # the metric call's CPU steps of a 1024x768 view
    gpu, camera = renderer.upload(get_mesh(name)), Camera()
    truth = renderer.gbuffer(gpu, camera)
    out[f"{{name}} line truth CPU"] = cpu_ms(lambda: image_lines(truth.face_id, truth.depth, gpu.mesh, camera,
                                                               crease_angle=60.0, pixel_angle=camera.pixel_angle(768)))
    image = renderer.render(gpu, Style(), camera)
    out[f"{{name}} faceting CPU"] = cpu_ms(lambda: ev.faceting_index(image, truth.face_id, region=truth.facing))
print("RESULT " + json.dumps(out))"""
METRICS = FRONT_END + f"""import json, sys
sys.path.insert(0, {str(Path(__file__).resolve().parent)!r})
from performance import CPU, metric_timings, metric_total
steps = metric_timings(repeats=7)
print("RESULT " + json.dumps({{"metrics total": metric_total(steps), "metrics process CPU": steps[CPU]}}))"""


def wall(cmd: list[str], tree: Path) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, cwd=tree, env=installed_env(tree))
    return time.perf_counter() - start


def result(code: str, tree: Path) -> dict[str, float]:
    proc = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True, cwd=tree,
                          env=installed_env(tree))
    return json.loads(next(x for x in proc.stdout.splitlines() if x.startswith("RESULT ")).split(" ", 1)[1])


def startup(tree: Path, tmp: str, starts: int) -> dict[str, float]:
    """`sumie render sphere-482` (faithful, ink) and the ink preset's render of the two large
    meshes (LARGE: their 3D hulls) as ratios to a bare moderngl process; each process run
    `starts` times, interleaved, their medians compared."""
    def render(mesh: str, preset: str) -> list[str]:
        return [sys.executable, "-m", "toolkit", "render", mesh, "-o", f"{tmp}/x.png", "--preset", preset]

    commands = {"bare": [sys.executable, "-c", BARE], "faithful": render("sphere-482", "faithful"),
                "ink": render("sphere-482", "ink"), **{f"ink {mesh}": render(mesh, "ink") for mesh in LARGE}}
    times: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(starts):
        for name, cmd in commands.items():
            times[name].append(wall(cmd, tree))
    bare = statistics.median(times["bare"])
    return {f"start-up {name} x bare": statistics.median(times[name]) / bare for name in commands if name != "bare"}


RUN = "experiments/scaling.toml"  # --run-only: 24 cells of 3 meshes x 8 wobble values, every metric group


def experiment_run(tree: Path, tmp: str) -> dict[str, float]:
    """Wall seconds of `sumie run RUN` into a fresh folder (the cells' preprocessing cache kept)."""
    out = tempfile.mkdtemp(dir=tmp)
    return {"scaling experiment s": wall([sys.executable, "-m", "toolkit", "run", RUN, "--out", out], tree)}


def one_round(tree: Path, tmp: str, only: str | None = None) -> dict[str, float]:
    """Every measurement of one version once (start-up as a ratio to a bare process run beside it);
    `only`: "parts" (the CPU parts), "startup" (start-up, STARTS times), "host" (frames at
    64x48), "metrics" (the metric total), "run" (a whole experiment) or "frames" (frames at
    two sizes) alone."""
    if only == "startup":
        return startup(tree, tmp, STARTS)
    if only == "host":
        return {f"{k} ms": v for k, v in result(HOST, tree).items()}
    if only == "metrics":
        return {f"{k} ms": v for k, v in result(METRICS, tree).items()}
    if only == "run":
        return experiment_run(tree, tmp)
    if only == "frames":
        return frame_ratios(result(FRAME_SIZES, tree))
    parts = {f"{k} ms": v for k, v in result(PARTS, tree).items()}
    if only == "parts":
        return parts
    row = {**startup(tree, tmp, 1), **frame_ratios(result(FRAMES, tree))}
    row.update({f"{k} ms": v for k, v in result(METRICS, tree).items()})
    return {**row, **parts}


def frame_ratios(frames: dict[str, float]) -> dict[str, float]:
    """Frame ms by "mesh style[ at size][ CPU]" as measures, with full and ink x faithful of each."""
    row = {f"{k} ms": v for k, v in frames.items()}
    for key, ms in frames.items():
        mesh, style, *rest = key.split(" ", 2)
        if style != "faithful":
            row[f"{mesh} {style} x faithful{' ' + rest[0] if rest else ''}"] = ms / frames[" ".join([mesh, "faithful", *rest])]
    return row


def head_commit() -> str:
    """This checkout's HEAD, short, with "-dirty" where the timed tree has uncommitted changes."""
    def git(*args: str) -> str:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()

    dirty = git("status", "--porcelain", "--", "toolkit", "shaders", "scripts")
    return git("rev-parse", "--short=7", "HEAD") + ("-dirty" if dirty else "")


@contextmanager
def base_worktree(base: str, tmp: str) -> Iterator[Path]:
    """A detached git worktree of commit `base` under `tmp`, removed afterwards."""
    tree = Path(tmp) / "base"
    subprocess.run(["git", "worktree", "add", "--detach", str(tree), base], cwd=ROOT, check=True, capture_output=True)
    try:
        yield tree
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT, check=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "performance" / "same_vm")
    only = parser.add_mutually_exclusive_group()
    only.add_argument("--parts-only", action="store_const", const="parts", dest="only",
                      help="only the CPU parts (stroke geometry, tone features, line truth, faceting)")
    only.add_argument("--startup-only", action="store_const", const="startup", dest="only",
                      help=f"only start-up, each process {STARTS} times a round")
    only.add_argument("--host-only", action="store_const", const="host", dest="only",
                      help="only frames at 64x48: a frame's host work")
    only.add_argument("--run-only", action="store_const", const="run", dest="only",
                      help=f"only a whole experiment, sumie run {RUN}")
    only.add_argument("--frames-only", action="store_const", const="frames", dest="only",
                      help="only frames, at 1024x768 and 2048x1536, with their ratios to faithful")
    only.add_argument("--metrics-only", action="store_const", const="metrics", dest="only",
                      help="only the metric total of one 1024x768 bunny render (wall, process CPU)")
    args = parser.parse_args()
    head = head_commit()
    with tempfile.TemporaryDirectory() as tmp, base_worktree(args.base, tmp) as base_tree:
        trees = {"base": base_tree, "head": ROOT}
        for tree in trees.values():  # caches and bytecode first
            one_round(tree, tmp, args.only)
        rounds = {"base": [], "head": []}
        for i in range(args.rounds):  # base first in even rounds, head first in odd: drift within a round cancels
            for name, tree in list(trees.items())[::1 if i % 2 == 0 else -1]:
                rounds[name].append(one_round(tree, tmp, args.only))
    keys = list(rounds["head"][0])
    rows = [{"measure": k, "base": statistics.median(r[k] for r in rounds["base"]),
             "head": statistics.median(r[k] for r in rounds["head"]),
             "head / base (median of rounds)": statistics.median(h[k] / b[k] for h, b in zip(rounds["head"],
                                                                                          rounds["base"]))}
            for k in keys]
    args.out.mkdir(parents=True, exist_ok=True)
    stem = args.out / f"ab_{args.base[:7]}_{head}{'_' + args.only if args.only else ''}"
    stem.with_suffix(".json").write_text(json.dumps({"base": args.base, "head": head, "rounds": rounds}, indent=1))
    lines = [f"# {head} against {args.base[:7]}, {args.rounds} interleaved rounds "
             f"(`.venv/bin/python scripts/ab_speed.py {args.base[:7]} --rounds {args.rounds}"
             f"{' --' + args.only + '-only' if args.only else ''}`)", "",
             "| measure | base | head | head / base (median of rounds) |", "|---|---:|---:|---:|"]
    lines += [f"| {r['measure']} | {r['base']:.2f} | {r['head']:.2f} | {r['head / base (median of rounds)']:.3f} |"
              for r in rows]
    stem.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print(stem.with_suffix(".md"))


if __name__ == "__main__":
    main()
