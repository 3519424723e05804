"""A checkpoint's metadata as the sampling code reads it, typed at the door (msgspec Structs).

Types, lengths and ranges of every value that sampling reads; a float is always bounded, so a
1e400 (read as infinity) is refused too. Bounds are round numbers well around what training
writes; where a division, a log or an allocation follows, the bound keeps it finite and small.
Keys the code does not read (the training config, provenance, per-bin statistics) pass unread.
``check_model`` raises InputError naming the file and the JSON path of the first bad value.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import msgspec
from msgspec import Meta, Struct

from gazeexport.core.errors import InputError

from .common.blinks import MAX_BLINK_FRAMES, MAX_RATE_PER_MIN, SHAPE_RANGE
from .common.checkpoint import Count
from .data.labels import JOINT_CLASSES, TRAITS, Conditioning
from .paper.generate import MARGIN, OVERLAP


def _real(**bounds) -> type:
    """A float within ``bounds`` (msgspec.Meta's ge, gt, le, lt): NaN and infinities fail them."""
    return Annotated[float, Meta(**bounds)]


def _reals(low: float, high: float, min_length: int, max_length: int) -> type:
    return Annotated[list[_real(ge=low, le=high)], Meta(min_length=min_length, max_length=max_length)]


def _size(high: int) -> type:
    return Annotated[int, Meta(ge=1, le=high)]


class _Architecture(Struct):
    condition: Literal["joint", "O", "C", "E", "A", "N"]  # stored as its name (gan.data.labels.CONDITIONINGS)
    classes: int

    @property
    def conditioning(self) -> Conditioning:
        return Conditioning(self.condition)

    def __post_init__(self) -> None:
        wanted = self.conditioning.classes
        if self.classes != wanted:
            raise ValueError(f"a {self.condition} model has {wanted} classes, not {self.classes}")


class EventMDNArchitecture(_Architecture, tag_field="model", tag="event-mdn"):
    order: _size(64)  # events of context
    components: _size(1024)  # mixture components
    hidden: _size(4096)
    landing_temperature: _reals(0.01, 10.0, 2, 2) | None = None  # x, y (gan.events.calibration); absent: 1, 1
    # (1 + 3 traits) x, y terms (gan.events.calibration.calibrate_levels); absent: none
    landing_level_offset: Annotated[list[_reals(-1.0, 1.0, 2, 2)], Meta(min_length=4, max_length=16)] | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        rows = 1 + 3 * self.conditioning.traits
        if self.landing_level_offset is not None and len(self.landing_level_offset) != rows:
            raise ValueError(
                f"landing_level_offset has {len(self.landing_level_offset)} rows; a {self.condition} model takes {rows}"
            )


class EventGANArchitecture(_Architecture, tag_field="model", tag="event-cgan"):
    latent: _size(4096)
    length: _size(1024)  # events per generated sequence
    hidden: _size(4096)


class PaperArchitecture(_Architecture, tag_field="model", tag="durupinar-cgan-1d"):
    latent: Annotated[int, Meta(ge=2, le=4096)]
    length: Annotated[int, Meta(multiple_of=4, gt=2 * MARGIN + OVERLAP, le=4096)]  # frames; seams need the overlap
    embedding: _size(4096)
    kernel: _size(63)


class Blinks(Struct):
    """gan.common.blinks' renewal model: joint models give ``log_rate``, trait models ``rate_per_bin``."""

    interval_shape: _real(ge=SHAPE_RANGE[0], le=SHAPE_RANGE[1])  # gamma shape; 1 / shape sizes the draw
    durations_frames: Annotated[list[Count], Meta(min_length=1, max_length=MAX_BLINK_FRAMES + 1)]  # histogram
    log_rate: _reals(-50.0, 50.0, 1 + 3 * len(TRAITS), 1 + 3 * len(TRAITS)) | None = None  # log blinks per minute
    rate_per_bin: (
        Annotated[list[_real(ge=0.0, le=MAX_RATE_PER_MIN) | None], Meta(min_length=3, max_length=3)] | None
    ) = None
    rate_range_per_min: _reals(0.0, MAX_RATE_PER_MIN, 2, 2) | None = None  # the trained codes' rates

    def __post_init__(self) -> None:
        if not any(self.durations_frames):
            raise ValueError("durations_frames counts no blink")
        if self.rate_range_per_min is not None and not self.rate_range_per_min[0] <= self.rate_range_per_min[1]:
            raise ValueError(f"rate_range_per_min {self.rate_range_per_min} is not a low and a higher high")
        if self.rate_per_bin is not None and all(rate is None for rate in self.rate_per_bin):
            raise ValueError("rate_per_bin has no rate")
        if self.log_rate is not None:  # the fastest class: the intercept plus each trait's largest weight
            steps = self.log_rate[1:]
            peak = self.log_rate[0] + sum(max(steps[3 * t : 3 * t + 3]) for t in range(len(TRAITS)))
            if peak > math.log(MAX_RATE_PER_MIN):
                raise ValueError(f"log_rate gives {math.exp(peak):.3g} blinks per minute; at most {MAX_RATE_PER_MIN:g}")


class Data(Struct):
    class_windows: dict[str, Annotated[int, Meta(ge=1, le=2**53)]]  # joint class (decimal) -> training windows

    def __post_init__(self) -> None:
        for key in self.class_windows:
            if not (key.isascii() and key.isdigit() and len(key) <= 3 and int(key) < JOINT_CLASSES):
                raise ValueError(f"class_windows key {key[:20]!r} is not a joint class 0..{JOINT_CLASSES - 1}")


class Scale(Struct):
    log_duration_mean: _real(ge=-20.0, le=20.0)  # log seconds
    log_duration_std: _real(ge=1e-3, le=100.0)  # divides


class Drift(Struct):
    phi: _real(gt=-1.0, lt=1.0)  # AR(1): stationary
    residual_quantiles: _reals(-90.0, 90.0, 2, 100_000)  # deg/frame


class Hippus(Struct):
    amplitude: _reals(0.0, 1e6, 2, 100_000)  # any scale, over 0 .. 30 Hz
    std_mm: _real(ge=0.0, le=10.0)
    log_scale_sd: _real(ge=0.0, le=5.0)


class Coupling(Struct):
    probability: _real(ge=0.0, le=1.0)


class TowardNext(Struct):
    gain: _real(ge=0.0, le=1.0)  # share of the jump to the next landing point drifted, for long fixations
    time_constant_s: _real(gt=0.0, le=100.0)


class Motion(Struct):
    drift_yaw: Drift
    drift_pitch: Drift
    drift_activity_log_sd: _real(ge=0.0, le=5.0)
    hippus: Hippus
    blink_coupling: Coupling
    toward_next: TowardNext | None = None  # absent: fixations drift at random only


class Pupil(Struct):
    offset_mm: _reals(-20.0, 20.0, 4, 1 + 3 * len(TRAITS))  # 1 + 3 traits
    traits: Literal[1, 5]
    range_mm: _reals(0.0, 20.0, 2, 2)
    # the slow level's deviation: an offset drawn once per clip and an AR(1) wander within it. A checkpoint
    # of an earlier version has one AR(1) for both (level_sd_mm, level_tau_s): read as a wander, no offset
    clip_offset_sd_mm: _real(ge=0.0, le=10.0) = 0.0
    wander_sd_mm: _real(ge=0.0, le=10.0) | None = None
    wander_tau_s: _real(ge=1e-3, le=1e6) | None = None  # divides
    level_sd_mm: _real(ge=0.0, le=10.0) | None = None
    level_tau_s: _real(ge=1e-3, le=1e6) | None = None
    code_level_range_mm: _reals(0.0, 20.0, 2, 2) | None = None  # the trained codes' mean levels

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


class Normaliser(Struct):
    pupil_min_mm: _real(ge=0.0, le=20.0)
    pupil_max_mm: _real(ge=0.0, le=20.0)

    def __post_init__(self) -> None:
        if not self.pupil_min_mm < self.pupil_max_mm:
            raise ValueError("pupil_min_mm is not below pupil_max_mm")


class Checkpoint(Struct):
    """What load_model and sampling read: an event model needs scale, motion and pupil, the paper model its
    normaliser."""

    architecture: EventMDNArchitecture | EventGANArchitecture | PaperArchitecture
    blinks: Blinks
    data: Data
    scale: Scale | None = None
    motion: Motion | None = None
    pupil: Pupil | None = None
    normaliser: Normaliser | None = None

    def __post_init__(self) -> None:
        conditioning = self.architecture.conditioning
        joint = conditioning.is_joint
        needed = ("normaliser",) if isinstance(self.architecture, PaperArchitecture) else ("scale", "motion", "pupil")
        missing = [name for name in needed if getattr(self, name) is None]
        if missing:
            raise ValueError(f"a {self.architecture.condition} model of this kind needs {missing[0]}")
        blinks = self.blinks
        if (blinks.log_rate is None) if joint else (blinks.rate_per_bin is None or blinks.log_rate is not None):
            raise ValueError(
                "a joint model's blinks need log_rate"
                if joint
                else "a trait model's blinks need rate_per_bin, no log_rate"
            )
        if self.pupil is not None and self.pupil.traits != conditioning.traits:
            raise ValueError(f"pupil.traits is {self.pupil.traits} in a {self.architecture.condition} model")


def _invalid(what: str, error: msgspec.ValidationError) -> InputError:
    return InputError(f"{what}: {str(error).splitlines()[0]}")


def check_model(meta: dict, what: str) -> Checkpoint:
    """The typed metadata of a generator checkpoint; InputError naming ``what`` and the bad value's JSON path."""
    try:
        return msgspec.convert(meta, Checkpoint)
    except msgspec.ValidationError as error:
        raise _invalid(what, error) from None
