"""`sumie tune`: style parameters tuned towards a painting with Optuna, each trial one experiment
cell (so trials run on any engine, cached and resumable like every cell).

Two objectives, both minimised: the render's style distance to the target painting(s)
(`target_distance`, the continuous quantity `target_likeness` ranks: the conformal score
moves in steps of 1/19 and would starve the sampler) and its frame time. Geometric edge F1 is
a constraint: no lower than the starting style's unless `min_edge_f1` says otherwise. The
study lives in Optuna's journal file, so an interrupted tune resumes where it stopped.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.errors import ToolkitError
from toolkit.experiment.config import Cell, Experiment, cell_key, experiment_from_table
from toolkit.limits import cell_limit
from toolkit.rendering.presets import preset_style
from toolkit.rendering.style import LOOK_KEYS, STYLE_FIELDS
from toolkit.report.tune import SCORES

FEATURE_WIDTH = 512  # thumbnails at the likeness feature scale: the client re-scores them on other paintings


@dataclass(frozen=True)
class TuneSettings:
    """What to tune: a mesh or scene towards a painting (or a folder of them), over `keys`, with `fixed`
    style values, `trials` trials at width x height, sampler seeded by `seed`."""

    mesh: str
    reference: str
    trials: int = 40
    keys: tuple[str, ...] = LOOK_KEYS
    fixed: dict[str, Any] = field(default_factory=dict)
    width: int = 1024
    height: int = 768
    frames: int = 5
    seed: int = 0
    min_edge_f1: float | None = None  # None: the starting style's edge F1
    preset: str = "faithful"          # the style trials start from (the committed studies' base)

    @property
    def name(self) -> str:
        return f"{Path(self.mesh).stem}-{Path(self.reference).stem}"


def search_space(keys: tuple[str, ...]) -> dict[str, Any]:
    """Optuna distributions for style keys, from the ranges and choices style.py declares."""
    from optuna.distributions import CategoricalDistribution, FloatDistribution, IntDistribution

    space = {}
    for key in keys:
        if key not in STYLE_FIELDS:
            raise ToolkitError(f"--keys {key}", f"unknown style key (known: {', '.join(STYLE_FIELDS)})")
        f = STYLE_FIELDS[key]
        kind = f.type if isinstance(f.type, str) else f.type.__name__
        if kind == "bool":
            space[key] = CategoricalDistribution([False, True])
        elif "choices" in f.metadata:
            space[key] = CategoricalDistribution(list(f.metadata["choices"]))
        elif kind == "int":
            space[key] = IntDistribution(*(int(v) for v in f.metadata["range"]))
        else:
            space[key] = FloatDistribution(*(float(v) for v in f.metadata["range"]))
    return space


def tune_experiment(settings: TuneSettings) -> Experiment:
    """The experiment every trial is a cell of: the mesh, the target paintings, tone and edges."""
    if settings.trials > cell_limit():  # each trial is a cell: a study that could not end is refused
        raise ToolkitError("--trials", f"{settings.trials:,} trials exceed the limit of {cell_limit():,} "
                           "(SUMIE_MAX_CELLS raises it; a study resumes, so more trials can follow later)")
    if not 512 <= settings.width <= 8192 or not 16 <= settings.height <= 8192:
        raise ToolkitError("--width/--height", f"{settings.width}x{settings.height} not within 512..8192 x 16..8192 "
                           "(tuning renders at least 512 px wide: the likeness feature scale)")
    return experiment_from_table({
        "name": f"tune_{settings.name}", "seed": settings.seed, "meshes": [settings.mesh], "preset": settings.preset,
        "style": settings.fixed, "render": {"width": settings.width, "height": settings.height, "frames": settings.frames, "warmup": 1},
        "evaluation": {"metrics": ["tone", "edges"], "targets": str(settings.reference)},
        "report": {"thumbnail": FEATURE_WIDTH * settings.width // max(settings.width, settings.height),
                   "sheets": False, "charts": []}}, f"tune {settings.mesh}")


def trial_cell(experiment: Experiment, params: dict[str, Any]) -> Cell:
    """The cell that renders and scores one trial's style values."""
    from toolkit.experiment.config import subject_fingerprint

    part = experiment.parts[0]
    cell = Cell("tune", part.meshes[0], "none", preset_style(part.preset, **{**part.style, **params}), {}, {},
                {f"style.{k}": v for k, v in sorted(params.items())}, {})
    return replace(cell, key=cell_key(cell, subject_fingerprint(cell.mesh), experiment.fingerprint()))


def _sampler(settings: TuneSettings, asked: int):
    """A TPE sampler reseeded from (seed, trials asked so far): a resumed tune asks what an
    uninterrupted one would have asked at the same point."""
    from optuna.samplers import TPESampler

    seed = int(hashlib.sha256(f"{settings.seed}:{asked}".encode()).hexdigest()[:8], 16)
    return TPESampler(seed=seed, multivariate=True, n_startup_trials=min(10, max(2, settings.trials // 4)))


def open_study(settings: TuneSettings, out: Path):
    """The study in `out`/study.journal: created, or loaded to resume; a study of other settings
    is refused rather than mixed."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    journal = out / "study.journal"
    try:  # the storage replays the journal as it is made
        storage = JournalStorage(JournalFileBackend(str(journal)))
        study = optuna.create_study(study_name=settings.name, storage=storage, directions=["minimize", "minimize"],
                                    load_if_exists=True)
    except (ValueError, KeyError, AssertionError) as exc:  # a line no JSON record, or none Optuna knows (it asserts)
        raise ToolkitError(str(journal), f"not a readable study journal ({type(exc).__name__}: {exc}); move it "
                           "away to start the study again (finished trials in cells/ are reused)") from None
    signature = _signature(settings)
    if study.user_attrs.get("settings", signature) != signature:
        raise ToolkitError(str(out), "holds a study of other settings (mesh, reference, keys, size, seed); "
                           "use another --out")
    if "settings" not in study.user_attrs:
        study.set_user_attr("settings", signature)
    return study


def _signature(settings: TuneSettings) -> str:
    from toolkit.experiment.config import targets_fingerprint

    return hashlib.sha256(repr((settings.mesh, targets_fingerprint(settings.reference), settings.keys,
                                sorted(settings.fixed.items()), settings.width, settings.height, settings.frames,
                                settings.seed, settings.min_edge_f1)).encode()).hexdigest()[:16]


def trial_rows(session, experiment: Experiment, cells: list[Cell], out: Path, progress=None) -> list[dict]:
    """Rows of trial cells through an engine session; each finished cell is kept in `out`/cells
    (a resumed tune reuses it) with its thumbnail in `out`/renders."""
    from toolkit.experiment.runner import collect, finished_row

    done = {c.key: finished_row(out, c.key) for c in cells}
    todo = [c for c in cells if done[c.key] is None]
    if todo:
        collect(session.rows(todo), out, progress)
    if progress is not None:
        progress.update(len(cells) - len(todo))
    return [done[c.key] or finished_row(out, c.key) for c in cells]


def _tell(study, trial, row: dict, min_f1: float) -> None:
    """Record one trial: its scores as attributes, the edge-F1 constraint, its two objectives."""
    for key in ("target_distance", "target_likeness", "painting_likeness", "edge_f1", "frame_ms"):
        trial.set_user_attr(key, float(row[key]))
    trial.set_constraint("edge_f1", min_f1 - float(row["edge_f1"]))  # feasible when <= 0
    trial.set_user_attr("key", row["key"])
    study.tell(trial, [float(row["target_distance"]), float(row["frame_ms"])])


def _requeue_interrupted(study) -> None:
    """Trials an interrupted tune asked but never told: failed, and asked again with the same
    values (their cells, when they finished, are reused)."""
    import optuna

    for frozen in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study.tell(frozen.number, state=optuna.trial.TrialState.FAIL)
        study.enqueue_trial(frozen.params, skip_if_exists=False)


def run_tune(settings: TuneSettings, experiment: Experiment, out: Path, session, progress) -> tuple[Any, float]:
    """Run trials of `experiment` (`tune_experiment(settings)`) until `settings.trials` are
    complete; returns (study, min edge F1). Trial 0 is the starting style (the preset with
    `fixed`), so the front always holds it."""
    import optuna

    space = search_space(settings.keys)
    study = open_study(settings, out)
    start = {k: getattr(trial_cell(experiment, {}).style, k) for k in settings.keys}
    [baseline] = trial_rows(session, experiment, [trial_cell(experiment, start)], out)  # not a trial: no progress
    min_f1 = float(baseline["edge_f1"]) if settings.min_edge_f1 is None else settings.min_edge_f1
    if study.user_attrs.get("min_edge_f1") != min_f1:
        study.set_user_attr("min_edge_f1", min_f1)
    if not study.trials:
        study.enqueue_trial(start)
    _requeue_interrupted(study)
    complete = (optuna.trial.TrialState.COMPLETE,)
    progress.update(len(study.get_trials(deepcopy=False, states=complete)))
    while (done := len(study.get_trials(deepcopy=False, states=complete))) < settings.trials:
        study.sampler = _sampler(settings, len(study.trials))
        asked = [study.ask(space) for _ in range(min(session.size, settings.trials - done))]
        cells = [trial_cell(experiment, t.params) for t in asked]
        for trial, row in zip(asked, trial_rows(session, experiment, cells, out, progress)):
            _tell(study, trial, row, min_f1)
    return study, min_f1


def complete_trials(study, min_f1: float) -> list[dict]:
    """Complete trials as rows: values, scores, feasibility, the feasible Pareto front, and the
    best (most alike among feasible trials; ties to the faster)."""
    import optuna

    from toolkit.report.tune import pareto_front

    trials = [{"number": t.number, **t.params, **{k: t.user_attrs[k] for k in (*SCORES, "key")},
               "feasible": t.user_attrs["edge_f1"] >= min_f1}
              for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))]
    feasible = [t for t in trials if t["feasible"]] or trials
    front = set(pareto_front(np.array([[t["target_distance"], t["frame_ms"]] for t in feasible])).tolist())
    for i, t in enumerate(feasible):
        t["pareto"] = i in front
    for t in trials:
        t.setdefault("pareto", False)
    min(feasible, key=lambda t: (t["target_distance"], t["frame_ms"]))["best"] = True
    return trials


def likeness_elsewhere(thumbnails: dict[str, np.ndarray], targets: dict[str, dict], profile: dict) -> dict[str, dict]:
    """target_likeness of each render (start, best) to every other reference painting alone."""
    from toolkit.evaluation.likeness import likeness_to
    from toolkit.evaluation.references import describe_tone

    features = {name: describe_tone(image)[0]["features"] for name, image in thumbnails.items()}
    return {painting: {name: round(likeness_to(f, {painting: entry["features"]}, profile)["target_likeness"], 3)
                       for name, f in features.items()}
            for painting, entry in profile["images"].items() if painting not in targets}


def _generalises(elsewhere: dict[str, dict]) -> str:
    """How many other paintings the best style is more alike than the start, with the medians;
    'no other paintings' when the targets were all of them."""
    if not elsewhere:
        return "no other paintings (the targets are every reference)"
    improved = sum(v["best"] > v["start"] for v in elsewhere.values())
    return (f"{improved} of {len(elsewhere)} (median likeness {np.median([v['start'] for v in elsewhere.values()]):.3f}"
            f" -> {np.median([v['best'] for v in elsewhere.values()]):.3f})")


def best_config(settings: TuneSettings, experiment: Experiment, best: dict) -> str:
    """The best style as an experiment config (so `sumie run` and `render --config` take it)."""
    import tomli_w

    base = preset_style(settings.preset)
    style = {k: v for k, v in vars(trial_cell(experiment, {k: best[k] for k in settings.keys}).style).items()
             if v != getattr(base, k)}
    below = "" if best["feasible"] else " (no trial met the edge F1 constraint: the most alike of all)"
    return (f"# Tuned by sumie tune: {settings.mesh} towards {settings.reference}, trial {best['number']}{below}\n"
            + tomli_w.dumps({"name": f"tune_{settings.name}_best", "seed": settings.seed, "meshes": [settings.mesh],
                             "preset": settings.preset, "style": style, "render": {"width": settings.width, "height": settings.height}}))


def write_outputs(study, experiment: Experiment, settings: TuneSettings, out: Path, min_f1: float, *,
                  command: str, engine: str) -> dict:
    """trials.csv, pareto.png/.pdf, best.png, best.toml, summary.json and README.md in `out`."""
    import json

    from toolkit.evaluation.references import read_image
    from toolkit.experiment.worker import evaluation_profile
    from toolkit.files import write_text_atomic
    from toolkit.images import read_rgb
    from toolkit.report import tune as report

    trials = complete_trials(study, min_f1)
    start = next(t for t in trials if t["number"] == 0)
    best = next(t for t in trials if t.get("best"))
    thumbnails = {name: read_rgb(out / "renders" / f"{t['key']}.png") for name, t in (("start", start), ("best", best))}
    profile = evaluation_profile(experiment)
    elsewhere = likeness_elsewhere(thumbnails, profile["targets"], profile)
    report.write_trials(out, trials, list(settings.keys))
    report.write_pareto_chart(out, trials, f"{settings.mesh} towards {Path(settings.reference).name}")
    reference = Path(settings.reference)
    painting = reference if reference.is_file() else sorted(p for p in reference.iterdir() if p.name in profile["targets"])[0]
    report.write_sheet(out, read_image(painting), thumbnails["start"], thumbnails["best"])
    write_text_atomic(out / "best.toml", best_config(settings, experiment, best))
    summary = {"mesh": settings.mesh, "reference": reference.name, "command": command, "engine": engine,
               "trials": len(trials), "seed": settings.seed, "min_edge_f1": min_f1,
               "start": report.scores_row(start),
               "best": {**report.scores_row(best), "number": best["number"], "feasible": best["feasible"]},
               "best_params": {k: best[k] for k in settings.keys},
               "other_references": elsewhere,
               "generalises": _generalises(elsewhere)}
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=1, default=str))
    report.write_readme(out, summary)
    return summary
