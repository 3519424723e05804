"""The building blocks of a checkpoint's typed metadata (msgspec), shared by both model families.

- ``real``, ``reals``, ``size``, ``Count``: bounded numbers. A float is always bounded, so NaN and the
  infinities (a 1e400 reads as one) fail the check; where a division, a log or an allocation follows a
  value, its bound keeps the result finite and small.
- ``Architecture``: what every generator's architecture records (its conditioning and class count); each
  family's architecture is a tagged subclass of it (tag field ``model``), so the metadata names its kind.

Values are checked only where metadata is decoded (``msgspec.convert``); the Structs are frozen, so what a
decode checked stays as it was.
"""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal

from msgspec import Meta, Struct

from ..data.labels import Conditioning

Count = Annotated[int, Meta(ge=0, le=2**53)]
"""A tally that numpy turns into a float exactly."""


def real(**bounds) -> type:
    """A float within ``bounds`` (msgspec.Meta's ge, gt, le, lt): NaN and infinities fail them."""
    return Annotated[float, Meta(**bounds)]


def reals(low: float, high: float, min_length: int, max_length: int) -> type:
    """A list of ``min_length`` to ``max_length`` floats, each in [low, high]."""
    return Annotated[list[real(ge=low, le=high)], Meta(min_length=min_length, max_length=max_length)]


def size(high: int) -> type:
    """An int in [1, high]."""
    return Annotated[int, Meta(ge=1, le=high)]


class Architecture(Struct, frozen=True):
    """A generator's conditioning (stored as its name, gan.data.labels.CONDITIONINGS) and its class count,
    which must be that conditioning's."""

    family: ClassVar[str]  # how logs name the kind of network
    condition: Literal["joint", "O", "C", "E", "A", "N"]
    classes: int

    @property
    def conditioning(self) -> Conditioning:
        return Conditioning(self.condition)

    @property
    def kind(self) -> str:
        """The metadata's ``architecture.model``: ``event-mdn``, ``event-cgan`` or ``durupinar-cgan-1d``."""
        return self.__struct_config__.tag

    def __post_init__(self) -> None:
        wanted = self.conditioning.classes
        if self.classes != wanted:
            raise ValueError(f"a {self.condition} model has {wanted} classes, not {self.classes}")
