"""Personality labels: trait order, bins and the joint class.

- Trait order on our side (CLI, checkpoints): O, C, E, A, N.
- ``binned_personality.csv`` stores N, E, O, A, C, bins 1 = low, 2 = medium, 3 = high.
- A bin is 0 (low), 1 (medium) or 2 (high); the joint class is the base-3 number
  O C E A N (O most significant): 0..242.
"""

from __future__ import annotations

TRAITS = "OCEAN"
FILE_ORDER = "NEOAC"
BIN_LETTERS = "LMH"
JOINT_CLASSES = 3 ** len(TRAITS)
LABEL_SCHEME = {"traits": TRAITS, "bins": "0 low, 1 medium, 2 high",
                "joint": "class = sum(bin[i] * 3 ** (4 - i)) over O, C, E, A, N"}  # as checkpoints record it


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
