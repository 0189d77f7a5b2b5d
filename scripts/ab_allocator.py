"""The allocator policy side by side: fresh processes of this checkout with and without
`keep_freed_memory` (toolkit.allocator), alternating round by round, each timing one 1024x768
bunny metric call (all groups) and frames of the faithful and ink presets on the bunny and bamboo,
and (in a process of its own) the README's main job, `experiments/demo.toml`.

Per call or frame: wall ms, process CPU ms (every thread's, llvmpipe's included) and minor page
faults, the medians of `--calls`; the demo's wall seconds and peak resident memory; reported as
each policy's medians and the median of the rounds' keep/default ratios. What it answers: how
much of a call's time fresh pages cost on this machine.

Usage: .venv/bin/python scripts/ab_allocator.py [--rounds 5] [--calls 15] [--out results/performance/same_vm]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
POLICIES = ("default", "keep")

PROBE = """import json, resource, statistics, sys, time
policy, calls = sys.argv[1], int(sys.argv[2])
import toolkit.allocator
if policy == "keep":
    assert toolkit.allocator.keep_freed_memory()
else:  # the runner's processes would set it at their first cell
    toolkit.allocator.keep_freed_memory = lambda: False
from toolkit.camera import Camera, Light
from toolkit.evaluation.measure import measure_render
from toolkit.evaluation.references import load_profile
from toolkit.mesh.catalog import get_mesh
from toolkit.rendering.gl import create_context
from toolkit.rendering.presets import preset_style
from toolkit.rendering.renderer import Renderer

def timed(f):
    f()
    wall, cpu, faults = [], [], []
    for _ in range(calls):
        f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        c0, w0 = time.process_time(), time.perf_counter()
        f()
        wall.append((time.perf_counter() - w0) * 1e3)
        cpu.append((time.process_time() - c0) * 1e3)
        faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0)
    return {"wall ms": statistics.median(wall), "CPU ms": statistics.median(cpu),
            "minor faults": statistics.median(faults)}

renderer, profile, out = Renderer(create_context(), 1024, 768), load_profile(None), {}
bunny = renderer.upload(get_mesh("bunny"))
faithful = preset_style("faithful")
image = renderer.render(bunny, faithful, Camera())
out["bunny metric call"] = timed(
    lambda: measure_render(renderer, bunny, bunny, image, faithful, Camera(), Light(), profile=profile))
for name, gpu in (("bunny", bunny), ("bamboo", renderer.upload(get_mesh("bamboo")))):
    for preset in ("faithful", "ink"):
        style = preset_style(preset)
        out[f"{name} {preset} frame"] = timed(lambda: renderer.render(gpu, style, Camera()))
print("RESULT " + json.dumps(out))"""

# The README's main job in a process of its own: wall seconds and the process's peak memory.
DEMO = """import json, resource, sys, tempfile, time
import toolkit.allocator
if sys.argv[1] == "default":
    toolkit.allocator.keep_freed_memory = lambda: False  # before the runner's worker imports it
import toolkit
start = time.perf_counter()
toolkit.run("experiments/demo.toml", tempfile.mkdtemp())
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print("RESULT " + json.dumps({"demo experiment": {"wall s": time.perf_counter() - start, "peak RSS MiB": peak}}))"""


def one_process(code: str, *args: str) -> dict[str, dict[str, float]]:
    proc = subprocess.run([sys.executable, "-c", code, *args], check=True, capture_output=True, text=True,
                          cwd=ROOT)
    return json.loads(next(x for x in proc.stdout.splitlines() if x.startswith("RESULT ")).split(" ", 1)[1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--calls", type=int, default=15)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "performance" / "same_vm")
    args = parser.parse_args()
    rounds: dict[str, list] = {p: [] for p in POLICIES}
    for i in range(args.rounds):
        for policy in (POLICIES if i % 2 == 0 else POLICIES[::-1]):
            calls = one_process(PROBE, policy, str(args.calls))
            rounds[policy].append({**calls, **one_process(DEMO, policy)})
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                          check=True).stdout.strip()
    command = f".venv/bin/python scripts/ab_allocator.py --rounds {args.rounds} --calls {args.calls}"
    lines = [f"# The allocator policy at {head}, {args.rounds} alternating rounds of fresh processes, medians of "
             f"{args.calls} calls (`{command}`)",
             "", "| what | measure | default | keep_freed_memory | keep / default (median of rounds) |",
             "|---|---|---:|---:|---:|"]
    for what in rounds["default"][0]:
        for measure in rounds["default"][0][what]:
            d = [r[what][measure] for r in rounds["default"]]
            k = [r[what][measure] for r in rounds["keep"]]
            ratio = statistics.median(b / a for a, b in zip(d, k)) if min(d) > 0 else float("nan")
            lines.append(f"| {what} | {measure} | {statistics.median(d):.1f} | {statistics.median(k):.1f} "
                         f"| {ratio:.3f} |")
    args.out.mkdir(parents=True, exist_ok=True)
    stem = args.out / f"allocator_{head}"
    stem.with_suffix(".json").write_text(json.dumps({"head": head, "rounds": rounds}, indent=1))
    stem.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print(stem.with_suffix(".md"))


if __name__ == "__main__":
    main()
