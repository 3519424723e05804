"""Shared test fixtures: the data set's location and the rule for optional real clients.

A test that needs an external tool (node + gltf-validator, bpy, Chromium) skips on a
developer machine without it, and fails when CI=true (CI installs them all).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from gazeexport.track import GazeTrack

REPO = Path(__file__).resolve().parents[1]


def require(available: bool, what: str) -> None:
    """Skip (developer machine) or fail (CI) when a tool the test needs is missing."""
    if available:
        return
    if os.environ.get("CI") == "true":
        pytest.fail(f"{what} is required in CI but is not available")
    pytest.skip(f"{what} is not available here")


@pytest.fixture(scope="session")
def hoppe_root() -> Path:
    """The Hoppe data set: $GAZEEXPORT_DATA or ../shared/datasets/hoppe2018 beside the repo."""
    root = Path(os.environ.get("GAZEEXPORT_DATA", REPO.parent / "shared" / "datasets" / "hoppe2018"))
    require((root / "data").is_dir(), f"the Hoppe data set (looked in {root}; set GAZEEXPORT_DATA)")
    return root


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


def write_synthetic(folder: Path, name: str = "gaze", formats=("glb", "gltf")):
    """Animate synthetic_track() on the reference head and write it with our writers; (rig, curves)."""
    from gazeexport.animate import animate
    from gazeexport.atomic import write_files
    from gazeexport.writers import WRITERS
    from rigs import load_rig

    rig, track = load_rig("reference"), synthetic_track()
    curves = animate(track, rig)
    for fmt in formats:
        write_files(WRITERS[fmt](folder / f"{name}.{fmt}", track, curves, rig, False))
    return rig, curves
