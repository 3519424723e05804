"""The text forms users type for a clip: durations (30s, 2m, 1h, 1m30s) and seeds.

Numbers are ASCII digits only (and ASCII spaces around them): another script's digits (Arabic-Indic
'٣') or a full-width form ('１', 'ｓ'), which Python's int() and float() would read, are refused, so a
value means what it shows in any terminal and manifest.
"""

from __future__ import annotations

import re

from .errors import InputError
from .limits import MAX_SEED


def parse_duration(text: str) -> float:
    """Seconds from '30', '30s', '2m', '1.5h' or '1m30s'; InputError otherwise."""
    match = re.fullmatch(
        r"\s*(?:(\d+(?:\.\d*)?)h)?\s*(?:(\d+(?:\.\d*)?)m(?:in)?)?\s*(?:(\d+(?:\.\d*)?)s?)?\s*",
        text.lower(),
        flags=re.ASCII,
    )
    if not text.strip() or match is None or not any(match.groups()):
        raise InputError(f"duration {text[:40]!r} is not a length of time like 30s, 2m, 1h or 1m30s")
    hours, minutes, seconds = (float(group or 0) for group in match.groups())
    return hours * 3600 + minutes * 60 + seconds


def parse_seed(text: str) -> int:
    """A seed from 0 to MAX_SEED written as a whole number; InputError otherwise."""
    if not re.fullmatch(r"\s*\d{1,19}\s*", text, flags=re.ASCII) or int(text) > MAX_SEED:
        raise InputError(f"seed {text[:40]!r} is not a whole number from 0 to {MAX_SEED}")
    return int(text)


def parse_number(text: str | None, name: str, default: float | None) -> float | None:
    """A number written as ``text`` (``default`` where it is None or blank); InputError naming ``name`` otherwise."""
    if text is None or not text.strip():
        return default
    try:
        return float(text)
    except ValueError:
        raise InputError(f"{name} {text[:20]!r} is not a number") from None
