"""The strong realism test: boosted trees and a CNN against two real references, with controls.

Usage: python benchmarks/strong_realism.py [--data DIR] [--source NAME=MODELDIR ...] [--seed 0]
                                          [--cnn NAME ...] [--no-played] [--witness OUT.png]

References (gan.data.windows, 5 s windows every 5 s, in the animation view):
- ``well-tracked``: windows with no tracker loss at all (only the data's 50-500 ms blinks bridged);
- ``bridged``: gan.data.windows' training windows (losses up to 0.2 s bridged by interpolation).
Sources: each ``--source NAME=MODELDIR`` (default: the shipped ``events`` and ``paper`` sets) samples,
for every participant of the bridged reference, 60 s clips of that participant's code from
MODELDIR/joint (as many as cover the participant's windows), cut into 5 s windows that carry the
participant's id as their group, as a file exported at 60 fps plays them (gan.sampling.as_played: the event
model's as rendered, in the animation view; the paper model's gaze through the export's clean-up filter).
``NAME played`` is the same clips exported to .glb at 60 fps as ``sample`` writes them and read back with
gazeexport.animation.clip, so the synthetic side is also measured on what the file itself plays. The recordings
are seen through the animation view, which takes their tracker spikes and pupil noise out; the synthetic sets are
not viewed again.

Printed as markdown: the medians of gan.evaluation.rich_features.TABLE and the pupil pulses per minute for every
set; per reference, the boosted-tree and CNN two-sample accuracies (gan.evaluation.two_sample, 5 participant folds)
with the real-vs-real control beside them, and the two references against each other; the ten most
important features of the boosted test of each source against each reference, with the real and
synthetic medians. CNN tests run for the sources named by ``--cnn`` (default: the first source, played).
``--witness OUT.png`` also draws what the boosted test sees (gan.evaluation.two_sample.boosted_scores: the
first source as played, or as sampled with --no-played, against the well-tracked reference): the three
recorded windows it is surest are real, the three synthetic ones it is surest are synthetic, and the three
synthetic ones it takes most for real, as the tests see them.
"""

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from gan.data.animation_view import animation_view
from gan.data.labels import joint_class
from gan.data.windows import WELL_TRACKED, load_recordings, make_windows
from gan.evaluation import rich_features, two_sample
from gan.sampling import SHIPPED_SETS, as_played, load_model, sample
from gazeexport.animation.animate import animate
from gazeexport.animation.clip import read_clip
from gazeexport.core.rates import RATE_HZ
from gazeexport.writers.gltf import glb_bytes
from rigs import load_rig

REPO = Path(__file__).resolve().parents[1]
WINDOW = 300
CLIP_S = 60.0


def source(text: str) -> tuple[str, Path]:
    name, sep, folder = text.partition("=")
    if not sep or not name or not folder:
        raise argparse.ArgumentTypeError(f"expected NAME=MODELDIR, not {text!r}")
    return name, Path(folder)


def cut(frames: np.ndarray) -> np.ndarray:
    """(n, WINDOW, 4) consecutive windows of a (T, 4) clip."""
    count = len(frames) // WINDOW
    return frames[: count * WINDOW].reshape(count, WINDOW, 4)


def played(track, folder: Path, rig, clean: bool) -> np.ndarray:
    """(T, 4) what the .glb that ``sample`` writes for ``track`` plays, read back with gazeexport.animation.clip
    (a clean model's tracks animated as they are, as gazeexport.jobs does)."""
    path = folder / "clip.glb"
    path.write_bytes(glb_bytes(animate(track, rig, fps=RATE_HZ, smooth=not clean), rig))
    return read_clip(path).frames()


def synthetic(model, owners: np.ndarray, bins: np.ndarray, seed: int, with_played: bool):
    """({set name suffix: Windows}) clips for every participant's code, as played (gan.sampling.as_played) and
    as read back from the .glb."""
    rig = load_rig("reference")
    made = {"": ([], []), " played": ([], [])}
    with tempfile.TemporaryDirectory() as folder:
        for participant in np.unique(owners):
            count = int(np.sum(owners == participant))
            label = joint_class(tuple(int(b) for b in bins[owners == participant][0]))
            for clip in range(int(np.ceil(count * WINDOW / RATE_HZ / CLIP_S))):
                track = sample(model, label, CLIP_S, seed * 100_000 + int(participant) * 100 + clip)
                sides = [("", as_played(model, track.frames()[None])[0])]
                if with_played:
                    sides.append((" played", played(track, Path(folder), rig, model.tracks_are_clean)))
                for suffix, frames in sides:
                    windows = cut(frames)
                    made[suffix][0].append(windows)
                    made[suffix][1].append(np.full(len(windows), participant))
    return {suffix: two_sample.Windows(np.concatenate(w), np.concatenate(g)) for suffix, (w, g) in made.items() if w}


def medians(features: np.ndarray) -> dict[str, float]:
    """Median over windows of each TABLE feature (durations: over the windows that hold the event) and
    pupil pulses per minute."""
    column = {name: features[:, k] for k, name in enumerate(rich_features.NAMES)}
    result = {}
    for name in rich_features.TABLE:
        values = column[name]
        if name == "blink_duration_mean":
            values = values[column["blinks"] > 0]
        result[name] = float(np.median(values)) if len(values) else float("nan")
    minutes = len(features) * WINDOW / RATE_HZ / 60
    result["pupil_pulses_per_min"] = float(column["pupil_pulses"].sum() / minutes)
    result["blinks_per_min"] = float(column["blinks"].sum() / minutes)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_data = os.environ.get("GAZEEXPORT_DATA") or REPO / ".." / "shared" / "datasets" / "hoppe2018"
    parser.add_argument("--data", type=Path, default=Path(default_data))
    parser.add_argument("--source", type=source, action="append", help="NAME=MODELDIR, repeatable")
    parser.add_argument("--cnn", action="append", help="set names whose CNN tests run (default: first source played)")
    parser.add_argument("--no-played", action="store_true", help="skip the .glb round trip")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--witness", type=Path, help="also draw the windows the boosted test is surest of (PNG)")
    args = parser.parse_args()
    sources = args.source or list(SHIPPED_SETS.items())
    started = time.perf_counter()
    references, sets = window_sets(args.data, sources, args.seed, not args.no_played)
    features = {name: rich_features.features(windows.frames) for name, windows in sets.items()}
    print(f"\nsampled and measured in {time.perf_counter() - started:.0f} s\n")
    print_medians(features)
    cnn_sets = args.cnn or [f"{sources[0][0]}{'' if args.no_played else ' played'}"]
    importances = print_two_sample(references, sets, features, cnn_sets, args.seed)
    print_importances(importances, references, features)
    if args.witness:
        made = [name for name in sets if name not in references]
        synthetic_name = next((name for name in made if name.endswith(" played")), made[0])
        args.witness.write_bytes(witness(references["well-tracked"], sets[synthetic_name], features, synthetic_name))
        print(f"\nwrote {args.witness}")
    print(f"\ntotal {time.perf_counter() - started:.0f} s")


def window_sets(data: Path, sources, seed: int, with_played: bool) -> tuple[dict, dict]:
    """(the two real references by name, every set by name: the references, then each source's synthetic
    sets), each a two_sample.Windows; prints each reference's size."""
    recordings, _ = load_recordings(data)
    references = {}
    for name, rule in (("well-tracked", WELL_TRACKED), ("bridged", None)):
        frames, bins, owners = make_windows(
            recordings, WINDOW, WINDOW, **({} if rule is None else {"max_bridged_s": rule})
        )
        references[name] = two_sample.Windows(animation_view(frames), owners)
        if rule is None:
            all_bins, all_owners = bins, owners
        print(f"{name}: {len(frames)} windows of 5 s from {len(np.unique(owners))} participants")
    sets = dict(references)
    for name, folder in sources:
        for suffix, windows in synthetic(load_model(folder / "joint"), all_owners, all_bins, seed, with_played).items():
            sets[name + suffix] = windows
    return references, sets


def witness(real, made, features: dict, name: str, count: int = 3) -> bytes:
    """The trace PNG of the windows the boosted test is surest of (module docstring), as the tests see them."""
    from gan.evaluation import figures

    real_scores, made_scores = two_sample.boosted_scores(real, made, (features["well-tracked"], features[name]))
    picks = {
        "recorded, surest real": (real, np.argsort(np.nan_to_num(real_scores, nan=1.0))[:count]),
        f"{name}, surest synthetic": (made, np.argsort(-np.nan_to_num(made_scores, nan=0.0))[:count]),
        f"{name}, most real-looking": (made, np.argsort(np.nan_to_num(made_scores, nan=1.0))[:count]),
    }
    tracks = {}
    for title, (windows, chosen) in picks.items():
        for rank, index in enumerate(chosen, start=1):
            tracks[f"{title} {rank}"] = windows.frames[index]
    return figures.traces(tracks)


def print_medians(features: dict[str, np.ndarray]) -> None:
    """The medians table: every set's TABLE medians, pupil pulses and blinks per minute."""
    stats = {name: medians(f) for name, f in features.items()}
    columns = [*rich_features.TABLE, "pupil_pulses_per_min", "blinks_per_min"]
    print("| set | " + " | ".join(columns) + " |")
    print("| --- " * (len(columns) + 1) + "|")
    for name, values in stats.items():
        print(f"| {name} | " + " | ".join(f"{values[c]:.4g}" for c in columns) + " |")


def print_two_sample(references: dict, sets: dict, features: dict, cnn_sets: list[str], seed: int) -> dict:
    """The two-sample table: per reference, its control (two halves of its participants) and every other set,
    boosted (and CNN for ``cnn_sets``); the boosted tests' feature importances by (reference, set)."""
    print("\n| reference | set | boosted | CNN |\n| --- | --- | --- | --- |")
    importances = {}
    for ref_name, reference in references.items():
        first, second = two_sample.halves(reference, seed)
        halves_features = (rich_features.features(first.frames), rich_features.features(second.frames))
        control = two_sample.boosted(first, second, seed, features=halves_features).accuracy
        control_cnn = two_sample.cnn(first, second, seed)
        print(f"| {ref_name} | control: two halves of the participants | {control:.3f} | {control_cnn:.3f} |")
        for name, windows in sets.items():
            if name in references and name <= ref_name:
                continue
            result = two_sample.boosted(reference, windows, seed, features=(features[ref_name], features[name]))
            importances[ref_name, name] = result.importance
            network = f"{two_sample.cnn(reference, windows, seed):.3f}" if name in cnn_sets else "–"
            print(f"| {ref_name} | {name} | {result.accuracy:.3f} | {network} |")
    return importances


def print_importances(importances: dict, references: dict, features: dict) -> None:
    """For each synthetic set against each reference: the ten features whose shuffling lost the most accuracy,
    with their real and synthetic medians."""
    for (ref_name, name), importance in importances.items():
        if name in references:
            continue
        top = sorted(importance.items(), key=lambda item: -item[1])[:10]
        print(f"\nWhat tells {name} from {ref_name} (accuracy lost when shuffled; medians real / synthetic):\n")
        print("| feature | importance | real | synthetic |\n| --- | --- | --- | --- |")
        for feature, lost in top:
            k = rich_features.NAMES.index(feature)
            real, made = np.median(features[ref_name][:, k]), np.median(features[name][:, k])
            print(f"| {feature} | {lost:.3f} | {real:.4g} | {made:.4g} |")


if __name__ == "__main__":
    main()
