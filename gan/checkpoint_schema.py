"""A checkpoint's metadata as the sampling code reads it, typed at the door (msgspec Structs).

``Checkpoint`` gathers the typed parts each layer defines where its code reads them: the architectures
(gan.events.fits, gan.paper.generate.PaperArchitecture), the blink model (gan.common.blinks.BlinkFit), an event
model's scale, motion and pupil (gan.events.fits) and the paper model's normaliser (gan.paper.normaliser).
Types, lengths and ranges of every value that sampling reads; a float is always bounded, so a
1e400 (read as infinity) is refused too. Bounds are round numbers well around what training
writes; where a division, a log or an allocation follows, the bound keeps it finite and small.
Keys the code does not read (the training config, provenance, per-bin statistics) pass unread.
``check_model`` raises InputError naming the file and the JSON path of the first bad value.
"""

from __future__ import annotations

from typing import Annotated

import msgspec
from msgspec import Meta, Struct

from gazeexport.core.errors import InputError

from .common.blinks import BlinkFit
from .data.labels import JOINT_CLASSES
from .events.fits import EventGANArchitecture, EventMDNArchitecture, EventModelFit, EventScale, MotionFit, PupilFit
from .paper.generate import PaperArchitecture
from .paper.normaliser import Normaliser


class Data(Struct, frozen=True):
    class_windows: dict[str, Annotated[int, Meta(ge=1, le=2**53)]]  # joint class (decimal) -> training windows

    def __post_init__(self) -> None:
        for key in self.class_windows:
            if not (key.isascii() and key.isdigit() and len(key) <= 3 and int(key) < JOINT_CLASSES):
                raise ValueError(f"class_windows key {key[:20]!r} is not a joint class 0..{JOINT_CLASSES - 1}")


class Checkpoint(Struct, frozen=True):
    """What load_model and sampling read: an event model needs scale, motion and pupil, the paper model its
    normaliser."""

    architecture: EventMDNArchitecture | EventGANArchitecture | PaperArchitecture
    blinks: BlinkFit
    data: Data
    scale: EventScale | None = None
    motion: MotionFit | None = None
    pupil: PupilFit | None = None
    normaliser: Normaliser | None = None

    def __post_init__(self) -> None:
        conditioning = self.architecture.conditioning
        joint = conditioning.is_joint
        needed = ("scale", "motion", "pupil") if self.is_event_model else ("normaliser",)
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

    @property
    def is_event_model(self) -> bool:
        return not isinstance(self.architecture, PaperArchitecture)

    @property
    def event_fit(self) -> EventModelFit:
        """An event model's scale, motion, pupil and blinks, as gan.events.sampling reads them."""
        return EventModelFit(self.scale, self.motion, self.pupil, self.blinks)

    @property
    def class_windows(self) -> dict[int, int]:
        """Joint class -> the training windows of that code."""
        return {int(k): v for k, v in self.data.class_windows.items()}


def _invalid(what: str, error: msgspec.ValidationError) -> InputError:
    return InputError(f"{what}: {str(error).splitlines()[0]}")


def check_model(meta: dict, what: str) -> Checkpoint:
    """The typed metadata of a generator checkpoint; InputError naming ``what`` and the bad value's JSON path."""
    try:
        return msgspec.convert(meta, Checkpoint)
    except msgspec.ValidationError as error:
        raise _invalid(what, error) from None
