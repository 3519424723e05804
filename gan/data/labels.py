"""Personality labels: trait order, bins, the joint class, a model's conditioning, and what an OCEAN code asks for.

- Trait order on our side (CLI, checkpoints): O, C, E, A, N.
- ``binned_personality.csv`` stores N, E, O, A, C, bins 1 = low, 2 = medium, 3 = high.
- A bin is 0 (low), 1 (medium) or 2 (high); the joint class is the base-3 number
  O C E A N (O most significant): 0..242.

A model is conditioned (``Conditioning``) on all five traits, ``joint``: a label is the joint class, 243 of
them, or on one trait, named by its letter: a label is that trait's bin, 3 of them. Configs, checkpoints and
the command line name it as that string; ``Conditioning.parse`` reads it.

An OCEAN code is five letters L/M/H (or ? for a trait left open); what it asks for (the
model it picks and the label, ``choose_label``):
- all five letters (``HMLHL``): the joint model, class = that code;
- exactly one letter (``??H??``): that trait's model, at that bin;
- no letter (``?????``) or two to four (``H?L??``): the joint model with one full code for
  the whole clip, drawn (from the seed) among the codes of the training participants that
  agree with the given letters, in proportion to their windows; when none agrees, each open
  trait is drawn uniformly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from gazeexport.core.errors import InputError

if TYPE_CHECKING:  # the CLI imports this module for --help: no numpy at import
    import numpy as np

TRAITS = "OCEAN"
FILE_ORDER = "NEOAC"
BIN_LETTERS = "LMH"
JOINT_CLASSES = 3 ** len(TRAITS)
LABEL_SCHEME = {
    "traits": TRAITS,
    "bins": "0 low, 1 medium, 2 high",
    "joint": "class = sum(bin[i] * 3 ** (4 - i)) over O, C, E, A, N",
}  # as checkpoints record it
CONDITIONINGS = ("joint", *TRAITS)  # what a model can be conditioned on, as configs and checkpoints name it


@dataclass(frozen=True)
class Conditioning:
    """What a model is conditioned on: ``joint`` (``traits`` 5, ``classes`` 243: a label is the joint class) or
    one trait's letter (``traits`` 1, ``classes`` 3: a label is that trait's bin). InputError for any other name."""

    name: str

    def __post_init__(self) -> None:
        if self.name not in CONDITIONINGS:
            raise InputError(f"condition must be joint or one of {', '.join(TRAITS)}, not {self.name!r}")

    @classmethod
    def parse(cls, text: str | Conditioning) -> Conditioning:
        """The conditioning a config, a checkpoint or the command line names (exactly: ``joint``, ``O`` ... ``N``)."""
        return text if isinstance(text, Conditioning) else cls(text)

    @property
    def is_joint(self) -> bool:
        return self.name == "joint"

    @property
    def traits(self) -> int:
        """The traits a label encodes: 5 (joint) or 1."""
        return len(TRAITS) if self.is_joint else 1

    @property
    def classes(self) -> int:
        """The labels there are: 243 (joint) or 3 bins."""
        return 3**self.traits

    @property
    def trait(self) -> int:
        """A trait model's trait, its index in TRAITS (ValueError for the joint model)."""
        if self.is_joint:
            raise ValueError("the joint model is conditioned on every trait")
        return TRAITS.index(self.name)

    def __str__(self) -> str:
        return self.name


JOINT = Conditioning("joint")


def file_bins_to_ocean(file_bins) -> tuple[int, ...]:
    """Bins 1..3 in the file's N, E, O, A, C order -> bins 0..2 in O, C, E, A, N order."""
    by_trait = dict(zip(FILE_ORDER, file_bins))
    return tuple(int(by_trait[trait]) - 1 for trait in TRAITS)


def joint_class(bins: tuple[int, ...]) -> int:
    """The joint class 0..242 of five O, C, E, A, N bins."""
    value = 0
    for b in bins:
        value = value * 3 + int(b)
    return value


def class_bins(joint: int) -> tuple[int, ...]:
    """The five O, C, E, A, N bins of a joint class (inverse of joint_class)."""
    bins = []
    for _ in TRAITS:
        joint, b = divmod(joint, 3)
        bins.append(b)
    return tuple(reversed(bins))


def code(bins: tuple[int, ...]) -> str:
    """Bins as letters, e.g. (2, 1, 0, 2, 0) -> 'HMLHL'."""
    return "".join(BIN_LETTERS[b] for b in bins)


def parse_code(text: str) -> tuple[int | None, ...]:
    """Bins 0..2 (None for ?) of a code, case-insensitive; InputError names what is wrong."""
    letters = text.strip().upper()
    if len(letters) != len(TRAITS) or any(c not in BIN_LETTERS + "?" for c in letters):
        raise InputError(
            f"OCEAN code {text!r} must be five letters L, M, H or ? in the order O, C, E, A, N (e.g. HMLHL)"
        )
    return tuple(None if c == "?" else BIN_LETTERS.index(c) for c in letters)


@dataclass(frozen=True)
class LabelChoice:
    """What an OCEAN code is sampled as: the model (by its conditioning), its label and the full code."""

    conditioning: Conditioning  # the model: joint or a trait's
    label: int  # joint class 0..242, or the trait's bin 0..2
    code: str  # what is generated, e.g. "HMLHL" or "??H??"


def choose_label(bins: tuple[int | None, ...], class_windows: dict[int, int], rng: np.random.Generator) -> LabelChoice:
    """The model and label for parsed bins (module docstring); class_windows: training windows per joint class."""
    given = [i for i, b in enumerate(bins) if b is not None]
    if len(given) == 1:
        trait = given[0]
        text = "".join(BIN_LETTERS[bins[trait]] if i == trait else "?" for i in range(len(TRAITS)))
        return LabelChoice(Conditioning(TRAITS[trait]), bins[trait], text)
    if len(given) == len(TRAITS):
        return LabelChoice(JOINT, joint_class(bins), code(bins))
    matching = {c: n for c, n in sorted(class_windows.items()) if all(class_bins(c)[i] == bins[i] for i in given)}
    if matching:
        classes, counts = zip(*matching.items())
        chosen = int(rng.choice(classes, p=[n / sum(counts) for n in counts]))
    else:
        chosen = joint_class(tuple(b if b is not None else int(rng.integers(3)) for b in bins))
    return LabelChoice(JOINT, chosen, code(class_bins(chosen)))
