"""Probe for a decision the steering holds: sumie.frag's wash noise hashes lattice points by
fract(sin(x) * 43758.5453). What would an integer hash (PCG, after Jarzynski and Olano 2020,
"Hash Functions for GPU Rendering") change?

1. Driver dependence: the hash of every lattice point the washes use (object space x 7 and x 19
   in the unit box) with an accurate sine against a sine whose range reduction is done in
   float32, as GPUs' fast sine does (a simulation on the CPU: no GPU was lent).
2. Speed and look on llvmpipe: the ink preset's colour pass and frame (1024x768, default view)
   with the shipped shaders and with a temporary copy whose hash is PCG, alternating rounds in
   one process; how many pixels the different random field moves.

Nothing here changes the renderer: the variant lives in a temporary folder.

Usage: .venv/bin/python scripts/probe_wash_hash.py [MESH ...] [--rounds 6]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import tempfile
from pathlib import Path

import numpy as np

SIN_HASH = "float hash3(vec3 p) { return fract(sin(dot(p, vec3(127.1, 311.7, 74.7))) * 43758.5453); }"
PCG_HASH = """float hash3(vec3 p) {
    uvec3 q = uvec3(ivec3(p));
    uint state = (q.x * 73856093u ^ q.y * 19349663u ^ q.z * 83492791u) * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return float((word >> 22u) ^ word) * (1.0 / 4294967296.0);
}"""


def sine_sensitivity() -> dict[str, float]:
    """Share of lattice points whose fract(sin) hash moves by more than 0.01 / 0.1 (of its [0, 1)
    range) when the sine's argument is reduced in float32 instead of exactly."""
    lattice = np.stack(np.meshgrid(*[np.arange(-11, 12, dtype=np.float32)] * 3, indexing="ij"), -1).reshape(-1, 3)
    x = (lattice @ np.array([127.1, 311.7, 74.7], np.float32)).astype(np.float32)

    def hashed(sine: np.ndarray) -> np.ndarray:
        return (sine.astype(np.float32) * np.float32(43758.5453)) % np.float32(1)

    exact = hashed(np.sin(x.astype(np.float64)))
    turns = (x * np.float32(1 / (2 * np.pi))).astype(np.float32)
    reduced = hashed(np.sin(((turns - np.floor(turns)) * np.float32(2 * np.pi)).astype(np.float32)))
    moved = np.abs(reduced - exact)
    moved = np.minimum(moved, 1 - moved)  # distance on the [0, 1) circle
    return {"lattice points": float(len(x)), "largest |x|": float(np.abs(x).max()),
            "share moved > 0.01": float((moved > 0.01).mean()), "share moved > 0.1": float((moved > 0.1).mean())}


def speed_and_look(meshes: list[str], rounds: int) -> None:
    """Colour pass and frame ms of the ink preset with each hash, and the pixels that differ."""
    from toolkit.camera import Camera, Light
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.bench import median_frame_ms, pass_breakdown
    from toolkit.rendering.gl import create_context
    from toolkit.rendering.presets import preset_style
    from toolkit.rendering.renderer import Renderer
    from toolkit.resources import SHADER_DIR

    with tempfile.TemporaryDirectory() as tmp:
        variant = Path(tmp) / "shaders"
        shutil.copytree(SHADER_DIR, variant)
        source = (variant / "sumie.frag").read_text()
        if SIN_HASH not in source:
            raise SystemExit("sumie.frag's hash is no longer the fract(sin) one this probe replaces")
        (variant / "sumie.frag").write_text(source.replace(SIN_HASH, PCG_HASH))
        ctx, ink, camera = create_context(), preset_style("ink"), Camera()
        for name in meshes:
            renderers = {"sin": Renderer(ctx, 1024, 768), "pcg": Renderer(ctx, 1024, 768, shader_dir=variant)}
            gpus = {k: r.upload(get_mesh(name)) for k, r in renderers.items()}
            images = {k: renderers[k].render(gpus[k], ink, camera).astype(int) for k in renderers}
            moved = np.abs(images["sin"] - images["pcg"]).max(-1)
            colour: dict[str, list[float]] = {k: [] for k in renderers}
            frame: dict[str, list[float]] = {k: [] for k in renderers}
            for _ in range(rounds):
                for k, r in renderers.items():
                    colour[k].append(pass_breakdown(r, gpus[k], ink, camera, Light(), frames=5)[0]["colour (sumie.frag)"])
                    frame[k].append(median_frame_ms(r, gpus[k], ink, camera, Light(), frames=5, warmup=1))
            print(f"{name}: pixels moved by > 8 levels {(moved > 8).mean():.4f} of the frame; "
                  f"mean level {images['sin'].mean():.2f} (sin) / {images['pcg'].mean():.2f} (pcg)")
            for k in renderers:
                print(f"  {k}: colour pass {statistics.median(colour[k]):.2f} ms, frame {statistics.median(frame[k]):.2f} ms")
            print("  pcg / sin, median of the rounds' ratios: colour pass %.3f, frame %.3f" % (
                statistics.median(p / s for p, s in zip(colour["pcg"], colour["sin"])),
                statistics.median(p / s for p, s in zip(frame["pcg"], frame["sin"]))))
            for k, r in renderers.items():
                gpus[k].release()
                r.release()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("meshes", nargs="*", default=["bunny", "bamboo"])
    parser.add_argument("--rounds", type=int, default=6)
    args = parser.parse_args()
    print("fract(sin) hash, float32 range reduction against an exact one:",
          ", ".join(f"{k} {v:g}" for k, v in sine_sensitivity().items()))
    speed_and_look(args.meshes, args.rounds)


if __name__ == "__main__":
    main()
