"""Isotropic remeshing, library against library: pymeshlab (the toolkit's `remesh` step),
gpytoolbox's remesh_botsch, MeshLib and pyacvd on UV spheres of about 10k, 100k and 1M faces
(poles of slivers: what remeshing is for), each asked for the input's face count.

Usage: .venv/bin/python scripts/remesh_bench.py [--sizes 10000,100000,1000000] [--timeout 120]
Prints a Markdown table and writes it, with remeshing.csv, to --out (results/performance).
Each run is a subprocess with a time limit, so a library that does not finish is reported as
such instead of stopping the table. Needs the `bench` extra (pip install -e '.[bench]').
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

LIBRARIES = ("pymeshlab", "gpytoolbox", "meshlib", "pyacvd")


def sphere(faces: int):
    """A unit-box UV sphere with about `faces` triangles (segments = 2 x rings)."""
    from toolkit.mesh import procedural
    from toolkit.mesh.core import make_mesh, normalise

    rings = max(4, round(math.sqrt(faces / 4)))
    v, f, _ = procedural.uv_sphere(2 * rings, rings)
    return normalise(make_mesh(f"sphere-{len(f)}", v, f))


def remesh(library: str, v, f, edge: float, faces: int):
    """(vertices, faces) of `library`'s isotropic remeshing towards `edge` (10 iterations)."""
    import numpy as np

    if library == "pymeshlab":
        import pymeshlab

        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(v.astype(np.float64), f.astype(np.int32)))
        ms.meshing_isotropic_explicit_remeshing(targetlen=pymeshlab.PureValue(edge), iterations=10)
        m = ms.current_mesh()
        return m.vertex_matrix(), m.face_matrix()
    if library == "gpytoolbox":
        import gpytoolbox

        return gpytoolbox.remesh_botsch(v.astype(np.float64), f.astype(np.int32), i=10, h=edge)
    if library == "meshlib":
        from meshlib import mrmeshnumpy, mrmeshpy

        mesh = mrmeshnumpy.meshFromFacesVerts(f.astype(np.int32), v.astype(np.float32))
        settings = mrmeshpy.RemeshSettings()
        settings.targetEdgeLen = edge
        settings.projectOnOriginalMesh = True
        settings.packMesh = True
        settings.finalRelaxIters = 2
        mrmeshpy.remesh(mesh, settings)
        return mrmeshnumpy.getNumpyVerts(mesh), mrmeshnumpy.getNumpyFaces(mesh.topology)
    import pyacvd
    import pyvista

    poly = pyvista.PolyData(v.astype(np.float64), np.c_[np.full(len(f), 3), f].ravel())
    clus = pyacvd.Clustering(poly)
    clus.cluster(faces // 2)  # about 2 faces per vertex on a closed surface
    out = clus.create_mesh()
    return np.asarray(out.points), np.asarray(out.faces).reshape(-1, 4)[:, 1:]


def one(library: str, faces: int) -> dict:
    """Remesh the sphere with `library`; time, output size, Hausdorff and triangle quality."""
    import numpy as np

    from toolkit.mesh.core import make_mesh
    from toolkit.preprocessing.quality import hausdorff_pct, triangle_shapes

    mesh = sphere(faces)
    area = float(0.5 * np.linalg.norm(np.cross(*(mesh.vertices[mesh.faces[:, k]] - mesh.vertices[mesh.faces[:, 0]]
                                                  for k in (1, 2))), axis=1).sum())
    edge = math.sqrt(4 * area / (math.sqrt(3) * mesh.face_count))  # equilateral triangles, same count
    start = time.perf_counter()
    v, f = remesh(library, mesh.vertices, mesh.faces, edge, mesh.face_count)
    seconds = time.perf_counter() - start
    out = make_mesh("out", np.asarray(v, np.float32), np.asarray(f))
    min_angle = triangle_shapes(out)[0]
    return {"library": library, "input_faces": mesh.face_count, "seconds": seconds, "output_faces": out.face_count,
            "hausdorff_max_pct": hausdorff_pct(mesh, out)[1], "min_angle_median": float(np.median(min_angle)),
            "below_30deg_pct": float(100 * np.mean(min_angle < 30)),
            "input_below_30deg_pct": float(100 * np.mean(triangle_shapes(mesh)[0] < 30))}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", default="10000,100000,1000000")
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument("--out", default="results/performance")
    parser.add_argument("--one", nargs=2, metavar=("LIBRARY", "FACES"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print("RESULT " + json.dumps(one(args.one[0], int(args.one[1]))))
        return
    rows = []
    for faces in (int(s) for s in args.sizes.split(",")):
        for library in LIBRARIES:
            try:
                proc = subprocess.run([sys.executable, __file__, "--one", library, str(faces)], capture_output=True,
                                      text=True, timeout=args.timeout, check=False)
                lines = [x for x in proc.stdout.splitlines() if x.startswith("RESULT ")]
                rows.append(json.loads(lines[0][7:]) if lines else
                            {"library": library, "input_faces": faces, "error": (proc.stderr.strip().splitlines() or ["?"])[-1]})
            except subprocess.TimeoutExpired:
                rows.append({"library": library, "input_faces": faces, "error": f"did not finish in {args.timeout:.0f} s"})
            print(rows[-1], file=sys.stderr, flush=True)
    write(Path(args.out), rows, args)


def write(out: Path, rows: list[dict], args: argparse.Namespace) -> None:
    import pandas as pd

    from toolkit.files import write_text_atomic

    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "remeshing.csv", pd.DataFrame(rows).to_csv(index=False, float_format="%.4g"))
    lines = ["| library | input faces | seconds | output faces | Hausdorff max (% diag) | min angle, median (deg) "
             "| triangles < 30 deg (%) |", "|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['library']} | {r['input_faces']:,} | {r['error']} | | | | |")
        else:
            lines.append(f"| {r['library']} | {r['input_faces']:,} | {r['seconds']:.2f} | {r['output_faces']:,} | "
                         f"{r['hausdorff_max_pct']:.3f} | {r['min_angle_median']:.1f} | {r['below_30deg_pct']:.1f} "
                         f"(input {r['input_below_30deg_pct']:.1f}) |")
    table = "\n".join(lines)
    write_text_atomic(out / "remeshing.md", f"# Isotropic remeshing, library against library\n\nCommand: "
                      f"`.venv/bin/python scripts/remesh_bench.py --sizes {args.sizes} --timeout {args.timeout:.0f}`"
                      f" (UV spheres, target edge for the input's face count, 10 iterations).\n\n{table}\n")
    print(table)


if __name__ == "__main__":
    main()
