"""What ``gazeexport evaluate`` runs: the seed paper's Table 1 and Figures 2-3 redone, under an honest protocol too.

``evaluate`` (all randomness from one seed; torch deterministic, so the same seed, data and thread count give the
same files):

1. Real windows: gan.data.windows' blink-aware windows (300 frames, 5 s, every 60 frames) of every usable participant.
2. Synthetic sets, conditions drawn as the paper's code drew them (every trait's bin uniform): each trait model
   ``windows`` per bin; the joint model 3 x ``windows`` with all five bins uniform (so most of its 243 codes are
   ones no participant has). Beyond the paper: the joint model again with codes drawn from the real windows' (the
   distribution the real test windows have), and the procedural baseline (gan.evaluation.baseline, no personality),
   3 x ``windows`` each.
3. The measures (gan.evaluation.measures) under both classifier protocols: "paper", one random split with
   ``test_fraction`` for test (the paper's code held out 1 %, half of it for validation), whose test windows overlap
   training windows of the same participants; "participant-disjoint", ``folds`` grouped folds.
4. Realism as a viewer sees it (realism_report: the recordings in the animation view, each model's windows as its
   exported file plays them): the joint model with data codes, ``others`` (e.g. the other shipped set) and the
   baseline against the real windows (the two-sample test also against the well-tracked ones); ``TRACE_S``
   traces of a recording and of each joint model, seen so too.
5. The targets (gan.evaluation.targets) and the report (gan.evaluation.report).

Only this module samples models.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from gazeexport.core.errors import InputError

from ..data.animation_view import animation_view
from ..data.labels import CONDITIONINGS, JOINT, TRAITS, class_bins, code, joint_class
from ..data.saccades import RATE_HZ
from ..data.windows import WELL_TRACKED, labels_for, load_recordings, make_windows
from ..sampling import Model, as_played, sample, sample_windows
from . import baseline, figures, measures, realism_report, report, targets
from .classifier import participant_folds, random_split
from .measures import JOINT_SETS, SyntheticSet

TRACE_S = 10.0


@dataclass
class EvalConfig:
    windows: int = 1000  # synthetic windows per trait bin (joint model and baseline: 3 x)
    seed: int = 0
    epochs: int = 30  # classifier epochs per training
    folds: int = 5  # participant-disjoint folds (at most one per participant)
    test_fraction: float = 0.1  # the paper protocol's random test share


def load_models(path: Path) -> dict[str, Model]:
    """The models to evaluate: one checkpoint, or every one of joint, O, C, E, A, N in a folder."""
    from ..sampling import load_model

    path = Path(path)
    if not path.is_dir():
        model = load_model(path)
        return {model.name: model}
    found = [name for name in CONDITIONINGS if (path / f"{name}.json").is_file()]
    if not found:
        raise InputError(f"{path} holds no checkpoint named joint, {', '.join(TRAITS)} (NAME.json + NAME.safetensors)")
    models = {name: load_model(path / name) for name in found}
    for name, model in models.items():
        if model.name != name:
            raise InputError(f"{path / name}.json is the {model.name} model, not the {name} model")
    return models


def evaluate(
    data: Path,
    models: dict[str, Model],
    config: EvalConfig,
    progress: bool = True,
    log=print,
    others: dict[str, Model] | None = None,
) -> dict[str, bytes]:
    """Run the whole evaluation; returns {file name: bytes} of the report folder. ``others``: more
    joint models (by name, e.g. the other shipped set) for the realism comparison."""
    if config.windows < 1 or config.epochs < 1 or config.folds < 2 or not 0 < config.test_fraction < 1:
        raise InputError(
            f"windows and epochs must be at least 1, folds at least 2 and the test fraction in (0, 1), not {config}"
        )
    started = time.perf_counter()
    recordings, summary = load_recordings(data)
    for line in summary.lines():
        log(line)
    real, bins, owners = make_windows(recordings)
    participants = np.unique(owners)
    if len(participants) < 2:
        raise InputError(
            f"the participant-disjoint protocol needs at least 2 participants; {data} has {len(participants)}"
        )
    folds = min(config.folds, len(participants))
    log(f"{len(real)} real windows from {len(participants)} participants; models: {', '.join(models)}")
    fitted = baseline.fit(recordings, real)
    sets = _synthetic(models, fitted, bins, config, progress)
    joint_classes = np.unique(labels_for(bins, JOINT))
    protocols = _protocols(real, bins, owners, joint_classes, sets, config, folds, progress)
    log("detecting events (raw and filtered)")
    events = measures.events(real, sets, progress)
    metrics = {
        "config": asdict(config) | {"folds_used": folds},
        "threads": torch.get_num_threads(),
        "data": {
            "used": summary.used,
            "skipped": {str(k): v for k, v in summary.skipped.items()},
            "windows": len(real),
            "joint_classes": joint_classes.tolist(),
        },
        "models": {
            name: {"epochs_done": model.meta.get("epochs_done"), "git_revision": model.meta.get("git_revision")}
            for name, model in models.items()
        },
        "synthetic_sets": {name: len(s.windows) for name, s in sets.items()},
        "baseline": fitted.summary(),
        "paper": targets.PAPER,
        "protocols": protocols,
    } | _measured(real, bins, sets, events, config)
    log("realism as a viewer sees it")
    return _report_files(metrics, recordings, real, bins, owners, sets, events, models, others or {}, config, started)


def _protocols(
    real, bins, owners, joint_classes, sets: dict[str, SyntheticSet], config: EvalConfig, folds: int, progress: bool
) -> dict[str, dict]:
    """measures.protocol's scores under the paper's random split and under ``folds`` participant-disjoint
    folds, by protocol name."""
    splits = {
        "paper": [random_split(len(real), config.test_fraction, config.seed)],
        "participant-disjoint": participant_folds(owners, folds, config.seed),
    }
    return {
        name: measures.protocol(
            name, chosen, real, bins, owners, joint_classes, sets, config.epochs, config.seed, progress
        )
        for name, chosen in splits.items()
    }


def _measured(real, bins, sets: dict[str, SyntheticSet], events: dict, config: EvalConfig) -> dict:
    """The metrics of the measures beside the classifier's: blink rates, spread, mean-curve movement, event
    distributions."""
    return {
        "blink_rates": measures.blink_rates(real, bins, sets),
        "spread": measures.spread(real, bins, sets),
        "mean_curve_movement": measures.curve_movement(real, bins, sets, config.windows, config.seed),
        "distributions": measures.distributions(events, bins, sets),
    }


def _report_files(
    metrics: dict,
    recordings,
    real,
    bins,
    owners,
    sets: dict[str, SyntheticSet],
    events: dict,
    models: dict[str, Model],
    others: dict[str, Model],
    config: EvalConfig,
    started: float,
) -> dict[str, bytes]:
    """Complete ``metrics`` with the realism comparison, the targets and the wall time since ``started`` (a
    time.perf_counter()), and make the report folder's files from them."""
    sources = _realism_sources(bins, sets, models, others, config)
    well_tracked = realism_report.well_tracked_reference(recordings)
    metrics["realism"] = realism_report.compare(real, bins, owners, sources, config.seed, well_tracked=well_tracked)
    metrics["targets"] = targets.judge(metrics)
    files = report.figure_files(real, bins, sets, events, metrics["blink_rates"], config.windows, config.seed)
    files["eval_traces.png"] = figures.traces(_traces(recordings, models, others, config))
    metrics["wall_time_s"] = round(time.perf_counter() - started, 1)  # from reading the data to the last figure
    files["report.md"] = report.markdown(metrics).encode()
    files["metrics.json"] = report.metrics_json(metrics)
    return files


def _synthetic(
    models: dict[str, Model], fitted: baseline.Baseline, bins: np.ndarray, config: EvalConfig, progress: bool
) -> dict[str, SyntheticSet]:
    """{set name: SyntheticSet}: the trait models present, the joint sets, the baseline; bins: the real windows'."""
    n = config.windows
    sets = {}
    names = [name for name in TRAITS if name in models] + (list(JOINT_SETS) if "joint" in models else []) + ["baseline"]
    for name in tqdm(names, desc="synthetic windows", disable=not progress, leave=False):
        rng = np.random.default_rng([config.seed, 1, names.index(name)])
        if name in TRAITS:
            requested = np.full((3 * n, 5), -1)
            requested[:, TRAITS.index(name)] = np.repeat(np.arange(3), n)
            windows = sample_windows(models[name], requested[:, TRAITS.index(name)], rng)
        elif name in JOINT_SETS:
            requested = (
                rng.integers(0, 3, size=(3 * n, 5)) if name == "joint" else bins[rng.integers(len(bins), size=3 * n)]
            )
            windows = sample_windows(models["joint"], labels_for(requested, JOINT), rng)
        else:
            requested = np.full((3 * n, 5), -1)
            windows = baseline.sample(fitted, 3 * n, rng)
        sets[name] = SyntheticSet(name, windows, requested)
    return sets


def _realism_sources(
    bins, sets: dict[str, SyntheticSet], models: dict[str, Model], others: dict[str, Model], config: EvalConfig
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """realism_report's sources: the joint model with data codes, each of ``others`` (3 x ``windows``, data
    codes), both as played, and the baseline in the animation view (given random real windows' bins),
    {name: (windows, bins)}."""
    rng = np.random.default_rng([config.seed, 2])
    sources = {}
    if "joint-data" in sets:
        joint = sets["joint-data"]
        sources[f"evaluated ({models['joint'].checkpoint.architecture.kind})"] = (
            as_played(models["joint"], joint.windows),
            joint.bins,
        )
    for name, model in others.items():
        drawn = bins[rng.integers(len(bins), size=3 * config.windows)]
        sources[name] = (as_played(model, sample_windows(model, labels_for(drawn, JOINT), rng)), drawn)
    pooled = sets["baseline"].windows
    sources["baseline"] = (animation_view(pooled), bins[rng.integers(len(bins), size=len(pooled))])
    return sources


def _traces(
    recordings, models: dict[str, Model], others: dict[str, Model], config: EvalConfig
) -> dict[str, np.ndarray]:
    """``TRACE_S`` of a recording (the middle one of its stretches with no tracker loss at all, from the first
    recording that has one) in the animation view and of each joint model (the recording's code, the config's
    seed) as played."""
    frames = int(TRACE_S * RATE_HZ)
    result = {}
    for recording in recordings:
        clear = np.flatnonzero(np.convolve(~recording.excluded_by(WELL_TRACKED), np.ones(frames), "valid") == frames)
        if len(clear):
            start = clear[len(clear) // 2]
            name = f"participant {recording.participant} ({code(recording.bins)})"
            result[name] = animation_view(recording.features[start : start + frames])
            label = joint_class(recording.bins)
            break
    else:
        label = 0
    joint = {"evaluated": models["joint"]} if "joint" in models else {}
    for name, model in (joint | others).items():
        track = sample(model, label, (frames - 1) / RATE_HZ, config.seed)
        result[f"{name} ({code(class_bins(label))})"] = as_played(model, track.frames()[None])[0]
    return result
