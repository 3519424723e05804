"""Strict JSON from a user's bytes: UTF-8, bounded in size and nesting, standard literals only."""

from __future__ import annotations

import json
import re

import numpy as np

from .errors import InputError, OverLimit
from .limits import MAX_JSON_BYTES, MAX_JSON_DEPTH

_STRINGS = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"')  # unrolled: no backtracking state per character


DEPTH_CHUNK = 1 << 22  # bytes of JSON text whose nesting is summed at once: bounds the scan's memory


def json_depth(data: bytes) -> int:
    """How deeply arrays and objects nest in JSON text (0 for a bare value); strings are skipped. Memory: the
    text without its strings, plus a few times ``DEPTH_CHUNK`` bytes, however large the text."""
    codes = np.frombuffer(_STRINGS.sub(b'""', data), np.uint8)
    depth = deepest = 0
    for start in range(0, len(codes), DEPTH_CHUNK):
        chunk = codes[start : start + DEPTH_CHUNK]
        opened = (chunk == 0x5B) | (chunk == 0x7B)
        closed = (chunk == 0x5D) | (chunk == 0x7D)
        levels = np.cumsum(opened.view(np.int8) - closed.view(np.int8), dtype=np.int32)
        if len(levels):
            deepest = max(deepest, depth + int(levels.max()))
            depth += int(levels[-1])
    return deepest


def _refuse_constant(name: str):
    raise ValueError(f"{name} is not JSON")


def parse_json(data: bytes, what: str):
    """The value of JSON ``data`` (a UTF-8 byte-order mark is skipped); InputError naming ``what``
    when it is larger than MAX_JSON_BYTES or nested deeper than MAX_JSON_DEPTH (OverLimit), not UTF-8,
    not JSON, or holds NaN or Infinity (Python writes them; JSON has no such literals)."""
    if len(data) > MAX_JSON_BYTES:
        raise OverLimit(f"{what}: {len(data)} bytes of JSON; at most {MAX_JSON_BYTES} are read")
    depth = json_depth(data)
    if depth > MAX_JSON_DEPTH:
        raise OverLimit(f"{what}: JSON nested {depth} levels deep; at most {MAX_JSON_DEPTH} are read")
    try:
        return json.loads(data.decode("utf-8-sig"), parse_constant=_refuse_constant)
    except UnicodeDecodeError:
        raise InputError(f"{what}: the JSON is not UTF-8 text") from None
    except ValueError as error:  # json.JSONDecodeError, a NaN literal, an integer of over 4300 digits
        raise InputError(f"{what}: the JSON does not parse ({str(error).splitlines()[0]})") from None
