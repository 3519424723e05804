"""Strict, bounded JSON: the nesting scan that runs before json.loads."""

import json

from hypothesis import given, settings
from hypothesis import strategies as st

from gazeexport.core import json_text
from gazeexport.core.json_text import json_depth


def _depth(value) -> int:
    if isinstance(value, list):
        return 1 + max((_depth(v) for v in value), default=0)
    if isinstance(value, dict):
        return 1 + max((_depth(v) for v in value.values()), default=0)
    return 0


JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.text(alphabet='[]{}"\\ab,:'),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=3), children, max_size=4),
    max_leaves=30,
)


@settings(max_examples=200, derandomize=True, deadline=None)
@given(JSON)
def test_the_scan_counts_what_json_nests_and_skips_brackets_in_strings(value):
    assert json_depth(json.dumps(value).encode()) == _depth(value)


def test_nesting_is_carried_across_the_scans_chunks(monkeypatch):
    monkeypatch.setattr(json_text, "DEPTH_CHUNK", 7)
    text = b'{"k": "[[[", "v": ' + b"[" * 20 + b"1" + b"]" * 20 + b', "w": [[2]]}'
    assert json_depth(text) == 21
    assert json_depth(b"[]" * 50 + b"[[[]]]") == 3
