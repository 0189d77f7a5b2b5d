"""Configs and the runner: validation, an end-to-end tiny run, resume, workers, report."""

from __future__ import annotations

import csv
import re
import shutil
from pathlib import Path

import pytest
from support import TIMING, TINY

from toolkit.errors import ToolkitError
from toolkit.experiment.config import expand, load_experiment
from toolkit.experiment.engines import Engine
from toolkit.experiment.runner import report_for, run_experiment

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"


@pytest.mark.parametrize("path", sorted(EXPERIMENTS.glob("*.toml")), ids=lambda p: p.stem)
def test_every_shipped_config_validates(path):
    experiment = load_experiment(path)
    assert expand(experiment), "a config must have at least one cell"


@pytest.fixture()
def tiny(tmp_path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def _rows(out: Path) -> list[dict]:
    with (out / "metrics.csv").open() as f:
        return list(csv.DictReader(f))


def _run(folder: Path, text: str, name: str) -> list[dict]:
    """The metric rows of the config `text`, run from `folder`/`name`.toml into `folder`/`name`."""
    path = folder / f"{name}.toml"
    path.write_text(text)
    run_experiment(load_experiment(path), folder / name, quiet=True)
    return _rows(folder / name)


def _stable(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in TIMING} for r in rows]


def test_tiny_config_runs_end_to_end(tiny, tmp_path):
    out = tmp_path / "out"
    run_experiment(load_experiment(tiny), out, quiet=True)
    for name in ("config.toml", "manifest.json", "metrics.csv", "summary.md", "summary.csv", "summary.tex",
                 "README.md", "sheets/main.png", "charts/frame_ms-vs-edge_f1.png", "charts/frame_ms-vs-edge_f1.pdf"):
        assert (out / name).is_file(), name
    tex = (out / "summary.tex").read_text()
    assert "\\toprule" in tex and r"edge F1 $\uparrow$" in tex and r"frame time (ms) $\downarrow$" in tex
    assert "| edge F1 ↑ |" in (out / "summary.md").read_text()
    assert (out / "summary.csv").read_text().splitlines()[0].startswith("part,mesh,recipe,sweep:style.wobble")
    rows = _rows(out)
    assert len(rows) == 8  # 2 meshes x 2 recipes x 2 wobble values x 1 view
    for column in ("mesh", "recipe", "sweep:style.wobble", "faces", "frame_ms", "edge_f1", "ssim",
                   "back_face_leak", "tone_emd_median", "contour_breaks_per_100px"):
        assert column in rows[0]
    assert all(0.0 <= float(r["edge_f1"]) <= 1.0 for r in rows)


def test_a_style_without_lines_runs_to_its_metrics(tmp_path):
    # Outlines off in the faithful style: the lines-only render holds no ink, so the stroke and
    # edge metrics see nothing (this raised IndexError out of the stroke counts, ending the run).
    (row,) = _run(tmp_path, 'name = "nolines"\npreset = "faithful"\nmeshes = ["sphere-482"]\nrecipes = ["none"]\n'
                  "[render]\nwidth = 128\nheight = 96\nframes = 1\n[style]\nunlit_outline = 0.0\nlit_outline = 0.0\n",
                  "nolines")
    assert float(row["stroke_count"]) == 0.0 and float(row["edge_recall"]) == 0.0
    assert float(row["skeleton_px"]) == 0.0 and 0.0 <= float(row["ssim"]) <= 1.0


def test_interrupted_run_resumes_to_the_same_metrics(tiny, tmp_path):
    experiment = load_experiment(tiny)
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    run_experiment(experiment, whole, quiet=True)
    run_experiment(experiment, parts, quiet=True, limit=3)  # "killed" after 3 cells
    assert len(_rows(parts)) == 3
    run_experiment(experiment, parts, quiet=True)
    assert _stable(_rows(parts)) == _stable(_rows(whole))


def test_a_cell_file_that_holds_no_row_of_its_cell_is_run_again(tiny, tmp_path):
    # A cut-short or hand-edited cell file was a JSONDecodeError (or AttributeError) traceback
    # on every later resume of the run.
    experiment = load_experiment(tiny)
    out = tmp_path / "out"
    run_experiment(experiment, out, quiet=True)
    whole = _stable(_rows(out))
    first, second = sorted((out / "cells").glob("*.json"))[:2]
    first.write_text('{"broken')
    second.write_text("[1, 2]")
    with pytest.warns(UserWarning) as caught:
        run_experiment(experiment, out, quiet=True)
    assert sorted(str(w.message).split(":")[0] for w in caught) == sorted(map(str, (first, second)))
    assert "unreadable" in str(caught[0].message) + str(caught[1].message)
    assert "not this cell's row" in str(caught[0].message) + str(caught[1].message)
    assert _stable(_rows(out)) == whole


@pytest.mark.parametrize("text, message", [
    ("key,part\n", "not a metrics table: no mesh, recipe column"),
    ("key,part,mesh,recipe\n", "has no rows"),
    ("key,part,mesh,recipe,frame_ms\nab12,main,bunny\n", "line 2: not as many values as columns"),
    ("key,part,mesh,recipe\nab12,main,bunny,none,9\n", "line 2: not as many values as columns"),
    (b"\xff\xfe\x00", "not a metrics table ('utf-8' codec"),
])
def test_report_of_a_file_that_is_no_metrics_table_is_one_error(tmp_path, capsys, text, message):
    # Each was a traceback from deep in the tables (ValueError, KeyError, UnicodeDecodeError).
    from toolkit.cli.main import main

    (tmp_path / "config.toml").write_text('meshes = ["sphere-482"]\n')
    path = tmp_path / "metrics.csv"
    path.write_bytes(text) if isinstance(text, bytes) else path.write_text(text)
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"sumie: error: {path}: {message}"), err


def test_a_run_limited_to_no_cell_finishes_with_no_tables(tiny, tmp_path, capsys):
    # `--limit 0` in a new folder ended with "metrics.csv: has no rows" (a traceback before the
    # report read its table): nothing is finished, so there is nothing to tabulate yet.
    from toolkit.cli.main import main

    assert main(["run", str(tiny), "-o", str(tmp_path / "out"), "--limit", "0", "--quiet"]) == 0
    assert "0/" in capsys.readouterr().out and not (tmp_path / "out" / "summary.md").exists()
    assert main(["run", str(tiny), "-o", str(tmp_path / "out"), "--quiet"]) == 0  # and it resumes to the end
    assert (tmp_path / "out" / "summary.md").is_file()


def test_two_workers_equal_one(tiny, tmp_path):
    experiment = load_experiment(tiny)
    run_experiment(experiment, tmp_path / "w1", quiet=True)
    run_experiment(experiment, tmp_path / "w2", quiet=True, engine=Engine(workers=2))
    assert _stable(_rows(tmp_path / "w2")) == _stable(_rows(tmp_path / "w1"))


def test_report_rebuilds_from_metrics_csv_alone(tiny, tmp_path):
    out = tmp_path / "out"
    run_experiment(load_experiment(tiny), out, quiet=True)
    shutil.rmtree(out / "cells")
    (out / "summary.md").unlink()
    report_for(load_experiment(out / "config.toml"), out)
    assert "| sphere-482 | lowpoly-fix |" in (out / "summary.md").read_text()


@pytest.mark.parametrize("text, message", [
    ('meshes = ["bunny"]\nbogus = 1', "bogus: unknown key"),
    ('meshes = ["no-such"]', "unknown catalogue mesh 'no-such'"),
    ('meshes = ["no/such.obj"]', "config.meshes: mesh file 'no/such.obj' not found (paths are relative"),
    ('meshes = ["bunny"]\nrecipes = ["nope"]', "unknown recipe 'nope'"),
    ('meshes = ["bunny"]\n[style]\nwobble = 2.0', "config.style.wobble: value 2.0 out of range"),
    ('meshes = ["bunny"]\n[render]\nwidth = "big"', "render.width: expected int"),
    ('meshes = ["bunny"]\n[sweep]\n"style.nope" = [1]', "unknown style key"),
    ('meshes = ["bunny"]\n[[views]]\nroll = 3', "views[0].roll: unknown view key"),
    ('meshes = ["bunny"]\n[evaluation]\nmetrics = ["magic"]', "unknown metric group 'magic'"),
    ('meshes = [', "invalid TOML"),
])
def test_bad_configs_fail_naming_file_and_key(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ToolkitError, match=re.escape(message)) as info:
        load_experiment(path)
    assert str(path) in str(info.value)


def test_a_config_saved_with_a_byte_order_mark_loads(tmp_path):
    # Windows editors write one; tomllib read it as an invalid statement at line 1.
    marked, plain = tmp_path / "bom.toml", tmp_path / "plain.toml"
    marked.write_bytes(b"\xef\xbb\xbf" + TINY.encode())
    plain.write_text(TINY)
    assert load_experiment(marked).parts == load_experiment(plain).parts


def test_cli_run_reports_bad_config_in_one_line(tmp_path, capsys):
    from toolkit.cli.main import main

    path = tmp_path / "bad.toml"
    path.write_text('meshes = ["bunny"]\nbogus = 1')
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bogus" in err[0]


def test_a_mesh_that_fails_in_its_cell_is_named_with_the_cell_and_the_rest_is_kept(tmp_path, capsys):
    # The error's place was the cell's hash alone ("5088f8522b03096a: nan.obj: ..."): which cell?
    from toolkit.cli.main import main

    (tmp_path / "nan.obj").write_text("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "mixed.toml").write_text(f'meshes = ["sphere-482", "{tmp_path / "nan.obj"}"]\n[render]\nwidth = 64\n'
                                         'height = 48\nframes = 1\nwarmup = 0\n[evaluation]\nmetrics = ["tone"]\n')
    assert main(["run", str(tmp_path / "mixed.toml"), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    nan = re.escape(str(tmp_path / "nan.obj"))
    assert len(err) == 1 and re.fullmatch(rf"sumie: error: cell [0-9a-f]{{16}} \({nan}, main\): "
                                          rf"{nan}: line 2: vertex position is NaN or infinite", err[0]), err
    assert len(list((tmp_path / "out" / "cells").glob("*.json"))) == 1  # sphere-482's, for the resume


def test_seed_varies_the_paper_and_repeats_exactly(tmp_path):
    text = TINY.replace('meshes = ["sphere-482", "cartoon-airplane"]', 'meshes = ["sphere-482"]').replace(
        'recipes = ["none", "lowpoly-fix"]', 'recipes = ["none"]')
    rows = {}
    for seed in (0, 0, 7):
        rows.setdefault(seed, []).append(_stable(_run(tmp_path, f"seed = {seed}\n" + text, f"run-{seed}-{len(rows)}")))
    assert rows[0][0] == rows[0][1]  # same config and seed: the same numbers
    assert rows[7][0] != rows[0][0]  # another seed: other paper and brushes, other numbers


def test_face_sweep_records_the_budget_and_draws_the_pareto_chart(tmp_path):
    from toolkit.experiment.cells import lod_budget
    from toolkit.mesh.catalog import get_mesh

    rows = _run(tmp_path, 'meshes = ["sphere-482"]\n[sweep]\n"preprocess.faces" = [200, 400]\n'
                '[render]\nwidth = 96\nheight = 72\nframes = 1\nwarmup = 0\n'
                '[evaluation]\nmetrics = ["edges", "shading"]\n', "faces")
    out = tmp_path / "faces"
    assert [int(r["faces"]) for r in rows] == [200, 400]
    assert {float(r["budget_faces"]) for r in rows} == {float(lod_budget(get_mesh("sphere-482")))}
    assert (out / "charts" / "pareto-sphere-482.png").is_file()


@pytest.mark.parametrize("pair, why", [("frame_ms:edge_F1", "no column 'edge_F1' in metrics.csv"),
                                       ("frame_ms:ssim", "no row has numbers in both columns")])
def test_a_chart_that_cannot_be_drawn_says_why(tmp_path, pair, why):
    # A typo in report.charts gave no chart and no word: the run looked complete.
    from toolkit.report.build import write_charts

    rows = [{"mesh": "sphere-482", "recipe": "none", "frame_ms": 1.0, "edge_f1": 0.9, "ssim": ""}]
    with pytest.warns(UserWarning, match=re.escape(f"chart {pair!r} not drawn: {why}")):
        write_charts(tmp_path, rows, (pair,))
    assert not list((tmp_path / "charts").iterdir())


@pytest.mark.parametrize("name, problem", [("model.fbx", "unsupported format '.fbx'"),
                                           ("model", "no extension to tell the mesh format")])
def test_a_mesh_file_no_reader_takes_is_refused_when_the_config_is_read(tmp_path, name, problem):
    # It passed the config's checks and failed in its cell, mid-run; `model` was an "unknown catalogue mesh".
    mesh = tmp_path / name
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    config = tmp_path / "c.toml"
    config.write_text(f'meshes = ["{mesh}"]\n')
    with pytest.raises(ToolkitError, match=re.escape(f"config.meshes: '{mesh}': {problem}")):
        load_experiment(config)
