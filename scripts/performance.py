"""The performance experiment, one run -> results/performance/: the ratio table against a
single-pass moderngl renderer and PyVista (interleaved), the per-pass breakdown, the
resolution sweep, the metric timing table and start-up; the remeshing table comes from
scripts/remesh_bench.py (run it first: this README quotes its remeshing.md).

Usage: .venv/bin/python scripts/performance.py [--repeats 2] [--out results/performance]
Peers need their own venv (../shared/peers/README.md): .peers-venv/bin/python.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PEERS = ROOT.parent / "shared" / "peers"
PEER_PYTHON = ROOT / ".peers-venv" / "bin" / "python"
FULL = {"depth_prepass": True, "screen_edges": True, "bleed": 2.0, "granulation": 0.5}
LINES = {"depth_prepass": True, "screen_edges": True}
ISSUE_RATIOS = {"toolkit faithful": 1.26, "toolkit lines": 5.0, "toolkit full": 7.4, "PyVista silhouette + toon": 6.9,
                "Blender 5.0 Cycles 4 spp + Freestyle": 67.5}  # the performance issue's table, x proto


def toolkit_frame_ms(renderer, gpu, style) -> float:
    """Median of 5 frames with readback, the camera turned 2..10 degrees (the peers' protocol)."""
    from toolkit.camera import Camera

    renderer.render(gpu, style, Camera())
    times = []
    for yaw in (2.0, 4.0, 6.0, 8.0, 10.0):
        start = time.perf_counter()
        renderer.render(gpu, style, Camera(yaw=Camera().yaw + yaw))
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times)


def peer_frame_ms(script: str, *args: str) -> float:
    """A peer's median frame ms (its RESULT line); the peers' venv is required (a ratio table
    without its baseline would be no table: the first run on a fresh checkout lost it silently)."""
    if not PEER_PYTHON.is_file():
        raise SystemExit(f"performance: {PEER_PYTHON} missing: make the peers' venv as {PEERS / 'README.md'} says")
    with tempfile.TemporaryDirectory() as tmp:
        for folder in ("out", "work"):  # where the peer scripts save their images
            (Path(tmp) / folder).mkdir()
        proc = subprocess.run([str(PEER_PYTHON), str(PEERS / script), *args], cwd=tmp, capture_output=True, text=True,
                              check=True)
    line = next(x for x in proc.stdout.splitlines() if x.startswith("RESULT"))
    return json.loads(line.split(" ", 1)[1])["median5_s"] * 1e3


def ratio_table(repeats: int) -> list[dict]:
    """Bunny, 1024x768, interleaved A B A B: every renderer's median ms and its ratio to proto."""
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.gl import create_context
    from toolkit.rendering.presets import preset_style
    from toolkit.rendering.renderer import Renderer
    from toolkit.rendering.style import Style

    renderer = Renderer(create_context(), 1024, 768)
    gpu = renderer.upload(get_mesh("bunny"))
    runs: dict[str, list[float]] = {}
    for _ in range(repeats):
        for name, measure in (("proto (one moderngl pass)", lambda: peer_frame_ms("render_proto.py", "bunny")),
                              ("toolkit faithful", lambda: toolkit_frame_ms(renderer, gpu, Style())),
                              ("toolkit lines", lambda: toolkit_frame_ms(renderer, gpu, Style(**LINES))),
                              ("toolkit full", lambda: toolkit_frame_ms(renderer, gpu, Style(**FULL))),
                              ("toolkit ink preset", lambda: toolkit_frame_ms(renderer, gpu, preset_style("ink"))),
                              ("PyVista silhouette + toon",
                               lambda: peer_frame_ms("render_pyvista.py", "bunny", "none"))):
            runs.setdefault(name, []).append(measure())
    proto = statistics.median(runs["proto (one moderngl pass)"])
    return [{"renderer": name, "median_ms": statistics.median(v), "runs_ms": " ".join(f"{x:.1f}" for x in v),
             "x_proto": statistics.median(v) / proto, "x_proto_issue": ISSUE_RATIOS.get(name)}
            for name, v in runs.items()]


def pass_table(meshes: list[str]) -> list[dict]:
    """`sumie bench --passes` of the full pipeline and of the ink preset at 1024x768 (the same view)."""
    from toolkit.camera import Camera, Light
    from toolkit.rendering.bench import bench_meshes
    from toolkit.rendering.presets import preset_style
    from toolkit.rendering.style import Style

    rows = []
    for name, style in (("full", Style(**FULL)), ("ink", preset_style("ink"))):
        rows += [{**row, "style": name} for row in bench_meshes(meshes, style, Camera(), Light(), 1024, 768, frames=10,
                                                              warmup=2, passes=True)]
    return rows


def interleaved_frames(meshes: list[str], sizes: list[tuple[int, int]], *, frames: int = 10,
                       warmup: int = 2) -> dict[tuple[str, str, str], tuple[float, float]]:
    """Median wall and process CPU ms (llvmpipe's threads included) of the faithful, full and ink
    frames (draw + finish) by (mesh, "WxH", style): the three styles' frames interleaved
    (faithful, full, ink, faithful, ...), `frames` after `warmup`, so the VM's drift moves the
    three alike (one style's frames after another's moved a ratio by up to 1 between runs). Only
    APIs every version since 934dd61 has: ab_speed.py runs it in a base tree too."""
    from toolkit.camera import Camera, Light
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.gl import create_context
    from toolkit.rendering.presets import preset_style
    from toolkit.rendering.renderer import Renderer
    from toolkit.rendering.style import Style

    styles = {"faithful": Style(), "full": Style(**FULL), "ink": preset_style("ink")}
    ctx, out = create_context(), {}
    for w, h in sizes:
        renderer = Renderer(ctx, w, h)
        for name in meshes:
            gpu = renderer.upload(get_mesh(name))
            times: dict[str, tuple[list[float], list[float]]] = {k: ([], []) for k in styles}
            for frame in range(warmup + frames):
                for k, style in styles.items():
                    start, cpu = time.perf_counter(), time.process_time()
                    renderer.draw(gpu, style, Camera(), Light())
                    renderer.finish()
                    if frame >= warmup:
                        times[k][0].append((time.perf_counter() - start) * 1e3)
                        times[k][1].append((time.process_time() - cpu) * 1e3)
            for k, (walls, cpus) in times.items():
                out[name, f"{w}x{h}", k] = (statistics.median(walls), statistics.median(cpus))
            gpu.release()
        renderer.release()
    return out


def resolution_sweep(meshes: list[str], sizes: list[tuple[int, int]]) -> list[dict]:
    """Faithful, full and ink frame ms per mesh and size (`interleaved_frames`), and the ratios to faithful."""
    ms = {key: wall for key, (wall, _) in interleaved_frames(meshes, sizes).items()}
    rows = []
    for w, h in sizes:
        for name in meshes:
            size = f"{w}x{h}"
            faithful, full, ink = (ms[name, size, k] for k in ("faithful", "full", "ink"))
            rows.append({"mesh": name, "size": size, "faithful_ms": faithful, "full_ms": full,
                         "full_x_faithful": full / faithful, "ink_ms": ink, "ink_x_faithful": ink / faithful})
    return rows


def metric_timings(rendered: str = "bunny", truth: str = "bunny", repeats: int = 3) -> dict[str, float]:
    """measure_render's steps on one 1024x768 render of `rendered` (default style) judged
    against `truth`, median of `repeats`. The same mesh: the image is its own shading reference;
    another (a preprocessed cell) draws the truth too."""
    from toolkit.camera import Camera, Light
    from toolkit.evaluation.measure import measure_render
    from toolkit.evaluation.references import load_profile
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.gl import create_context
    from toolkit.rendering.renderer import Renderer
    from toolkit.rendering.style import Style

    renderer = Renderer(create_context(), 1024, 768)
    gpu, profile = renderer.upload(get_mesh(rendered)), load_profile(None)
    truth_gpu = gpu if truth == rendered else renderer.upload(get_mesh(truth))
    image = renderer.render(gpu, Style(), Camera())
    measure_render(renderer, gpu, truth_gpu, image, Style(), Camera(), Light(), profile=profile)  # caches warm
    runs = []
    for _ in range(repeats):
        timings: dict[str, float] = {}
        start, cpu = time.perf_counter(), time.process_time()
        measure_render(renderer, gpu, truth_gpu, image, Style(), Camera(), Light(), profile=profile, timings=timings)
        timings[WALL], timings[CPU] = time.perf_counter() - start, time.process_time() - cpu
        runs.append(timings)
    return {k: statistics.median(r[k] for r in runs) * 1e3 for k in runs[0]}


WALL = "wall (the tone step runs beside the others)"  # metric_timings' key of one call's wall time
# ... and of its process CPU time, every thread's (llvmpipe's too): steadier than wall on a noisy VM
CPU = "process CPU, all threads"


def metric_total(steps: dict[str, float]) -> float:
    """One call's wall ms where recorded (the steps overlap), else the sum of the steps (older runs)."""
    return steps[WALL] if WALL in steps else sum(steps.values())


def preprocess_reports(mesh: str = "cartoon-airplane-855k") -> dict[str, float]:
    """`lowpoly-fix` on `mesh` without the cache: its steps' seconds and what the reports added."""
    from toolkit.mesh.catalog import get_mesh
    from toolkit.preprocessing.recipes import recipe_steps, run_steps

    m = get_mesh(mesh)
    start = time.perf_counter()
    _, reports = run_steps(m, recipe_steps("lowpoly-fix"), use_cache=False)
    total = time.perf_counter() - start
    steps = {r.op: r.seconds for r in reports}
    return {"mesh": mesh, "faces": m.face_count, "total_s": total, "steps_s": sum(steps.values()),
            "reports_s": total - sum(steps.values()), **{f"{k}_s": v for k, v in steps.items()}}


BARE = """import moderngl, numpy
ctx = moderngl.create_context(standalone=True, backend="egl")
fbo = ctx.simple_framebuffer((1024, 768)); fbo.use(); ctx.clear(1, 1, 1, 1); fbo.read()"""


def installed_env(toolkit_tree: Path | None = None) -> dict[str, str]:
    """The environment a process starts in as an installed package would: bytecode cached (pip
    compiles it at install; a PYTHONDONTWRITEBYTECODE environment made every start recompile the
    checkout, +35 ms); with `toolkit_tree`, that tree's toolkit first on the path."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    if toolkit_tree is not None:
        env["PYTHONPATH"] = str(toolkit_tree)
    return env


def startup(repeats: int) -> dict[str, float]:
    """Wall seconds of `sumie render sphere-482` against a bare moderngl process (medians)."""
    env = installed_env()

    def wall(cmd: list[str]) -> float:
        start = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, env=env)
        return time.perf_counter() - start

    with tempfile.TemporaryDirectory() as tmp:
        wall([sys.executable, "-m", "toolkit", "render", "sphere-482", "-o", f"{tmp}/x.png"])  # writes the bytecode
        sumie, ink, bare = [], [], []
        for _ in range(repeats):  # interleaved; the faithful preset is the number earlier rounds reported
            sumie.append(wall([sys.executable, "-m", "toolkit", "render", "sphere-482", "-o", f"{tmp}/x.png",
                               "--preset", "faithful"]))
            ink.append(wall([sys.executable, "-m", "toolkit", "render", "sphere-482", "-o", f"{tmp}/x.png"]))
            bare.append(wall([sys.executable, "-c", BARE]))
        frames = {preset: warm_frame_s(preset, tmp, env) for preset in ("faithful", "ink")}
    bare_s = statistics.median(bare)
    # Paired: each round's ratio, then their median (the VM's load drifts by 30% between rounds,
    # and moves all three processes of a round together).
    return {"sumie_render_s": statistics.median(sumie), "sumie_render_ink_s": statistics.median(ink),
            "frame_faithful_s": frames["faithful"], "frame_ink_s": frames["ink"],
            "floor_ratio": (bare_s + frames["faithful"]) / bare_s, "floor_ratio_ink": (bare_s + frames["ink"]) / bare_s,
            "bare_moderngl_s": bare_s, "ratio": statistics.median(sumie) / bare_s,
            "ratio_ink": statistics.median(ink) / bare_s,
            "ratio_paired": statistics.median(s / b for s, b in zip(sumie, bare)),
            "ratio_ink_paired": statistics.median(i / b for i, b in zip(ink, bare)), "rounds": repeats}


def warm_frame_s(preset: str, tmp: str, env: dict[str, str]) -> float:
    """Median seconds of a warm frame of the start-up's render (`sumie bench sphere-482`, draw +
    finish, no readback): work every start does beyond a bare process whatever its start costs,
    so (bare + frame) / bare bounds the start-up ratio from below."""
    record = Path(tmp) / f"frame_{preset}.json"
    subprocess.run([sys.executable, "-m", "toolkit", "bench", "sphere-482", "--preset", preset, "--frames", "20",
                    "--record", str(record)], check=True, capture_output=True, env=env)
    return json.loads(record.read_text())[0]["median_ms"] / 1e3


def cpu_model() -> str:
    """The CPU's model name (runs on different VMs are not comparable in absolute times)."""
    info = Path("/proc/cpuinfo")
    lines = info.read_text().splitlines() if info.is_file() else []
    return next((x.split(":", 1)[1].strip() for x in lines if x.startswith("model name")), platform.processor())


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--out", default="results/performance")
    args = parser.parse_args()
    from toolkit.allocator import keep_freed_memory

    keep_freed_memory()  # as the sumie command does: the in-process steps below run as `sumie run` would
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meshes = ["bunny", "bamboo", "cartoon-airplane-855k"]
    data = {"ratios": ratio_table(args.repeats), "passes": pass_table(meshes),
            "resolution": resolution_sweep(meshes, [(512, 384), (1024, 768), (2048, 1536)]),
            "metrics_ms": metric_timings(), "metrics_preprocessed_ms": metric_timings("bunny-2503", "bunny"),
            "startup": startup(11), "preprocess": preprocess_reports(),
            "cpus": os.cpu_count(), "cpu": cpu_model()}
    previous = out / "performance.json"  # the last committed run: its numbers go beside the new ones
    old = json.loads(previous.read_text()) if previous.is_file() else {}
    data["previous"] = {k: v for k, v in old.items() if k != "previous"} or None
    from toolkit.files import write_text_atomic

    write_text_atomic(out / "performance.json", json.dumps(data, indent=1, default=str))
    write_text_atomic(out / "tables.md", tables(data, args))
    print(out / "tables.md")


def tables(data: dict, args: argparse.Namespace) -> str:
    """The run's tables as Markdown (results/README quotes them)."""
    from toolkit.report.tables import markdown_table

    def fmt(rows: list[dict], keys: list[str]) -> str:
        shown = [{k: (f"{r[k]:.2f}" if isinstance(r.get(k), float) else ("" if r.get(k) is None else r[k])) for k in keys}
                 for r in rows]
        return markdown_table(shown, keys)

    old = data.get("previous") or {}
    old_ratio = {r["renderer"]: r["x_proto"] for r in old.get("ratios", [])}
    ratios = [{**r, "x_proto_previous": old_ratio.get(r["renderer"])} for r in data["ratios"]]
    passes = []
    for row in data["passes"]:
        total = sum(row["passes"].values())
        passes += [{"mesh": row["mesh"], "style": row.get("style", "full"), "pass": name, "ms": ms,
                    "share": f"{100 * ms / total:.1f}%"} for name, ms in row["passes"].items()]
    old_metrics = old.get("metrics_ms", {})
    other = data.get("metrics_preprocessed_ms", {})
    metrics = [{"step": k, "ms": v, "preprocessed_ms": other.get(k), "previous_ms": old_metrics.get(k)}
               for k, v in data["metrics_ms"].items() if k not in (WALL, CPU)]
    metrics.append({"step": "total (wall)", "ms": metric_total(data["metrics_ms"]),
                    "preprocessed_ms": metric_total(other) if other else None,
                    "previous_ms": metric_total(old_metrics) if old_metrics else None})
    metrics.append({"step": f"{CPU} (not a step)", "ms": data["metrics_ms"].get(CPU),
                    "preprocessed_ms": other.get(CPU), "previous_ms": old_metrics.get(CPU)})
    p = data["preprocess"]
    s = data["startup"]
    return "\n".join([
        f"# Performance tables (`.venv/bin/python scripts/performance.py --repeats {args.repeats}`)", "",
        f"Machine: {data['cpus']} CPU cores ({data.get('cpu', 'model not recorded')}), llvmpipe; ratios measured "
        "side by side in this run; the previous run's columns come from its own machine "
        f"({old.get('cpu', 'model not recorded')}).", "",
        "## Ratio table: bunny, 1024x768, median of 5 frames with readback (peers' protocol), interleaved", "",
        fmt(ratios, ["renderer", "median_ms", "x_proto", "x_proto_previous", "x_proto_issue", "runs_ms"]), "",
        "`x_proto_issue`: the performance issue's measurement; `x_proto_previous`: the run this one replaced.", "",
        "## Per pass, 1024x768 (`sumie bench MESH --passes`, the full style and the ink preset, same view)", "",
        fmt(passes, ["mesh", "style", "pass", "ms", "share"]), "",
        f"Method: {data['passes'][0]['pass_method']}.", "",
        "## Resolution sweep: draw + finish, the three styles' frames interleaved, median of 10 frames", "",
        fmt(data["resolution"], ["mesh", "size", "faithful_ms", "full_ms", "full_x_faithful", "ink_ms",
                                 "ink_x_faithful"]), "",
        "## Metrics of one 1024x768 render (bunny, default style, all groups), median of 3", "",
        fmt(metrics, ["step", "ms", "preprocessed_ms", "previous_ms"]), "",
        "`ms`: the bunny judged against itself (the image is its own shading reference); "
        "`preprocessed_ms`: bunny-2503 against the bunny, as a preprocessed cell is (the truth is drawn "
        "too); `previous_ms`: the run this one replaced (the bunny against itself).", "",
        f"## Preprocessing reports: `lowpoly-fix` on {p['mesh']} ({p['faces']:,} faces), no cache", "",
        f"Steps {p['steps_s']:.1f} s (" + ", ".join(f"{k[:-2]} {v:.1f} s" for k, v in p.items()
                                                   if k.endswith("_s") and k not in ("total_s", "steps_s", "reports_s"))
        + f"); reports {p['reports_s']:.1f} s = {100 * p['reports_s'] / p['steps_s']:.0f}% of the steps; "
        f"total {p['total_s']:.1f} s.", "",
        f"## Start-up (median of {s.get('rounds', 3)} rounds of three processes, interleaved)", "",
        f"`sumie render sphere-482 --preset faithful`: {s['sumie_render_s']:.2f} s; with the default ink preset: "
        f"{s.get('sumie_render_ink_s', float('nan')):.2f} s; a bare moderngl process (context, one "
        f"1024x768 frame read back): {s['bare_moderngl_s']:.2f} s; ratios of the medians {s['ratio']:.2f}x and "
        f"{s.get('ratio_ink', float('nan')):.2f}x; medians of each round's ratio {s.get('ratio_paired', float('nan')):.2f}x "
        f"and {s.get('ratio_ink_paired', float('nan')):.2f}x.", "",
        f"Floor: a warm frame of the same render (`sumie bench sphere-482`, no readback) takes "
        f"{1e3 * s.get('frame_faithful_s', float('nan')):.1f} ms faithful and {1e3 * s.get('frame_ink_s', float('nan')):.1f} ms ink, "
        "work every start does beyond the bare process however cheap its start becomes: (bare + frame) / bare = "
        f"{s.get('floor_ratio', float('nan')):.2f}x and {s.get('floor_ratio_ink', float('nan')):.2f}x, before any import, "
        "compilation, upload or PNG.", ""])


if __name__ == "__main__":
    main()
