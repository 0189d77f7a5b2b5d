"""`sumie tune`: trials through the cell machinery, resumable with the same trials, outputs
that other commands accept, and bad input as one line."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest

from toolkit.experiment.config import load_experiment

REFERENCES = Path(__file__).resolve().parents[2] / "shared" / "references"
PAINTING = REFERENCES / "15_dongqichang_bamboo_plum.jpg"
SMALL = ["--width", "512", "--height", "384", "--frames", "1", "--keys", "wobble,screen_edges,line_width"]


def _tune(out: Path, trials: int, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "toolkit", "tune", "sphere-482", "--reference", str(PAINTING),
                           "--trials", str(trials), "--out", str(out), "--quiet", *SMALL, *extra],
                          capture_output=True, text=True, check=False)


def _ink_sketch(folder: Path) -> Path:
    """A small synthetic ink drawing (dark strokes of several widths on light paper): a painting
    for the tests whose subject is the command's input handling, not the likeness (so they run
    where ../shared/references is absent, as in a clone placed anywhere)."""
    import cv2
    import numpy as np

    from toolkit.images import write_png

    rng = np.random.default_rng(3)
    image = np.full((300, 400), 236, np.uint8)
    for width in (2, 4, 7, 12):
        a, b = rng.integers(20, (380, 280), 2), rng.integers(20, (380, 280), 2)
        cv2.line(image, tuple(map(int, a)), tuple(map(int, b)), int(rng.integers(10, 90)), width)
    path = folder / "sketch.png"
    write_png(path, np.repeat(image[..., None], 3, axis=2))
    return path


def _trials(out: Path) -> list[dict]:
    with (out / "trials.csv").open() as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def tuned(tmp_path_factory) -> Path:
    if not PAINTING.is_file():
        pytest.skip("reference paintings not found")
    out = tmp_path_factory.mktemp("tune") / "whole"
    proc = _tune(out, 5)
    assert proc.returncode == 0, proc.stderr
    return out


def test_a_tune_writes_its_table_chart_sheet_and_best_config(tuned):
    for name in ("trials.csv", "pareto.png", "pareto.pdf", "best.png", "best.toml", "README.md", "study.journal",
                 "manifest.json"):
        assert (tuned / name).is_file(), name
    rows = _trials(tuned)
    assert [int(r["number"]) for r in rows] == [0, 1, 2, 3, 4]
    assert rows[0]["wobble"] == "0" and rows[0]["screen_edges"] == "False"  # trial 0 is the starting style
    best = [r for r in rows if r["key"] and float(r["target_distance"]) == min(
        float(x["target_distance"]) for x in rows if x["feasible"] == "True")]
    assert best, "the best trial is the most alike feasible one"
    assert any(r["pareto"] == "True" for r in rows)
    assert all(0.0 <= float(r["target_likeness"]) <= 1.0 for r in rows)


def test_the_best_config_is_an_experiment_config_and_renders(tuned, tmp_path):
    experiment = load_experiment(tuned / "best.toml")
    assert experiment.parts[0].meshes == ("sphere-482",)
    image = tmp_path / "best.png"
    proc = subprocess.run([sys.executable, "-m", "toolkit", "render", "sphere-482", "--config", str(tuned / "best.toml"),
                           "-o", str(image), "--width", "128", "--height", "96"], capture_output=True, text=True,
                          check=False)
    assert proc.returncode == 0 and image.is_file(), proc.stderr


def test_an_interrupted_tune_resumes_where_it_stopped(tuned, tmp_path):
    out = tmp_path / "parts"
    assert _tune(out, 3).returncode == 0   # stopped after 3 trials
    first = _trials(out)
    proc = _tune(out, 5)                   # the same command with the full count resumes
    assert proc.returncode == 0, proc.stderr
    rows = _trials(out)
    assert [int(r["number"]) for r in rows] == [0, 1, 2, 3, 4]
    assert rows[:3] == first  # the finished trials are kept, not re-run
    # Start-up trials (sampled at random from the seed) are those of an uninterrupted tune; later
    # ones follow measured frame times, so they may differ (README: tuning, determinism).
    assert [r["key"] for r in rows[:3]] == [r["key"] for r in _trials(tuned)[:3]]


@pytest.mark.parametrize("args, message", [
    (["--reference", "/no/such/painting.jpg"], "reference painting not found"),
    (["--keys", "wobble,shininess"], "unknown style key"),
    (["--width", "256"], "must be >= 512"),
    (["--min-edge-f1", "2"], "argument --min-edge-f1: must be in 0..1, got 2"),  # F1 is at most 1: no trial could
    (["--min-edge-f1", "nan"], "must be in 0..1, got nan"),
    (["--keys", "wobble", "--set", "wobble=0.5"], "--set wobble: also in --keys"),  # the trials overwrote it
])
def test_bad_tune_input_is_one_line(tmp_path, args, message):
    base = ["--reference", str(_ink_sketch(tmp_path))] if "--reference" not in args else []
    proc = subprocess.run([sys.executable, "-m", "toolkit", "tune", "sphere-482", "--trials", "2", "--out",
                           str(tmp_path / "o"), *base, *args], capture_output=True, text=True, check=False)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and message in lines[0], proc.stderr


def test_a_folder_of_other_settings_is_refused(tuned):
    proc = _tune(tuned, 5, "--seed", "7")
    assert proc.returncode == 2 and "holds a study of other settings" in proc.stderr


def test_a_scene_can_be_tuned(tmp_path):
    scene = Path(__file__).resolve().parents[1] / "meshes" / "scene_bamboo_bunnies.toml"
    out = tmp_path / "scene"
    proc = subprocess.run([sys.executable, "-m", "toolkit", "tune", str(scene), "--reference",
                           str(_ink_sketch(tmp_path)), "--trials", "2", "--out", str(out), "--quiet", *SMALL], capture_output=True, text=True,
                          check=False)
    assert proc.returncode == 0, proc.stderr
    assert len(_trials(out)) == 2 and load_experiment(out / "best.toml").parts[0].meshes == (str(scene),)


def test_tuning_towards_every_reference_leaves_no_other_painting_to_generalise_to():
    # `sumie tune --reference DIR` on the whole reference folder printed numpy warnings (median of
    # no paintings) and NaN in the summary line.
    import warnings

    from toolkit.experiment.tuning import _generalises

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert _generalises({}) == "no other paintings (the targets are every reference)"
        assert _generalises({"a": {"start": 0.1, "best": 0.3}, "b": {"start": 0.2, "best": 0.1}}) == \
            "1 of 2 (median likeness 0.150 -> 0.200)"


@pytest.mark.parametrize("journal", ["garbage{\n", '{"op_code": 99}\n'])
def test_a_study_journal_that_is_no_study_is_one_error_naming_it(tmp_path, journal):
    # Resuming over a journal edited or not written by Optuna was a JSONDecodeError (or Optuna's
    # "Should not reach" AssertionError) traceback.
    from toolkit.errors import ToolkitError
    from toolkit.experiment.tuning import TuneSettings, open_study

    (tmp_path / "study.journal").write_text(journal)
    settings = TuneSettings("sphere-482", str(_ink_sketch(tmp_path)), 2, ("wobble",), {})
    with pytest.raises(ToolkitError, match="not a readable study journal") as info:
        open_study(settings, tmp_path)
    assert str(tmp_path / "study.journal") in str(info.value)


def test_a_tune_whose_constraint_no_trial_meets_says_so(tmp_path):
    # Its best.toml was a trial below the edge F1 asked for, and nothing said so.
    out = tmp_path / "strict"
    proc = subprocess.run([sys.executable, "-m", "toolkit", "tune", "sphere-482", "--reference",
                           str(_ink_sketch(tmp_path)), "--trials", "2", "--out", str(out), "--quiet",
                           "--min-edge-f1", "1", "--width", "512", "--height", "64", "--frames", "1", "--keys", "wobble"],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert f"warning: {out}: no trial met edge F1 >= 1.000: best.toml is the most alike of all 2 trials" in proc.stderr
    assert "no trial met the edge F1 constraint" in (out / "best.toml").read_text().splitlines()[0]
    assert all(r["feasible"] == "False" for r in _trials(out))
