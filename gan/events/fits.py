"""An event checkpoint's metadata as sampling, rendering and calibration read it: frozen msgspec Structs.

Training (gan.events.training_data, gan.events.scanpath.fit_motion, gan.common.blinks.fit) writes the metadata as
JSON; gan.checkpoint_schema decodes a loaded checkpoint's into these types (``msgspec.convert`` checks every
bound), and training decodes its own the same way before it calibrates on its samples. Bounds are round numbers
well around what training writes; where a division, a log or an allocation follows, the bound keeps it finite.

- ``EventScale``: raw events (duration s, x, y device space) <-> model channels (``scale``);
- ``EventMDNArchitecture``, ``EventGANArchitecture``: the networks' shapes (``architecture``, tagged by ``model``);
- ``MotionFit``: the in-event motion (``motion``, gan.events.scanpath.fit_motion);
- ``PupilFit``: the slow pupil level per personality and its deviation (``pupil``,
  gan.events.training_data.fit_pupil);
- ``EventModelFit``: what sampling an event model reads besides its network (scale, motion, pupil, blinks).
"""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal

import numpy as np
from msgspec import Meta, Struct
from msgspec.structs import force_setattr

from ..common.blinks import DESIGN_COLUMNS, BlinkFit
from ..common.schema import Architecture, real, reals, size


class EventScale(Struct, frozen=True):
    """Raw events <-> model channels: log duration standardised (log seconds), x and y as 2v - 1."""

    log_duration_mean: real(ge=-20.0, le=20.0)  # log seconds
    log_duration_std: real(ge=1e-3, le=100.0)  # divides

    @classmethod
    def fit(cls, events: np.ndarray) -> EventScale:
        log_duration = np.log(events[..., 0])
        return cls(float(log_duration.mean()), float(max(log_duration.std(), 1e-3)))

    def encode(self, events: np.ndarray) -> np.ndarray:
        out = np.empty(events.shape, np.float32)
        out[..., 0] = (np.log(events[..., 0]) - self.log_duration_mean) / self.log_duration_std
        out[..., 1:3] = 2 * events[..., 1:3] - 1
        return out

    def to_json(self) -> dict:
        """The scale as the checkpoint stores it (6 decimals): what sampling reads."""
        return {
            "log_duration_mean": round(self.log_duration_mean, 6),
            "log_duration_std": round(self.log_duration_std, 6),
        }


class EventMDNArchitecture(Architecture, frozen=True, tag_field="model", tag="event-mdn"):
    family: ClassVar[str] = "event MDN"
    order: size(64)  # events of context
    components: size(1024)  # mixture components
    hidden: size(4096)
    # per-axis factors of every component's x and y standard deviation (gan.events.calibration); absent: 1, 1
    landing_temperature: reals(0.01, 10.0, 2, 2) | None = None
    # (1 + 3 traits) x, y terms added to a label's landings (gan.events.calibration.calibrate_levels); absent: none
    landing_level_offset: Annotated[list[reals(-1.0, 1.0, 2, 2)], Meta(min_length=4, max_length=16)] | None = None
    # (1 + 3 traits) terms added to a label's log fixation durations (gan.events.calibration.calibrate_durations)
    duration_level_offset: reals(-2.0, 2.0, 4, 16) | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        rows = 1 + 3 * self.conditioning.traits
        for name in ("landing_level_offset", "duration_level_offset"):
            terms = getattr(self, name)
            if terms is not None and len(terms) != rows:
                raise ValueError(f"{name} has {len(terms)} rows; a {self.condition} model takes {rows}")


class EventGANArchitecture(Architecture, frozen=True, tag_field="model", tag="event-cgan"):
    family: ClassVar[str] = "event GAN"
    latent: size(4096)
    length: size(1024)  # events per generated sequence
    hidden: size(4096)


class DriftFit(Struct, frozen=True):
    """One axis's in-fixation gaze velocity: an AR(1) process driven by the recordings' residuals."""

    phi: real(gt=-1.0, lt=1.0)  # stationary
    residual_quantiles: reals(-90.0, 90.0, 2, 100_000)  # deg/frame, at evenly spaced probabilities 0 .. 1


class HippusFit(Struct, frozen=True):
    """The pupil's fluctuation around its slow level (gan.events.scanpath.hippus_fit)."""

    amplitude: reals(0.0, 1e6, 2, 100_000)  # amplitude spectrum over 0 .. 30 Hz, any scale
    std_mm: real(ge=0.0, le=10.0)
    log_scale_sd: real(ge=0.0, le=5.0)  # spread of the slowly varying log scale


class CouplingFit(Struct, frozen=True):
    probability: real(ge=0.0, le=1.0)  # that a blink moves onto a large saccade nearby (gan.events.render)


class TowardNextFit(Struct, frozen=True):
    gain: real(ge=0.0, le=1.0)  # share of the jump to the next landing point drifted, for long fixations
    time_constant_s: real(gt=0.0, le=100.0)


class MotionFit(Struct, frozen=True):
    """The in-event motion gan.events.render draws (gan.events.scanpath.fit_motion)."""

    drift_yaw: DriftFit
    drift_pitch: DriftFit
    drift_activity_log_sd: real(ge=0.0, le=5.0)  # spread of the drift's slowly varying log scale
    hippus: HippusFit
    blink_coupling: CouplingFit
    toward_next: TowardNextFit | None = None  # absent: fixations drift at random only


class PupilFit(Struct, frozen=True):
    """The slow pupil level (mm): the label's additive level, a clip offset drawn once and an AR(1) wander.

    A checkpoint of an earlier version has one AR(1) for both parts (``level_sd_mm``, ``level_tau_s``): it is
    read as that wander with no clip offset, so once decoded ``wander_sd_mm`` and ``wander_tau_s`` are always
    set and the ``level_`` fields are None."""

    offset_mm: reals(-20.0, 20.0, 4, DESIGN_COLUMNS)  # 1 + 3 traits terms (gan.events.sampling.additive_fit)
    traits: Literal[1, 5]
    range_mm: reals(0.0, 20.0, 2, 2)  # the levels' range, which rendered pupils stay within
    clip_offset_sd_mm: real(ge=0.0, le=10.0) = 0.0
    wander_sd_mm: real(ge=0.0, le=10.0) | None = None
    wander_tau_s: real(ge=1e-3, le=1e6) | None = None  # divides
    level_sd_mm: real(ge=0.0, le=10.0) | None = None
    level_tau_s: real(ge=1e-3, le=1e6) | None = None
    code_level_range_mm: reals(0.0, 20.0, 2, 2) | None = None  # the trained codes' mean levels; absent: no bound

    def __post_init__(self) -> None:
        wander, level = (self.wander_sd_mm, self.wander_tau_s), (self.level_sd_mm, self.level_tau_s)
        current = None not in wander and level == (None, None)
        earlier = None not in level and wander == (None, None) and self.clip_offset_sd_mm == 0.0
        if not (current or earlier):
            raise ValueError(
                "the pupil fit takes wander_sd_mm and wander_tau_s (an earlier version: level_sd_mm and level_tau_s)"
            )
        if len(self.offset_mm) != 1 + 3 * self.traits:
            raise ValueError(
                f"offset_mm has {len(self.offset_mm)} values; {self.traits} traits take {1 + 3 * self.traits}"
            )
        for name in ("range_mm", "code_level_range_mm"):
            bounds = getattr(self, name)
            if bounds is not None and not bounds[0] <= bounds[1]:
                raise ValueError(f"{name} {bounds} is not a low and a higher high")
        if earlier:
            for old, new in (("level_sd_mm", "wander_sd_mm"), ("level_tau_s", "wander_tau_s")):
                force_setattr(self, new, getattr(self, old))
                force_setattr(self, old, None)


class EventModelFit(Struct, frozen=True):
    """What sampling an event model reads besides its network (the metadata's keys of these names)."""

    scale: EventScale
    motion: MotionFit
    pupil: PupilFit
    blinks: BlinkFit
