"""gazeexport.formats.usda_scan: a .usda layer's nesting is counted as OpenUSD's parser reads it
(brackets in comments, strings, paths and asset paths do not count), and its asset paths are found,
before OpenUSD parses anything."""

from __future__ import annotations

import pytest

from gazeexport.core.errors import InputError
from gazeexport.core.limits import MAX_USD_NESTING
from gazeexport.formats.usda_scan import scan_text


def _scan(text: str) -> set[str]:
    data = text.encode()
    return scan_text(data, 0, len(data), "x.usda")


def _nested(levels: int) -> str:
    return "#usda 1.0\n" + 'def "a" {\n' * levels + "}\n" * levels


def test_nesting_counts_brackets_outside_strings_comments_paths_and_asset_paths(tmp_path):
    """Brackets in what OpenUSD parses as comments, strings, paths and asset paths do not count."""
    from pxr import Sdf

    hidden = "{" * (2 * MAX_USD_NESTING)
    text = (
        f'#usda 1.0\n# {hidden}\n// {hidden}\n/* {hidden}\n */\ndef "A" (\n    doc = """{hidden}\n"" \\""" """\n'
        f')\n{{\n    string s = "{hidden}\\"{hidden}"\n    string t = \'{hidden}\'\n    rel r = </A.s>\n'
        f"    asset a = @{hidden}.png@\n    asset b = @@@x@y\\@@@z@@@\n}}\n"
    )
    (tmp_path / "a.usda").write_text(text)
    layer = Sdf.Layer.FindOrOpen(str(tmp_path / "a.usda"))
    prim = layer.GetPrimAtPath("/A")
    assert prim.documentation == f'{hidden}\n"" """ ' and prim.attributes["b"].default.path == "x@y@@@z"
    assert _scan(text) == {f"{hidden}.png", "x@y@@@z"}
    assert not _scan(_nested(MAX_USD_NESTING) + "}}}}")  # a stray closing bracket cannot lower the count below 0
    with pytest.raises(
        InputError, match=f"nested deeper than {MAX_USD_NESTING} levels \\(line {MAX_USD_NESTING + 2}\\)"
    ):
        _scan(_nested(MAX_USD_NESTING + 1))
    for kind in ("dictionary d = {\n", "double[] x = [", "double3 x = ("):  # every bracket counts, not only prims
        with pytest.raises(InputError, match="nested deeper"):
            _scan("#usda 1.0\n" + kind * (MAX_USD_NESTING + 1))


@pytest.mark.parametrize("end", ['"abc', "'abc", '"""abc', "/* abc", "@abc", "@@@abc", '"a\nb"', "@a\nb@"])
def test_a_token_that_never_ends_is_refused(end):
    with pytest.raises(InputError, match="never ends"):
        _scan(f'#usda 1.0\ndef "A" {{\n    string s = {end}\n}}\n')
