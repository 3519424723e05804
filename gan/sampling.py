"""Load a trained generator (numpy, no torch) and sample a seamless track of any length.

Gaze and pupil come from the generator; blinks from the checkpoint's blink model (gan.blinks).

Shipped checkpoints live in ``gan/weights``: ``joint`` and one per trait (``O`` ... ``N``).
Tracks are at the data's 60 Hz; durations above ``MAX_DURATION_S`` are refused (memory and
time grow linearly: split longer clips).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gazeexport.errors import InputError

from . import blinks
from .checkpoint import load_checkpoint
from .data import Normaliser
from .generate import NumpyGenerator, generate_channels

SHIPPED = Path(__file__).with_name("weights")
MAX_DURATION_S = 2 * 3600.0
RATE_HZ = 60.0


@dataclass(frozen=True)
class Model:
    name: str  # "joint" or a trait letter
    generator: NumpyGenerator
    normaliser: Normaliser
    meta: dict

    @property
    def class_windows(self) -> dict[int, int]:
        return {int(k): v for k, v in self.meta["data"]["class_windows"].items()}


def load_model(path: Path) -> Model:
    """A generator checkpoint (NAME, NAME.json or NAME.safetensors); InputError if unusable."""
    tensors, meta = load_checkpoint(path)
    try:
        architecture = meta["architecture"]
        normaliser = Normaliser(**meta["normaliser"])
        blinks.rate(meta["blinks"], 0)
        generator = NumpyGenerator(tensors, architecture)
        generator(np.zeros((1, architecture["latent"]), np.float32), np.zeros(1, np.int64))
    except (KeyError, TypeError, ValueError, IndexError) as error:
        raise InputError(f"checkpoint {path} does not describe a usable generator: {error!r}") from None
    return Model(architecture["condition"], generator, normaliser, meta)


def sample(model: Model, label: int, duration_s: float, seed: int) -> dict[str, np.ndarray]:
    """time (s), x, y, pupil_mm, blink arrays of a duration_s clip for one class label."""
    if not 0 < duration_s <= MAX_DURATION_S:
        raise InputError(f"duration must be more than 0 s and at most {MAX_DURATION_S:g} s, not {duration_s:g} s")
    classes = model.meta["architecture"]["classes"]
    if not 0 <= label < classes:
        raise InputError(f"label {label} is outside the model's {classes} classes")
    frames = int(round(duration_s * RATE_HZ)) + 1
    channels, _ = generate_channels(model.generator, label, frames, seed)
    raw = model.normaliser.decode(channels)
    blink = blinks.sample(model.meta["blinks"], label, frames, np.random.default_rng([seed, 1]))
    return {"time": np.arange(frames) / RATE_HZ, "x": raw[:, 0], "y": raw[:, 1], "pupil_mm": raw[:, 2], "blink": blink}


def sample_windows(model: Model, labels: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(W, T, 4) raw windows (x, y, pupil_mm, blink) for class labels: what the evidence compares."""
    noise = rng.standard_normal((len(labels), model.generator.latent)).astype(np.float32)
    raw = model.normaliser.decode(model.generator.windows(noise, np.asarray(labels)))
    raw[..., 3] = [blinks.sample(model.meta["blinks"], int(label), raw.shape[1], rng) for label in labels]
    return raw
