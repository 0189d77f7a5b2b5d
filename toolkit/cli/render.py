"""`sumie meshes`, `textures`, `render` and `bench`."""

from __future__ import annotations

import argparse
from pathlib import Path

from toolkit.cli.args import camera_from_args, seed_from_args, style_from_args, texture_overrides


def cmd_meshes(args: argparse.Namespace) -> None:
    from toolkit.mesh.catalog import ENTRIES, get_mesh

    print(f"{'name':24} {'vertices':>9} {'gpu verts':>9} {'faces':>9}  uv  {'normals':16} source")
    for name in ENTRIES:
        m = get_mesh(name)
        print(f"{name:24} {m.position_count:9d} {m.vertex_count:9d} {m.face_count:9d}  "
              f"{'yes' if m.uvs is not None else 'no ':3} {m.normals_from:16} {m.source}")


def cmd_textures(args: argparse.Namespace) -> None:
    from toolkit.images import write_png
    from toolkit.mesh import textures

    for name, build in textures.catalogue(args.seed).items():
        path = Path(args.output) / f"{name}.png"
        write_png(path, build())
        print(path)


def cmd_render(args: argparse.Namespace) -> None:
    from toolkit.images import check_output, write_png
    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.gl import create_context
    from toolkit.rendering.renderer import Renderer, SceneObject
    from toolkit.rendering.scene import load_scene, placed_extremes

    check_output(args.output)
    style = style_from_args(args)
    camera_from_args(args)  # a bad view fails before the context is made
    renderer = Renderer(create_context(), args.width, args.height, texture_set=texture_overrides(args.texture),
                        seed=seed_from_args(args))
    if args.mesh.endswith(".toml"):
        placements, effects = load_scene(args.mesh, style)
        objects = [SceneObject(renderer.upload(get_mesh(p.mesh)), p.style, p.model) for p in placements]
        camera, light = camera_from_args(args, effects, points=placed_extremes([(o.gpu, o.model) for o in objects]))
        renderer.draw_scene(objects, camera, light, effects)
        write_png(args.output, renderer.read())
        print(f"{args.output}: scene of {len(objects)} objects, {args.width}x{args.height}")
        return
    mesh = get_mesh(args.mesh)
    gpu = renderer.upload(mesh)
    camera, light = camera_from_args(args, style, gpu.radius)
    write_png(args.output, renderer.render(gpu, style, camera, light))
    print(f"{args.output}: {mesh.name}, {mesh.position_count} vertices, normals {mesh.normals_from}, "
          f"{args.width}x{args.height}")


def cmd_bench(args: argparse.Namespace) -> None:
    from toolkit.rendering.bench import bench_meshes

    style = style_from_args(args)
    camera, light = camera_from_args(args, style)
    if args.record:
        from toolkit.files import check_writable

        check_writable(args.record)  # before the frames are timed, not after
    rows = bench_meshes(args.meshes, style, camera, light, args.width, args.height,
                        frames=args.frames, warmup=args.warmup, texture_set=texture_overrides(args.texture),
                        passes=args.passes, seed=seed_from_args(args))
    for row in rows:
        print(f"{row['mesh']:24} {row['vertices']:9d} vertices  median {row['median_ms']:9.2f} ms/frame  "
              f"({row['fps']:.1f} fps, {row['frames']} frames, {row['renderer']})")
        for name, ms in row.get("passes", {}).items():
            print(f"    {name:24} {ms:9.2f} ms  {100 * ms / max(sum(row['passes'].values()), 1e-9):5.1f}%")
        if "pass_method" in row:
            print(f"    (per pass: median of {row['frames']} frames, {row['pass_method']})")
    if args.record:
        import json

        from toolkit.files import write_text_atomic

        write_text_atomic(args.record, json.dumps(rows, indent=1))
        print(f"{args.record}: {len(rows)} rows")
