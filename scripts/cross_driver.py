"""Do renders depend on the GL driver? The same frames on every EGL device, each against llvmpipe's.

The toolkit promises the same numbers for the same config and seed; on another driver a frame
can still move by rounding (texture filtering, interpolation; the ink preset's wash noise hashes
its lattice points in integers, exact everywhere, since fract(sin(x) * 43758.5453) moved with a
GPU's fast sine in a simulation). This measures it: four frames
(faithful, full and ink on the bunny, ink on bamboo; 512x384, framed as `toolkit.render` frames
each style) on each device, against llvmpipe's frames of the same run when llvmpipe is one of the
devices, else against the committed references in results/gpu/llvmpipe/ (made on llvmpipe by
--make-reference; the table says whether the same rendering code made them). Per frame: the share of
pixels that differ, that differ by more than 8 levels, the largest difference, the mean level.

Usage: .venv/bin/python scripts/cross_driver.py [--out results/gpu/cross_driver]
       .venv/bin/python scripts/cross_driver.py --make-reference   (on llvmpipe: the references)
       .venv/bin/python scripts/cross_driver.py --list-devices     (index and GL renderer a line)
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from performance import FULL
from toolkit.cache import file_hash
from toolkit.camera import Camera, framed
from toolkit.errors import ToolkitError
from toolkit.files import write_text_atomic
from toolkit.images import read_rgb, write_png
from toolkit.mesh.catalog import get_mesh
from toolkit.rendering.gl import create_context, renderer_info
from toolkit.rendering.presets import preset_style
from toolkit.rendering.renderer import Renderer
from toolkit.rendering.style import Style

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "results" / "gpu" / "llvmpipe"
CASES = {"bunny-faithful": ("bunny", Style()), "bunny-full": ("bunny", Style(**FULL)),
         "bunny-ink": ("bunny", preset_style("ink")), "bamboo-ink": ("bamboo", preset_style("ink"))}
SIZE = (512, 384)


def rendering_hash() -> str:
    """Short hash of what makes these frames: the shaders and the rendering, mesh and camera code."""
    return file_hash(*sorted([*(ROOT / "shaders").glob("*.[vf][er]*"), *(ROOT / "toolkit" / "rendering").glob("*.py"),
                              *(ROOT / "toolkit" / "mesh").glob("*.py"), ROOT / "toolkit" / "camera.py"]))


def devices() -> list[tuple[int, str]]:
    """(index, GL renderer string) of each EGL device, until one fails to open."""
    found = []
    while True:
        try:
            found.append((len(found), renderer_info(create_context(len(found)))["GL_RENDERER"]))
        except ToolkitError:
            return found


def frames(device: int) -> dict[str, np.ndarray]:
    """CASES rendered on EGL device `device`, each style framed as `toolkit.render` frames it."""
    renderer = Renderer(create_context(device), *SIZE)
    out = {}
    for name, (mesh, style) in CASES.items():
        gpu = renderer.upload(get_mesh(mesh))
        camera = framed(Camera(), gpu.radius, style.frame_fill)
        out[name] = renderer.render(gpu, style, camera)
        gpu.release()
    renderer.release()
    return out


def difference(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    """How far frame `a` is from `b`: shares of pixels differing at all and by > 8 levels, the largest."""
    d = np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2)
    return {"differ": float((d > 0).mean()), "over_8": float((d > 8).mean()), "max": int(d.max()),
            "mean_level": float(a.mean()), "reference_mean_level": float(b.mean())}


def make_reference() -> None:
    """Write llvmpipe's frames and what made them to results/gpu/llvmpipe/."""
    software = [d for d in devices() if "llvmpipe" in d[1]]
    if not software:
        raise SystemExit("no llvmpipe EGL device here: references are llvmpipe's frames")
    index, name = software[0]
    for case, image in frames(index).items():
        write_png(REFERENCE / f"{case}.png", image)
    manifest = {"gl_renderer": name, "rendering_hash": rendering_hash(), "size": SIZE}
    write_text_atomic(REFERENCE / "manifest.json", json.dumps(manifest, indent=1) + "\n")
    print(f"{REFERENCE}: {len(CASES)} frames from {name}")


def compare(out: Path) -> None:
    """Each device's frames against llvmpipe's (this run's, else the committed references)."""
    found = devices()
    rendered = {index: frames(index) for index, _ in found}
    software = [index for index, name in found if "llvmpipe" in name]
    manifest = json.loads((REFERENCE / "manifest.json").read_text()) if (REFERENCE / "manifest.json").is_file() else {}
    if software:
        reference, source = rendered[software[0]], f"llvmpipe (EGL device {software[0]}) in this run"
    elif manifest:
        reference = {case: read_rgb(REFERENCE / f"{case}.png") for case in CASES}
        same = manifest["rendering_hash"] == rendering_hash()
        source = (f"results/gpu/llvmpipe/ ({manifest['gl_renderer']}, " +
                  ("the same rendering code)" if same else f"made by other rendering code, {manifest['rendering_hash']}: "
                   "differences include the code's own; re-make them with --make-reference on llvmpipe)"))
    else:
        raise SystemExit("no llvmpipe device and no references: run --make-reference on llvmpipe first")
    rows = [{"device": index, "gl_renderer": name, "frame": case, **difference(image, reference[case])}
            for index, name in found for case, image in rendered[index].items()]
    out.mkdir(parents=True, exist_ok=True)
    for index, images in rendered.items():
        for case, image in images.items():
            write_png(out / f"device-{index}" / f"{case}.png", image)
    lines = [f"# Frames on each EGL device against {source}", "",
             f"`.venv/bin/python scripts/cross_driver.py --out {out}` at {SIZE[0]}x{SIZE[1]}; rendering code {rendering_hash()}.", "",
             "| device | GL renderer | frame | pixels that differ | > 8 levels | largest | mean level (reference) |",
             "|---|---|---|---:|---:|---:|---:|"]
    lines += [f"| {r['device']} | {r['gl_renderer']} | {r['frame']} | {r['differ']:.4f} | {r['over_8']:.4f} | {r['max']} | "
              f"{r['mean_level']:.2f} ({r['reference_mean_level']:.2f}) |" for r in rows]
    write_text_atomic(out / "cross_driver.md", "\n".join(lines) + "\n")
    write_text_atomic(out / "cross_driver.json", json.dumps(rows, indent=1) + "\n")
    print("\n".join(lines))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", default="results/gpu/cross_driver")
    parser.add_argument("--make-reference", action="store_true", help="write llvmpipe's frames as the references")
    parser.add_argument("--list-devices", action="store_true", help="print each EGL device's index and GL renderer")
    args = parser.parse_args()
    if args.list_devices:
        print("\n".join(f"{index} {name}" for index, name in devices()))
    else:
        make_reference() if args.make_reference else compare(Path(args.out))


if __name__ == "__main__":
    main()
