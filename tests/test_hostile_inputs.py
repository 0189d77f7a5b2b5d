"""The hostile-input corpus: every command over broken files, bad arguments and bad configs.

Each case must end with exit status 2 and one line `sumie: error: WHERE: PROBLEM` naming the
problem (nothing else on stderr, a library's own messages included), no traceback, nothing
written, within a time bound. The files are in
tests/fixtures/hostile/ (each says in its name what is wrong with it).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from toolkit.cli.main import main

HOSTILE = Path(__file__).resolve().parent / "fixtures" / "hostile"
SECONDS = 60  # generous on a loaded 2-core machine: every case fails before any real work

CASES = [  # (argv with {H} = fixtures and {T} = a scratch folder, text the error must contain)
    ("render {H}/header_lies.ply -o {T}/x.png", "header declares 100,000,001 elements"),
    ("render {H}/garbage.ply -o {T}/x.png", "cannot be read"),
    ("render {H}/tab_escape.obj -o {T}/x.png", "leaves the mesh's folder"),
    ("render {H}/option_escape.obj -o {T}/x.png", "'../../escape.png' leaves the mesh's folder"),
    ("render {H}/nan.obj -o {T}/x.png", "line 3: vertex position is NaN"),
    ("render {H}/index.obj -o {T}/x.png", "line 4: face index out of range (1..3): 9"),
    ("render {H}/no_faces.obj -o {T}/x.png", "no faces"),
    ("render {H}/binary_data.obj -o {T}/x.png", "binary_data.obj: binary data, not an OBJ text file"),
    ("bench {H}/scene_position.toml --frames 1", "scene_position.toml: a scene (or config) file, not a mesh: render, animate"),
    ("render {H}/no_extension -o {T}/x.png", "no_extension: no extension to tell the mesh format"),
    ("render {H}/bad_number.obj -o {T}/x.png", "line 1: expected 3 numbers"),
    ("render {H}/mtl_missing.obj -o {T}/x.png", "material library 'nothere.mtl' is missing"),
    ("render {T}/folder.obj -o {T}/x.png", "folder.obj: is a directory, not a mesh file"),
    ("render sphere-482 -o {T}", "is a directory"),
    ("render sphere-482 -o {T}/x.xyz", "unknown image extension '.xyz'"),
    ("render sphere-482 -o /proc/sumie-nowhere/x.png", "cannot write"),
    ("render sphere-482 -o {T}/a-file/x.png", "cannot write: {T}/a-file is a file, not a folder"),
    ("bench sphere-482 --frames 1 --record {T}/a-file/b.json", "cannot write: {T}/a-file is a file, not a folder"),
    ("bench sphere-482 --frames 1 --record {T}", "is a directory, not a file to write"),
    ("compare sphere-482 --recipe lod -o {T}/a-file", "a-file/sheet.png: cannot write: {T}/a-file is a file"),
    ("evaluate {T}", "is a directory: give its image files"),
    ("render sphere-482 -o {T}/x.png --yaw nan", "--yaw: expected a finite number"),
    ("render sphere-482 -o {T}/x.png --distance inf", "--distance: expected a finite number"),
    ("render sphere-482 -o {T}/x.png --distance 0", "--distance: 0 outside"),
    ("render sphere-482 -o {T}/x.png --fov 500", "--fov: 500 outside 1..170"),
    ("render sphere-482 -o {T}/x.png --light nan,0,0", "--light: expected three finite numbers"),
    ("render sphere-482 -o {T}/x.png --light abc", "argument --light: expected x,y,z"),
    ("render sphere-482 -o {T}/x.png --width 0", "argument --width: must be >= 1"),
    ("render sphere-482 -o {T}/x.png --width 20000", "20000x768 not within 16..8192"),
    ("render {H}/scene_position.toml -o {T}/x.png", "object[0].position: expected [x, y, z]"),
    ("render {H}/scene_object_int.toml -o {T}/x.png", "object: expected [[object]] tables, got 5"),
    ("render {H}/scene_missing_mesh.toml -o {T}/x.png", "object[0].mesh: 'nothere.obj' is no catalogue mesh"),
    ("render {H}/scene_in_scene.toml -o {T}/x.png", "object[0].mesh: 'scene_in_scene.toml' is a scene"),
    ("render {H}/scene_style_int.toml -o {T}/x.png", "object[0].style: expected a table, got 3"),
    ("render {H}/scene_paper_mixed.toml -o {T}/x.png", "object[0].style.paper_space: 'world' in a scene of 'object' paper"),
    ("render {H}/scene_bleed_object.toml -o {T}/x.png", "object[0].style.bleed: 4.0 in a scene of 3.0 bleed"),
    ("render sphere-482 -o {T}/x.png --texture paper={T}/missing.png", "texture file not found"),
    ("bench sphere-482 --frames 0", "argument --frames: must be >= 1"),
    ("compare sphere-482 --recipe lod -o {T}/c --frames 0", "argument --frames: must be >= 1"),
    ("compare sphere-482 --recipe lod -o {T}/c --width 20000", "not within 16..8192"),
    ("compare sphere-482 --recipe lod --truth {H}/nan.obj -o {T}/c", "nan.obj: line 3: vertex position is NaN"),
    ("animate sphere-482 -o {T}/x.xyz", "must be .gif or .mp4"),
    ("animate sphere-482 -o {T}/x.mp4 --width 33 --height 17", "an MP4 (H.264, 4:2:0 colour) needs even sides, got 33x17"),
    ("animate sphere-482 -o {T}/x.gif --frames 1", "argument --frames: must be >= 2"),
    ("animate sphere-482 -o {T}/x.gif --fps 60", "--fps: a GIF plays at most 50 fps"),  # 1/100 s a frame: 10 fps in a browser
    ("animate sphere-482 -o {T}/x.gif --frames 100000000", "a GIF of 100,000,000 frames at 480x360 holds"),
    ("preprocess sphere-482 {T}/x.xyz --recipe lod", "unknown mesh extension '.xyz'"),
    ("preprocess sphere-482 {T}/x.ply --step resample:faces=1e8", "over the limit of 20,000,000"),
    ("preprocess sphere-482 {T}/x.ply --step subdivide:iterations=12", "over the limit of 20,000,000"),
    ("preprocess sphere-482 {T}/x.ply --step smooth:steps=1e8", "steps=100,000,000 exceeds 10,000"),
    ("preprocess {H}/header_lies.ply {T}/x.ply --recipe lod", "header declares"),
    ("preprocess sphere-482 {T}/x.ply --step budget:edge_px=0", "step budget: edge_px=0: expected a number > 0"),
    ("preprocess sphere-482 {T}/x.ply -o {T}/y.ply --recipe lod", "given twice"),
    ("preprocess sphere-482 --recipe lod", "give the mesh file to write"),
    ("render {H}/beyond_float32.obj -o {T}/x.png", "1 vertex position(s) beyond float32's range"),
    ("run {H}/tiny.toml --out {T}/a-file", "--out is a file"),
    ("run {H}/tiny.toml --out {T}/r --set seed.x=1", "seed: expected an int"),
    ("run {H}/seed_negative.toml --out {T}/r --set seed.x=1", "--set seed.x=1: seed is a value, not a table"),
    ("run {H}/tiny.toml --out {T}/r --workers 0", "argument --workers: must be >= 1"),
    ("run {H}/tiny.toml --out {T}/r --engine dask --address nonsense", "--address nonsense: not a Dask scheduler address (missing port number"),
    ("tune sphere-482 --reference {H} --engine dask --address tcp://nohost.invalid:8786", "--address tcp://nohost.invalid:8786: not a Dask"),
    ("run {H}/tiny.toml --out {T}/r --set evaluation.tolerance_px=nan", "evaluation.tolerance_px: nan px not in 0..100"),
    ("run {H}/tiny.toml --out {T}/r --set evaluation.tolerance_px=-1", "evaluation.tolerance_px: -1.0 px not in"),
    ("run {H}/tiny.toml --out {T}/r --set evaluation.line_threshold=2", "evaluation.line_threshold: 2.0 not in (0, 1]"),
    ("run {H}/tiny.toml --out {T}/r --set render.warmup=-1", "warmup in 0..10,000"),
    ("run {H}/tiny.toml --out {T}/r --set render.frames=100000000", "frames in 1..10,000"),
    ("bench sphere-482 --frames 100000000", "argument --frames: must be <= 10,000, got 100,000,000"),
    ("compare sphere-482 --recipe lod -o {T}/c --frames 20000", "argument --frames: must be <= 10,000"),
    ("run {H}/mesh_twice.toml --out {T}/r", "the same cell twice (sphere-482 / none / the default view)"),
    ("run {H}/sweep_value_twice.toml --out {T}/r", "the same cell twice (sphere-482 / none / style.wobble = 0.25"),
    ("run {H}/seed_negative.toml --out {T}/r", "seed: expected an int in 0..2^32-1, got -1"),
    ("run {H}/views_int.toml --out {T}/r", "views[0]: expected a table"),
    ("run {H}/render_scalar.toml --out {T}/r", "render_scalar.toml: render: expected a table ([render] with its keys), got 1"),
    ("run {H}/part_style_scalar.toml --out {T}/r", "part[0].style: expected a table ([style] with its keys), got 2"),
    ("run {H}/tiny.toml --out {T}/r --set evaluation=1", "evaluation: expected a table ([evaluation] with its keys), got 1"),
    ("run {H}/light_abc.toml --out {T}/r", "light.position: expected three finite numbers"),
    ("run {H}/meshes_int.toml --out {T}/r", "meshes: expected catalogue names or paths (strings), got 1"),
    ("run {H}/thumbnail_negative.toml --out {T}/r", "report.thumbnail: -5 px not in 0..8192"),
    ("run {H}/chart_no_colon.toml --out {T}/r", "report.charts[0]: expected 'x:y', two metrics.csv columns, got 'frame_ms'"),
    ("run {H}/name_dotdot.toml", "name: '../../escaped' is not a plain name"),
    ("run {H}/name_absolute.toml", "name: '/tmp/absolute' is not a plain name"),
    ("run {H}/view_distance_zero.toml --out {T}/r", "views[0].distance: 0 outside"),
    ("run {H}/view_fov_500.toml --out {T}/r", "views[0].fov: 500 outside"),
    ("run {H}/view_yaw_nan.toml --out {T}/r", "views[0].yaw: expected a finite number"),
    ("run {H}/sweep_faces_huge.toml --out {T}/r", "preprocess sweeps take faces"),
    ("run {H}/sweep_wobble_nan.toml --out {T}/r", "config.sweep.style.wobble: value nan out of range"),
    ("run {H}/latin1.toml --out {T}/r", "latin1.toml: not UTF-8, as TOML must be (byte 11"),
    ("run {H}/sweep_yaw_nan.toml --out {T}/r", "config.sweep.view.yaw: expected a finite number"),
    ("run {T}/million.toml --out {T}/r", "1,000,000 cells exceed the limit of 20,000"),
    ("evaluate {T}/paper.png --border 0.5", "--border: 0.5 not in 0..0.45"),
    ("evaluate {T}/signature_only.png", "signature_only.png: image is not a readable image"),
    ("render sphere-482 -o {T}/x.png --texture paper={T}/signature_only.png", "texture is not a readable image"),
    ("line-truth sphere-482 --crease-angle nan", "--crease-angle: value nan out of range"),
    ("validate-likeness --references {H} --out {T}/v --width 8", "8x768 not within 16..8192"),
    ("tune sphere-482 --reference {T}/paper.png --width 20000 --out {T}/t", "20000x768 not within 512..8192"),
    ("tune sphere-482 --reference {T}/paper.png -o {T}/t", "paper.png: 32x32 px at the feature scale (at most 512 px a side): too small or too narrow"),
    ("tune sphere-482 --reference {T}/paper.png --trials 100000000 -o {T}/t", "--trials: 100,000,000 trials exceed the limit"),
    ("tune sphere-482 --reference {T}/blank -o {T}/t", "blank.png: no ink on it (coverage 0)"),
    ("profile-references {T}/blank -o {T}/p.json", "blank.png: no ink on it (coverage 0)"),
    ("profile-references {T}/nosuch -o {T}/p.json", "nosuch: references folder not found"),
    ("profile-references {T}/few -o {T}/p.json", "1 reference painting(s): at least 5 are needed"),
    ("profile-references {T}/twice -o {T}/p.json", "b.png: the same painting as a.png"),
    ("evaluate {T}/paper.png --references {T}/few", "1 reference painting(s): at least 5 are needed"),
]


@pytest.fixture()
def scratch(tmp_path: Path) -> Path:
    (tmp_path / "a-file").write_text("not a folder")
    (tmp_path / "folder.obj").mkdir()
    (tmp_path / "signature_only.png").write_bytes(bytes.fromhex("89504e470d0a1a0a"))  # a PNG cut after 8 bytes
    cv2.imwrite(str(tmp_path / "paper.png"), np.full((32, 32, 3), 230, np.uint8))
    (tmp_path / "blank").mkdir()
    cv2.imwrite(str(tmp_path / "blank" / "blank.png"), np.full((128, 128, 3), 230, np.uint8))
    inked = np.full((128, 128, 3), 235, np.uint8)
    for k in range(6):  # a few brush-like strokes: a painting as far as a profile can tell
        cv2.line(inked, (10 + 18 * k, 12), (30 + 12 * k, 115), (25, 25, 25), 3 + k)
    for folder, names in (("few", ["one.png"]), ("twice", ["a.png", "b.png"])):
        (tmp_path / folder).mkdir()
        for name in names:
            cv2.imwrite(str(tmp_path / folder / name), inked)
    values = ", ".join(str(i % 100 / 100) for i in range(1_000_000))
    (tmp_path / "million.toml").write_text(f'meshes = ["sphere-482"]\n[sweep]\n"style.wobble" = [{values}]\n')
    return tmp_path


def _tree(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


@pytest.mark.parametrize("argv, expected", CASES, ids=[c[0].split("{T}")[0][:60] + str(i) for i, c in enumerate(CASES)])
def test_hostile_input_is_one_error_line(capfd, monkeypatch, scratch, argv, expected):
    monkeypatch.chdir(scratch)  # a relative results/ folder, if any were made, would land here
    before = _tree(scratch)
    args = argv.format(H=HOSTILE, T=scratch).split()
    start = time.perf_counter()
    try:
        code = main(args)
    except SystemExit as exc:  # argparse's own errors leave through exit()
        code = exc.code
    elapsed = time.perf_counter() - start
    # capfd: the process's own stderr, so a library's C-level message counts as a line too
    err = [line for line in capfd.readouterr().err.splitlines() if line.strip()]
    assert code == 2, err
    assert len(err) == 1 and err[0].startswith("sumie: error: "), err
    assert expected.format(T=scratch) in err[0], err[0]
    assert "Traceback" not in err[0]
    assert _tree(scratch) == before  # nothing written, not even a temporary or an empty folder
    assert elapsed < SECONDS


def test_valid_mtl_forms_are_accepted(tmp_path):
    # Several libraries on one mtllib line, and map_Kd options before the name, are valid OBJ/MTL.
    from toolkit.mesh.io import load_mesh

    cv2.imwrite(str(tmp_path / "ok.png"), np.full((8, 8, 3), 128, np.uint8))
    (tmp_path / "a.mtl").write_text("newmtl a\nKd 1 1 1\n")
    (tmp_path / "b.mtl").write_text("newmtl b\nmap_Kd -s 1 1 1 -o 0 0 ok.png\n")
    (tmp_path / "m.obj").write_text("mtllib a.mtl b.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                                    "usemtl b\nf 1/1 2/2 3/3\n")
    mesh = load_mesh(tmp_path / "m.obj")
    assert mesh.texture is not None and mesh.texture.shape == (8, 8, 3)


def test_a_truncated_jpeg_is_scored_with_a_warning_and_no_decoder_line(capfd, tmp_path):
    """Our warning is the one line: libjpeg prints its own ("Premature end of JPEG file") to the
    process's stderr, past OpenCV's log level."""
    from toolkit.evaluation.references import read_image

    noise = np.random.default_rng(0).integers(0, 255, (256, 256, 3), dtype=np.uint8)
    ok, data = cv2.imencode(".jpg", noise)
    (tmp_path / "cut.jpg").write_bytes(data.tobytes()[: int(len(data) * 0.7)])  # headers intact, rows missing
    capfd.readouterr()
    with pytest.warns(UserWarning, match="truncated JPEG"):
        cut = read_image(tmp_path / "cut.jpg")
    assert capfd.readouterr().err == ""
    whole = cv2.imdecode(data, cv2.IMREAD_COLOR)[:, :, ::-1]
    assert cut.shape == whole.shape and np.array_equal(cut[:64], whole[:64])  # the rows it has
    assert (cut[-16:] == cut[-1, -1]).all()  # and grey for the rest, as libjpeg ends a file cut short
    print("after", file=sys.stderr)  # the process's stderr works again
    assert capfd.readouterr().err == "after\n"


def test_an_unreadable_gltf_is_one_line_and_no_reader_noise(capfd, tmp_path):
    """open3d's reader prints its own warning to stdout (the process's, not Python's): the
    error must still be the only line the user sees."""
    code = main(["render", str(HOSTILE / "empty.gltf"), "-o", str(tmp_path / "x.png")])
    out, err = capfd.readouterr()
    assert code == 2
    assert [line for line in err.splitlines() if line.strip()] == [
        f"sumie: error: {HOSTILE / 'empty.gltf'}: mesh is empty or cannot be read"]
    assert out.strip() == "", out
