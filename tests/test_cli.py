"""The CLI: each bad input gives exit status 2 and one error line naming the file or key."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.cli.main import main


def _run(capsys, *argv):
    code = main(list(argv))
    err = capsys.readouterr().err.strip().splitlines()
    return code, err


@pytest.fixture()
def bad_files(tmp_path):
    files = {
        "empty.obj": "",
        "garbage.ply": "this is not a mesh \x00\x01\x02",
        "nan.obj": "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n",
        "index.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
        "degenerate.obj": "v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\n",
        "escape.obj": "mtllib ../outside.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    }
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    (tmp_path / "notex.mtl").write_text("newmtl m\nmap_Kd missing.png\n")
    (tmp_path / "notex.obj").write_text("mtllib notex.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                                        "usemtl m\nf 1/1 2/2 3/3\n")
    return tmp_path


@pytest.mark.parametrize("filename, message", [
    ("missing.obj", "file not found"),
    ("empty.obj", "file is empty"),
    ("garbage.ply", "cannot be read"),
    ("nan.obj", "NaN"),
    ("index.obj", "out of range"),
    ("degenerate.obj", "all faces are degenerate"),
    ("escape.obj", "leaves the mesh's folder"),
    ("notex.obj", "texture 'missing.png' is missing"),
])
def test_bad_mesh_files(capsys, bad_files, filename, message):
    path = bad_files / filename
    code, err = _run(capsys, "render", str(path), "-o", str(bad_files / "out.png"))
    assert code == 2
    assert len(err) == 1 and str(path) in err[0] and message in err[0]
    assert not (bad_files / "out.png").exists()


@pytest.mark.parametrize("argv, message", [
    (["render", "no-such-mesh", "-o", "x.png"], "no-such-mesh: unknown catalogue mesh"),
    (["render", "sphere-482", "-o", "x.png", "--set", "nope=1"], "style.nope: unknown style key"),
    (["render", "sphere-482", "-o", "x.png", "--set", "wobble=1.5"], "style.wobble: value 1.5 out of range"),
    (["render", "sphere-482", "-o", "x.png", "--set", "tone_form=max"], "style.tone_form: value 'max' not one of"),
    (["render", "sphere-482", "-o", "x.png", "--set", "culling=maybe"], "style.culling: cannot parse"),
])
def test_bad_names_and_values(capsys, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    code, err = _run(capsys, *argv)
    assert code == 2 and len(err) == 1 and message in err[0]


def test_render_writes_requested_size(capsys, tmp_path):
    import cv2

    out = tmp_path / "s.png"
    assert main(["render", "sphere-482", "-o", str(out), "--width", "96", "--height", "64",
                 "--set", "cel_shader=false"]) == 0
    image = cv2.imread(str(out))
    assert image.shape == (64, 96, 3)
    assert 40 < image.mean() < 250  # paper and ink, neither blank nor black


def test_bench_prints_median_per_mesh(capsys):
    assert main(["bench", "sphere-482", "--frames", "3", "--warmup", "1", "--width", "64", "--height", "48"]) == 0
    out = capsys.readouterr().out
    assert "sphere-482" in out and "482 vertices" in out
    median = float(out.split("median")[1].split("ms")[0])
    assert median > 0


def test_user_png_replaces_a_procedural_texture(capsys, tmp_path):
    import cv2

    black = tmp_path / "black.png"
    cv2.imwrite(str(black), np.zeros((16, 16, 3), np.uint8))
    out = tmp_path / "o.png"
    assert main(["render", "sphere-482", "-o", str(out), "--width", "64", "--height", "48",
                 "--texture", f"paper={black}"]) == 0
    assert cv2.imread(str(out))[0, 0].max() <= 2  # the paper background is now the user's black
    code, err = _run(capsys, "render", "sphere-482", "-o", str(out), "--texture", f"paper={tmp_path / 'no.png'}")
    assert code == 2 and "texture file not found" in err[0]
    code, err = _run(capsys, "render", "sphere-482", "-o", str(out), "--texture", f"wood={black}")
    assert code == 2 and "expected NAME=PATH" in err[0]


def test_evaluate_json_has_one_object_per_image(capsys, tmp_path):
    import json

    import cv2

    img = np.full((60, 80, 3), 235, np.uint8)
    img[20:40, 10:70] = 20  # one dark stroke on paper
    path = tmp_path / "stroke.png"
    cv2.imwrite(str(path), img)
    assert main(["evaluate", str(path), str(path), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert list(result) == [str(path)]  # keyed by image (the same path twice is one key)
    row = result[str(path)]
    assert row["coverage"] == pytest.approx(20 * 60 / (60 * 80), abs=0.02)
    assert row["stroke_count"] == 1 and 0 <= row["tone_emd_median"] <= 1
    # A flat black bar on white is no painting: far from every reference, so outside them.
    assert 0.0 <= row["painting_likeness"] <= 0.1 and row["inside_references"] == 0.0


def test_building_the_parser_imports_no_stage():
    # Start-up: `sumie render` paid for scikit-image, Optuna and Dask when a subcommand's
    # register() imported its stage (the tune command's default keys came from the tuning module).
    import subprocess
    import sys

    code = ("import sys; from toolkit.cli.main import build_parser; build_parser(); "
            "print(' '.join(m for m in ('skimage', 'scipy', 'moderngl', 'optuna', 'distributed', 'open3d', "
            "'pymeshlab', 'cv2') if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == ""


def test_a_built_in_command_gets_only_the_built_in_parsers_and_the_rest_all():
    # Start-up: every render built the parsers of all 17 commands (argparse's gettext lookups
    # and the command modules' imports, 10-15 ms); a command main.py defines builds those alone.
    from toolkit.cli.main import build_parser, command_name

    def commands(parser):
        return set(next(a for a in parser._actions if a.dest == "command").choices)

    everything = commands(build_parser(None))
    assert commands(build_parser("render")) == {"meshes", "textures", "render", "bench"} < everything
    assert commands(build_parser("run")) == everything == commands(build_parser("no-such-command"))
    assert command_name(["-v", "-q", "render", "-o", "x.png"]) == "render" and command_name(["--version"]) is None
    assert command_name(["--help", "render"]) is None and command_name(["render", "--help"]) == "render"
    args = build_parser("render").parse_args(["render", "bunny", "-o", "x.png", "--width", "64"])
    assert (args.mesh, args.width, args.func.__name__) == ("bunny", 64, "cmd_render")


@pytest.mark.parametrize("argv", [["run", "c.toml"], ["tune", "bunny", "--reference", "p.png"],
                                  ["validate-likeness", "--references", "refs"]])
def test_every_command_that_writes_a_folder_takes_o_as_the_others_do(argv):
    # A new user's `sumie run c.toml -o DIR` was refused: render, compare, animate ... take -o.
    from toolkit.cli.main import build_parser

    assert build_parser(argv[0]).parse_args([*argv, "-o", "somewhere"]).out == "somewhere"


@pytest.mark.parametrize(("mesh", "preset", "unwanted"), [
    ("sphere-482", "faithful", "skimage scipy cv2 PIL toolkit.cli.run logging"),
    ("sphere-482", "ink", "skimage scipy cv2 PIL toolkit.cli.run logging"),
    ("sphere-58082", "ink", "skimage scipy cv2 PIL toolkit.cli.run logging")])
def test_rendering_a_catalogue_mesh_with_warm_caches_imports_no_image_library(tmp_path, mesh, preset, unwanted):
    # Start-up: sphere-482 rebuilt its orange-peel texture (and imported scikit-image and SciPy
    # for one blur) at every start, 0.58 s against 0.36 s from the texture cache. The ink preset
    # imported SciPy for the screen hull and the thin-part search of a closed mesh: 0.77 s -> 0.51.
    # The PNG writer imported OpenCV (50 ms of a 0.54 s faithful start), and so did the ink
    # preset's screen hull. Setting up the loggers imported logging (7 ms) for commands that log nothing.
    # A mesh above HULL_FROM vertices computed its 3D hull by SciPy at every ink start (0.7 s
    # on the 855k airplane); it is cached now.
    import subprocess
    import sys

    code = (f"import sys; from toolkit.cli.main import main; main(['render', '{mesh}', '-o', sys.argv[1], "
            f"'--width', '64', '--height', '48', '--preset', '{preset}']); "
            f"print('MODULES:' + ' '.join(m for m in {unwanted.split()!r} if m in sys.modules))")
    for _ in range(2):  # the first run fills the caches
        proc = subprocess.run([sys.executable, "-c", code, str(tmp_path / "x.png")], capture_output=True, text=True,
                              check=True)
    assert proc.stdout.strip().splitlines()[-1] == "MODULES:"


@pytest.mark.parametrize(("flags", "shown"), [([], False), (["-v"], True), (["-v", "-q"], False)])
def test_verbosity_reaches_the_preprocessing_log_made_after_it_was_set(tmp_path, flags, shown):
    # The loggers are configured when the first is made (toolkit.log), so a command that logs
    # nothing does not import logging; -v must still show each step as a "sumie: " line.
    import subprocess
    import sys

    code = ("import sys; from toolkit.cli.main import main; "
            "sys.exit(main(sys.argv[1:]))")
    out = tmp_path / "cow.ply"
    proc = subprocess.run([sys.executable, "-c", code, *flags, "preprocess", "cow", str(out), "--step",
                           "decimate:ratio=0.5", "--no-cache"], capture_output=True, text=True, check=True)
    steps = [line for line in proc.stderr.splitlines() if line.startswith("sumie: decimate: ")]
    assert len(steps) == (1 if shown else 0), proc.stderr


def test_output_into_a_closed_pipe_is_quiet():
    # `sumie meshes | head -2`: the reader left early, and the listing died on a BrokenPipeError traceback.
    import os
    import subprocess
    import sys

    read, write = os.pipe()
    os.close(read)  # the reader is gone before the first line
    code = "import sys; from toolkit.cli.main import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.run([sys.executable, "-c", code, "meshes"], stdout=write, stderr=subprocess.PIPE, text=True)
    os.close(write)
    assert (proc.returncode, proc.stderr) == (141, "")


def test_a_configs_seed_renders_as_its_cells_do(tmp_path):
    # `sumie render MESH --config best.toml` ignored the config's seed: a tune or run at seed 7
    # was re-rendered on seed 0's paper and brushes, another image than the trial's.
    import toolkit
    from toolkit.images import read_rgb

    config = tmp_path / "best.toml"
    config.write_text('seed = 7\npreset = "faithful"\n[style]\nwobble = 0.3\n')
    size = ["--width", "160", "--height", "120"]
    assert main(["render", "sphere-482", "-o", str(tmp_path / "c.png"), "--config", str(config), *size]) == 0
    assert main(["render", "sphere-482", "-o", str(tmp_path / "s.png"), "--seed", "7", "--preset", "faithful",
                 "--set", "wobble=0.3", *size]) == 0
    seven = toolkit.render("sphere-482", style={"wobble": 0.3}, preset="faithful", width=160, height=120, seed=7).image
    zero = toolkit.render("sphere-482", style={"wobble": 0.3}, preset="faithful", width=160, height=120, seed=0).image
    assert not np.array_equal(seven, zero)  # the seed shows in the paper
    assert np.array_equal(read_rgb(tmp_path / "c.png"), seven) and np.array_equal(read_rgb(tmp_path / "s.png"), seven)


def test_textures_are_written_for_a_seed(tmp_path):
    from toolkit.images import read_rgb
    from toolkit.mesh import textures

    assert main(["textures", "-o", str(tmp_path), "--seed", "7"]) == 0
    assert np.array_equal(read_rgb(tmp_path / "paper.png"), textures.paper(7))
    assert not np.array_equal(textures.paper(7), textures.paper(0))
    with pytest.raises(SystemExit) as exit_:  # an argparse error: one line, status 2
        main(["textures", "-o", str(tmp_path), "--seed", "-1"])
    assert exit_.value.code == 2
