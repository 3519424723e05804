"""Art direction of a sampled clip: where its eyes look and how lively they are, beyond the personality.

Each control is applied inside the model and renderer, so the dynamics stay natural: a blink rate keeps
the drawn blinks' durations and their coupling to large saccades, a gaze range keeps every saccade on the
main sequence for its new amplitude, a pupil offset keeps the pupil's slow wander and hippus. Defaults
leave the model's own behaviour, byte for byte.

- ``blink_rate``: blinks per minute (``12``, ``12/min``; 0 to ``MAX_BLINKS_PER_MIN``) or a factor on
  the personality's rate (``0.5x``; 0 to ``MAX_BLINK_FACTOR``).
- ``gaze_range``: a factor on how far the landing points spread around the clip's mean landing point
  (angles; ``GAZE_RANGE`` bounds), so saccade amplitudes and the gaze's spread scale together.
- ``pupil_offset_mm``: millimetres added to the pupil's level and to the range it stays within
  (``PUPIL_OFFSET_MM`` bounds), held inside a human pupil's 1-10 mm.
- ``look_at``: targets the eyes hold (gazeexport.core.targets), or None to look about freely.
- ``head``: the head joins the shifts between targets (gan.events.head; needs ``look_at``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError
from .targets import DEFAULT_ATTENTION, LookAt, read_look_at_csv

MAX_BLINKS_PER_MIN = 60.0  # people blink about 5 to 60 times a minute
MAX_BLINK_FACTOR = 4.0
GAZE_RANGE = (0.1, 1.5)
PUPIL_OFFSET_MM = (-3.0, 3.0)


@dataclass(frozen=True)
class BlinkRate:
    """A blink rate: ``per_minute`` blinks a minute, or ``factor`` times the personality's rate."""

    per_minute: float | None = None
    factor: float | None = None

    @classmethod
    def parse(cls, text: str) -> BlinkRate:
        """'12', '12/min' (per minute) or '0.5x' (a factor); InputError otherwise or out of bounds."""
        match = re.fullmatch(r"\s*(\d+(?:\.\d*)?|\.\d+)\s*(x|/min)?\s*", text.lower(), flags=re.ASCII)
        if match is None:
            raise InputError(f"--blink-rate {text[:40]!r} is not a rate like 12, 12/min or a factor like 0.5x")
        value = float(match.group(1))
        if match.group(2) == "x":
            if value > MAX_BLINK_FACTOR:
                raise InputError(f"--blink-rate factor {value:g}x is above {MAX_BLINK_FACTOR:g}x")
            return cls(factor=value)
        if value > MAX_BLINKS_PER_MIN:
            raise InputError(f"--blink-rate {value:g}/min is above {MAX_BLINKS_PER_MIN:g} blinks a minute")
        return cls(per_minute=value)

    def of(self, model_per_minute: float) -> float:
        """Blinks a minute, given the personality's own rate."""
        return self.per_minute if self.per_minute is not None else self.factor * model_per_minute


@dataclass(frozen=True, eq=False)
class Direction:
    """How a sampled clip is directed (module docstring); Direction() is the model as it is."""

    look_at: LookAt | None = None
    blink_rate: BlinkRate | None = None
    gaze_range: float = 1.0
    pupil_offset_mm: float = 0.0
    head: bool = False

    def __post_init__(self) -> None:
        if self.head and self.look_at is None:
            raise InputError("--head turns the head towards --look-at targets: give --look-at too")
        if not GAZE_RANGE[0] <= self.gaze_range <= GAZE_RANGE[1]:
            raise InputError(
                f"--gaze-range is a factor from {GAZE_RANGE[0]:g} to {GAZE_RANGE[1]:g}, not {self.gaze_range:g}"
            )
        if not PUPIL_OFFSET_MM[0] <= self.pupil_offset_mm <= PUPIL_OFFSET_MM[1]:
            low, high = PUPIL_OFFSET_MM
            raise InputError(f"--pupil-offset is from {low:g} to {high:g} mm, not {self.pupil_offset_mm:g}")

    @property
    def shapes_motion(self) -> bool:
        """Whether it changes what only the event model's renderer can change (gaze range, pupil, targets)."""
        return self.look_at is not None or self.gaze_range != 1.0 or self.pupil_offset_mm != 0.0


def direction_from(
    look_at: Path | None = None,
    attention: float | None = None,
    head: bool = False,
    blink_rate: str | None = None,
    gaze_range: float = 1.0,
    pupil_offset_mm: float = 0.0,
) -> Direction:
    """The Direction that ``sample``'s options (and a batch row's columns) ask for: ``look_at`` a targets CSV,
    held for ``attention`` (default ``DEFAULT_ATTENTION``; only with targets), ``blink_rate`` as BlinkRate.parse
    reads it; InputError, naming the option, for what does not fit."""
    if look_at is None and attention is not None:
        raise InputError("--attention is the share of time on a --look-at target: give --look-at too")
    share = DEFAULT_ATTENTION if attention is None else attention
    targets = None if look_at is None else LookAt(read_look_at_csv(look_at), share)
    rate = None if blink_rate is None else BlinkRate.parse(blink_rate)
    return Direction(targets, rate, gaze_range, pupil_offset_mm, head)
