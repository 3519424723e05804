"""Synthetic gaze tracks, the files written from them, and a small data set in the Hoppe layout."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from gazeexport.core.track import GazeTrack, track_csv_bytes


def synthetic_track(duration_s: float = 4.0, rate: float = 60.0, seed: int = 0) -> GazeTrack:
    """A deterministic track with fixations, saccades, two blinks and a varying pupil."""
    rng = np.random.default_rng(seed)
    time = np.arange(int(duration_s * rate)) / rate
    fixations = rng.uniform(0.15, 0.85, size=(int(duration_s * 3) + 1, 2))
    index = np.minimum((time * 3).astype(int), len(fixations) - 1)
    x, y = fixations[index].T
    pupil = 4.0 + 1.5 * np.sin(2 * np.pi * time / duration_s)
    blink = (((time > 1.0) & (time < 1.15)) | ((time > 2.6) & (time < 2.85))).astype(int)
    return GazeTrack(time, x, y, pupil, blink)


def head_track() -> GazeTrack:
    """synthetic_track() with a head that turns 25 deg to its left and back and tips 10 deg down."""
    plain = synthetic_track()
    phase = np.sin(np.pi * plain.time / plain.time[-1])
    return replace(plain, head_yaw_deg=25.0 * phase, head_pitch_deg=-10.0 * phase)


def focus_track() -> GazeTrack:
    """synthetic_track() whose eyes converge from 0.25 m out to 4 m and back in (its focus_m column)."""
    plain = synthetic_track()
    phase = np.sin(np.pi * plain.time / plain.time[-1])
    return replace(plain, focus_m=0.25 * 16.0**phase)


def write_track_csv(folder: Path, name: str = "track.csv") -> Path:
    """synthetic_track() as our track CSV, folder / name."""
    path = Path(folder) / name
    path.write_bytes(track_csv_bytes(synthetic_track()))
    return path


def write_synthetic(folder: Path, name: str = "gaze", formats=("glb", "gltf"), track: GazeTrack | None = None):
    """Animate ``track`` (default synthetic_track()) on the reference head and write it with our writers;
    (rig, curves)."""
    from gazeexport.animation.animate import animate
    from gazeexport.core.atomic import write_files
    from gazeexport.writers import WRITERS
    from rigs import load_rig

    rig, track = load_rig("reference"), track or synthetic_track()
    curves = animate(track, rig)
    for fmt in formats:
        write_files(WRITERS[fmt](folder / f"{name}.{fmt}", track, curves, rig, False))
    return rig, curves


HOPPE_INFO_HEADER = (
    "participant,Neuroticism,Extraversion,Openness,Agreeableness,Conscientiousness,"
    "Perceptual Curiosity Scale,Curiosity and Exploration Inventory"
)


def make_hoppe(root: Path, participants: dict[int, tuple[int, ...]], samples: int = 1500, seed: int = 0) -> Path:
    """A small data set in the Hoppe layout; participants: number -> file bins (N, E, O, A, C, 1..3).

    Each recording has fixations, a 100 ms blink every 3 s (labelled Blink, pupil 0) and one
    1 s tracking loss (gaze far outside [0, 1]).
    """
    rng = np.random.default_rng(seed)
    (root / "info").mkdir(parents=True, exist_ok=True)
    rows = [HOPPE_INFO_HEADER]
    for number, bins in participants.items():
        rows.append(",".join(str(float(v)) for v in (number, *bins, 2, 2)))
        folder = root / "data" / f"Participant{number:02d}"
        folder.mkdir(parents=True)
        time = np.arange(samples) / 60.0
        x = np.repeat(rng.uniform(0.2, 0.8, samples // 20 + 1), 20)[:samples]
        y = np.repeat(rng.uniform(0.3, 0.9, samples // 20 + 1), 20)[:samples]
        pupil = np.stack([np.full(samples, 3.0 + number % 3), np.full(samples, 3.2 + number % 3)], 1)
        events = np.full(samples, "Fixation", dtype=object)
        for start in range(90, samples - 10, 180):
            events[start : start + 6] = "Blink"
            pupil[start : start + 6] = 0
        x[600:660] = 1.7  # a one-second loss
        np.savetxt(
            folder / "gaze_positions.csv", np.stack([time, x, y], 1), delimiter=",", header="time,x,y", comments=""
        )
        np.savetxt(
            folder / "pupil_diameter.csv",
            np.column_stack([time, pupil]),
            delimiter=",",
            header="time,right pupil diameter,left pupil diameter",
            comments="",
        )
        (folder / "events.csv").write_text("event strings\n" + "\n".join(events) + "\n")
    (root / "info" / "binned_personality.csv").write_text("\n".join(rows) + "\n")
    return root
