"""A .usda layer's text read without OpenUSD: how deep it nests and which asset paths it names.

OpenUSD's text parser recurses once per nesting level, so a layer nested deeper than
``MAX_USD_NESTING`` is refused before it parses anything. Nesting counts every bracket pair
together: a prim's or variant's body and a dictionary (``{}``), a list (``[]``), metadata or a
tuple (``()``). Brackets inside comments (``#``, ``//``, ``/* */``), strings (``"``, ``'`` and
their triple-quoted forms, with backslash escapes), asset paths (``@...@``, ``@@@...@@@`` with
``\\@@@`` escaped) and path references (``<...>``) do not count, as the parser reads them. A
string, comment or asset path that never ends is refused: the count after it could not be trusted.
A closing bracket with none open is a parse error where it stands, so what follows it is never parsed.

The bytes are read in place (a memory map, or a package's stored entry in one) and the code between
those tokens a block at a time, so memory stays small whatever the size.
"""

from __future__ import annotations

import re

import numpy as np

from gazeexport.core.errors import InputError
from gazeexport.core.limits import MAX_USD_ASSET_PATHS, MAX_USD_NESTING

MAGIC = b"#usda"
"""How every .usda layer begins (``#usda 1.0``)."""

_SKIPPED = re.compile(
    rb"#[^\r\n]*|//[^\r\n]*|/\*.*?\*/"
    rb'|"""[^"\\]*(?:(?:\\.|"(?!""))[^"\\]*)*"""'
    rb"|'''[^'\\]*(?:(?:\\.|'(?!''))[^'\\]*)*'''"
    rb'|"[^"\\\r\n]*(?:\\.[^"\\\r\n]*)*"(?:[\t\n\r ,]*"[^"\\\r\n]*(?:\\.[^"\\\r\n]*)*")*'
    rb"|'[^'\\\r\n]*(?:\\.[^'\\\r\n]*)*'"
    rb"|<[^>\r\n]*>"
    rb"|@@@(?P<quoted>[^@\\]*(?:(?:\\@@@|\\|@(?!@@))[^@\\]*)*)@@@"
    rb"|@(?P<asset>[^@\r\n]*)@"
    rb"|(?P<unended>[\"'@]|/\*)",
    re.DOTALL,
)
"""The tokens whose brackets do not count, tried in the parser's order (a triple quote before a single
one; a run of strings between commas at once: a list of joints or tokens), and the start of a string,
comment or asset path that never ends."""
_STARTS = re.compile(rb"[\"'@<#/]")
"""Where such a token can start: found first, as the regex engine skips to these characters fast."""
_NOT_BRACKETS = bytes(sorted(set(range(256)) - set(b"()[]{}")))
_STEP = np.zeros(256, np.int32)
_STEP[list(b"([{")] = 1
_STEP[list(b")]}")] = -1
_BLOCK = 1 << 22


def scan_text(data, start: int, end: int, name: str) -> set[str]:
    """The distinct asset paths of the .usda text ``data[start:end]`` (bytes, a memory map), as
    written (``\\@@@`` unescaped); InputError naming ``name`` when it does not begin with
    ``#usda``, nests deeper than MAX_USD_NESTING, has a string, comment or asset path that never
    ends, or names more than MAX_USD_ASSET_PATHS asset paths."""
    if bytes(data[start : start + len(MAGIC)]) != MAGIC:
        raise InputError(f"{name}: not a USD text layer (it does not begin with #usda)")
    nesting = _Nesting(data, start, name)
    paths: set[str] = set()
    for token in _tokens(data, start, end):
        if token.lastgroup == "unended":
            line = _line(data, start, token.start())
            raise InputError(f"{name}: a string, comment or asset path on line {line} never ends")
        nesting.code(token.start())
        nesting.at = token.end()
        if token.lastgroup in ("asset", "quoted"):
            text = token.group(token.lastgroup).decode("utf-8", "surrogateescape")
            paths.add(text.replace("\\@@@", "@@@") if token.lastgroup == "quoted" else text)
            if len(paths) > MAX_USD_ASSET_PATHS:
                raise InputError(f"{name}: names more than {MAX_USD_ASSET_PATHS} asset paths; refused")
    nesting.code(end)
    return paths


def _tokens(data, start: int, end: int):
    """The _SKIPPED tokens of ``data[start:end]`` in order (a lone ``/`` or ``<`` is none)."""
    at = start
    while (found := _STARTS.search(data, at, end)) is not None:
        token = _SKIPPED.match(data, found.start(), end)
        if token is None:
            at = found.start() + 1
            continue
        yield token
        at = token.end()


class _Nesting:
    """The bracket depth of the code read so far (from ``start`` up to ``at``)."""

    def __init__(self, data, start: int, name: str):
        self.data, self.start, self.name = data, start, name
        self.at, self.depth = start, 0

    def code(self, until: int) -> None:
        """Count the brackets of ``data[at:until]`` (code: no comment, string or path in it); InputError
        when the depth passes MAX_USD_NESTING."""
        for block in range(self.at, until, _BLOCK):
            text = bytes(self.data[block : min(block + _BLOCK, until)])
            if not text.translate(None, _NOT_BRACKETS):  # most gaps: the ", " between strings
                continue
            steps = _STEP[np.frombuffer(text, np.uint8)]
            where = np.flatnonzero(steps)
            depths = self.depth + np.cumsum(steps[where])
            if depths.max() > MAX_USD_NESTING:
                line = _line(self.data, self.start, block + int(where[np.argmax(depths > MAX_USD_NESTING)]))
                raise InputError(f"{self.name}: nested deeper than {MAX_USD_NESTING} levels (line {line}); refused")
            self.depth = int(depths[-1])
        self.at = max(self.at, until)


def _line(data, start: int, at: int) -> int:
    """The line number of offset ``at`` (counted from ``start``), read a block at a time."""
    return 1 + sum(bytes(data[i : min(i + _BLOCK, at)]).count(b"\n") for i in range(start, at, _BLOCK))
