"""gazeexport.formats.usd_files: what a USD file reaches is checked before OpenUSD opens it (asset
paths found in text, crate and package layers; a crate's nesting), the composed stage's nesting
after, and a composed layer's dependencies before it is written. The campaign's end-to-end cases
(export, sample, validate) are in test_fuzz_usd.py."""

from __future__ import annotations

import zipfile

import pytest

from gazeexport.core.errors import InputError
from gazeexport.core.limits import MAX_USD_NESTING
from gazeexport.formats.usd_files import check_composed, check_dependencies, open_layers


def test_a_deep_crate_layer_is_refused_before_it_composes(tmp_path):
    from pxr import Sdf

    layer = Sdf.Layer.CreateNew(str(tmp_path / "deep.usdc"))
    parent = layer.pseudoRoot
    for _ in range(MAX_USD_NESTING + 1):
        parent = Sdf.PrimSpec(parent, "a", Sdf.SpecifierDef)
    layer.Save()
    with pytest.raises(InputError, match=f"prims nested deeper than {MAX_USD_NESTING} levels"):
        open_layers(tmp_path / "deep.usdc", "USD file")
    (tmp_path / "fake.usdc").write_bytes(b"#usda 1.0\n")
    with pytest.raises(InputError, match="not a USD layer"):
        open_layers(tmp_path / "fake.usdc", "USD file")


def test_asset_paths_are_found_in_crate_and_package_layers(tmp_path):
    """A crate's asset paths come from Sdf and UsdUtils (it has no text to scan); a package's layers
    anchor inside the package, and one reaches another layer's package as package.usdz[entry]."""
    from pxr import Sdf

    layer = Sdf.Layer.CreateNew(str(tmp_path / "char.usdc"))
    Sdf.PrimSpec(layer.pseudoRoot, "A", Sdf.SpecifierDef).customData = {"texture": Sdf.AssetPath("/etc/passwd")}
    layer.Save()
    with pytest.raises(InputError, match="asset path '/etc/passwd' is not a relative path"):
        open_layers(tmp_path / "char.usdc", "USD character")
    body = '#usda 1.0\n(\n    subLayers = [@sub/x.usda@]\n)\ndef "A"\n{\n    asset t = @tex.png@\n}\n'
    with zipfile.ZipFile(tmp_path / "pack.usdz", "w") as package:
        package.writestr("body.usda", body)
        package.writestr("tex.png", b"png")
        package.writestr("sub/x.usda", "#usda 1.0\n(\n    subLayers = [@../../up.usda@]\n)\n")
    (tmp_path / "root.usda").write_text("#usda 1.0\n(\n    subLayers = [@pack.usdz[body.usda]@]\n)\n")
    with pytest.raises(
        InputError, match=r"pack.usdz\[sub/x.usda\]: .* '../../up.usda' points outside its .usdz package"
    ):
        open_layers(tmp_path / "root.usda", "USD character")
    with zipfile.ZipFile(tmp_path / "pack.usdz", "w") as package:
        package.writestr("body.usda", body)
        package.writestr("tex.png", b"png")
        package.writestr("sub/x.usda", "#usda 1.0\n")
    reached = [layer.identifier for layer in open_layers(tmp_path / "root.usda", "USD character")]
    assert reached == [str(tmp_path / name) for name in ("root.usda", "pack.usdz[body.usda]", "pack.usdz[sub/x.usda]")]


def test_a_composed_layer_that_reaches_outside_the_character_is_refused(tmp_path):
    (tmp_path / "char").mkdir()
    (tmp_path / "char" / "char.usda").write_text("#usda 1.0\n")
    (tmp_path / "char" / "tex.png").write_bytes(b"png")
    for texture, ok in ((tmp_path / "char" / "tex.png", True), ("/etc/passwd", False)):
        (tmp_path / "flat.usda").write_text(f'#usda 1.0\ndef "A"\n{{\n    asset t = @{texture}@\n}}\n')
        if ok:
            check_dependencies(tmp_path / "flat.usda", tmp_path / "char" / "char.usda", "char.usda")
            continue
        with pytest.raises(InputError, match="char.usda: the composed stage reaches '/etc/passwd'"):
            check_dependencies(tmp_path / "flat.usda", tmp_path / "char" / "char.usda", "char.usda")


def test_a_stage_whose_references_stack_prims_too_deep_is_refused(tmp_path):
    """Each layer within the limit, an internal reference at the end of a 600-deep chain to another makes
    a 1,200-deep stage, which OpenUSD's writers would recurse through (--flatten)."""
    from pxr import Usd

    def chain(name: str, leaf: str) -> str:
        return f'def "{name}"\n{{\n' + 'def "a" {\n' * 599 + leaf + "}\n" * 599 + "}\n"

    reference = 'def "r" (\n    references = </B>\n)\n{\n}\n'
    (tmp_path / "stack.usda").write_text("#usda 1.0\n" + chain("A", reference) + chain("B", ""))
    assert open_layers(tmp_path / "stack.usda", "USD file")  # each layer passes
    stage = Usd.Stage.Open(str(tmp_path / "stack.usda"))
    with pytest.raises(InputError, match=f"the composed stage nests prims deeper than {MAX_USD_NESTING} levels"):
        check_composed(stage, "stack.usda")
