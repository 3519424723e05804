"""Counting fuzz cases: what the closing notes report (cases, clean errors, successes, others, slowest); and
mutating a JSON document with hostile values."""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable

from hypothesis import strategies as st

from gazeexport.core.errors import InputError

HOSTILE_JSON = st.one_of(
    st.sampled_from([0, 1, 4, 5, 21, -1, 2**31, 1e38, 3e38, "", "x", "blink", [], {}, None, True]),
    st.integers(-(2**40), 2**40),
    st.floats(allow_nan=False, allow_infinity=False),
    st.lists(st.integers(-2, 30), max_size=4),
    st.dictionaries(st.sampled_from(["node", "index", "mesh", "weight", "input", "output"]), st.integers(-2, 30)),
)
"""JSON values that break what reads them: wrong types, indices past every list, huge numbers."""
CHANGES = st.lists(st.tuples(st.integers(0, 10**6), st.booleans(), HOSTILE_JSON), min_size=1, max_size=3)
"""What mutate() takes: up to three (slot pick, delete, value) changes."""


def mutate(roots: list, changes) -> None:
    """Apply ``changes`` (CHANGES) to the JSON values ``roots`` in place: each picks a slot (an object's key or
    a list's item, anywhere under them) and deletes it (objects only) or sets it to the value."""
    for pick, delete, value in changes:
        slots = [slot for root in roots for slot in _slots(root, [])]
        if not slots:
            return
        container, key = slots[pick % len(slots)]
        if delete and isinstance(container, dict):
            del container[key]
        else:
            container[key] = value


def _slots(value, found: list) -> list:
    """Every (container, key) in a JSON value, depth first."""
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, item in items:
        found.append((value, key))
        _slots(item, found)
    return found


def outcome(tally: Counter, make: Callable):
    """``make()``'s result, counted as a success; None for a clean one-line InputError (counted);
    any other exception is counted and raised, so hypothesis reports it."""
    tally["cases"] += 1
    began = time.monotonic()
    try:
        result = make()
    except InputError as error:
        tally["clean errors"] += 1
        assert "\n" not in str(error) and str(error)
        return None
    except Exception:
        tally["other exceptions"] += 1
        raise
    finally:
        tally["slowest ms"] = max(tally["slowest ms"], int(1000 * (time.monotonic() - began)))
    tally["successes"] += 1
    return result


def set_value(path, value):
    """A change to a document: the value at ``path`` (keys and indices) becomes ``value``."""

    def change(document):
        target = document
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return change
