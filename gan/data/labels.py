"""Personality labels: trait order, bins, the joint class, and what an OCEAN code asks for.

- Trait order on our side (CLI, checkpoints): O, C, E, A, N.
- ``binned_personality.csv`` stores N, E, O, A, C, bins 1 = low, 2 = medium, 3 = high.
- A bin is 0 (low), 1 (medium) or 2 (high); the joint class is the base-3 number
  O C E A N (O most significant): 0..242.

An OCEAN code is five letters L/M/H (or ? for a trait left open); what it asks for (the
model it picks, ``choose_condition``):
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
class Condition:
    model: str  # "joint" or a trait letter
    label: int  # joint class 0..242, or the trait's bin 0..2
    code: str  # what is generated, e.g. "HMLHL" or "??H??"


def choose_condition(
    bins: tuple[int | None, ...], class_windows: dict[int, int], rng: np.random.Generator
) -> Condition:
    """The model and label for parsed bins (module docstring); class_windows: training windows per joint class."""
    given = [i for i, b in enumerate(bins) if b is not None]
    if len(given) == 1:
        trait = given[0]
        text = "".join(BIN_LETTERS[bins[trait]] if i == trait else "?" for i in range(len(TRAITS)))
        return Condition(TRAITS[trait], bins[trait], text)
    if len(given) == len(TRAITS):
        return Condition("joint", joint_class(bins), code(bins))
    matching = {c: n for c, n in sorted(class_windows.items()) if all(class_bins(c)[i] == bins[i] for i in given)}
    if matching:
        classes, counts = zip(*matching.items())
        chosen = int(rng.choice(classes, p=[n / sum(counts) for n in counts]))
    else:
        chosen = joint_class(tuple(b if b is not None else int(rng.integers(3)) for b in bins))
    return Condition("joint", chosen, code(class_bins(chosen)))
