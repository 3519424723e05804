"""gazeexport.formats.usd_prim_bound: the prim count bounded on the layers is never below what OpenUSD
composes from them, on random stages of references, payloads, internal references, inherits, variants
and sublayers, and equals it where nothing merges or multiplies; a cycle it refuses is one OpenUSD
reports."""

from __future__ import annotations

import itertools
import tempfile
from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st
from pxr import Sdf, Usd

from gazeexport.formats.usd_prim_bound import ArcCycle, composed_prims_bound

NAMES = "abc"
ARCS = ("reference", "payload", "internal", "inherit", "variant", "none")


def _composed(path: Path) -> int:
    """Prims of the stage OpenUSD composes on ``path``, counted as usd_files.check_composed counts them."""
    stage = Usd.Stage.Open(str(path))
    prototypes = (Usd.PrimRange.AllPrims(prototype) for prototype in stage.GetPrototypes())
    return sum(1 for _ in itertools.chain(stage.TraverseAll(), *prototypes))


def _bound(path: Path, limit: int = 10**6) -> int:
    held = [Sdf.Layer.FindOrOpen(str(layer)) for layer in sorted(path.parent.glob("*.usda"))]  # as open_layers holds
    return composed_prims_bound(held[[Path(h.realPath) for h in held].index(path)], limit)


layer_plan = st.fixed_dictionaries(
    {
        "tree": st.lists(st.tuples(st.sampled_from(NAMES), st.sampled_from(NAMES)), max_size=5),
        "arcs": st.lists(st.tuples(st.sampled_from(ARCS), st.integers(0, 3)), max_size=4),
        "sublayer": st.integers(-1, 3),
    }
)


def _write(folder: Path, plans: list[dict]) -> Path:
    """One layer per plan, l0.usda first: /R (the defaultPrim) with the plan's two-level children, a class
    /C with one child, and the plan's arcs on /R's children (a target index past the last layer wraps, so
    cycles happen)."""
    count = len(plans)
    for index, plan in enumerate(plans):
        layer = Sdf.Layer.CreateNew(str(folder / f"l{index}.usda"))
        layer.defaultPrim = "R"
        Sdf.CreatePrimInLayer(layer, "/R").specifier = Sdf.SpecifierDef
        Sdf.CreatePrimInLayer(layer, "/C/k").specifier = Sdf.SpecifierDef
        layer.GetPrimAtPath("/C").specifier = Sdf.SpecifierClass
        for first, second in plan["tree"]:
            Sdf.CreatePrimInLayer(layer, f"/R/{first}/{second}")
        for number, (kind, target) in enumerate(plan["arcs"]):
            spec = Sdf.CreatePrimInLayer(layer, f"/R/arc{number}")
            spec.specifier = Sdf.SpecifierDef
            other = f"./l{target % count}.usda"
            if kind == "reference":
                spec.referenceList.Prepend(Sdf.Reference(other))
            elif kind == "payload":
                spec.payloadList.Prepend(Sdf.Payload(other, "/R"))
            elif kind == "internal":
                spec.referenceList.Prepend(Sdf.Reference("", "/C"))
            elif kind == "inherit":
                spec.inheritPathList.Prepend("/C")
            elif kind == "variant":
                variants = Sdf.VariantSetSpec(spec, "look")
                for choice in ("x", "y"):
                    inner = Sdf.VariantSpec(variants, choice).primSpec
                    Sdf.PrimSpec(inner, f"in_{choice}", Sdf.SpecifierDef)
                spec.variantSelections["look"] = "x"
        if plan["sublayer"] > index:
            layer.subLayerPaths.append(f"./l{plan['sublayer'] % count}.usda")
        layer.Save()
    return folder / "l0.usda"


@given(st.lists(layer_plan, min_size=1, max_size=4))
def test_the_bound_is_never_below_what_openusd_composes(plans):
    with tempfile.TemporaryDirectory() as folder:
        top = _write(Path(folder), plans)
        try:
            bound = _bound(top)
        except ArcCycle:  # refused: OpenUSD reports the cycle too
            errors = Usd.Stage.Open(str(top)).GetCompositionErrors()
            assert any(type(error).__name__ == "ErrorArcCycle" for error in errors), errors
            return
        assert bound >= _composed(top)


@given(st.lists(st.tuples(st.sampled_from(NAMES), st.sampled_from(NAMES)), max_size=6), st.integers(1, 3))
def test_the_bound_is_exact_for_references_to_plain_trees(tree, copies):
    """``copies`` prims each referencing one layer with a plain tree: nothing merges, every arc is composed."""
    with tempfile.TemporaryDirectory() as folder:
        base = Path(folder)
        asset = Sdf.Layer.CreateNew(str(base / "asset.usda"))
        asset.defaultPrim = "R"
        Sdf.CreatePrimInLayer(asset, "/R").specifier = Sdf.SpecifierDef
        for first, second in tree:
            Sdf.CreatePrimInLayer(asset, f"/R/{first}/{second}").specifier = Sdf.SpecifierDef
        asset.Save()
        top = Sdf.Layer.CreateNew(str(base / "top.usda"))
        for copy in range(copies):
            Sdf.CreatePrimInLayer(top, f"/Top/c{copy}").referenceList.Prepend(Sdf.Reference("./asset.usda"))
        top.Save()
        assert _bound(base / "top.usda") == _composed(base / "top.usda")


def test_the_count_stops_at_the_limit(tmp_path):
    """Each of 30 layers references the next twice: 2**30 prims, counted up to the limit and no further."""
    for level in range(30):
        layer = Sdf.Layer.CreateNew(str(tmp_path / f"l{level}.usda"))
        layer.defaultPrim = "R"
        Sdf.CreatePrimInLayer(layer, "/R").specifier = Sdf.SpecifierDef
        for child in ("a", "b") if level < 29 else ():
            Sdf.CreatePrimInLayer(layer, f"/R/{child}").referenceList.Prepend(Sdf.Reference(f"./l{level + 1}.usda"))
        layer.Save()
    assert _bound(tmp_path / "l0.usda", limit=1000) == 1001
    assert _bound(tmp_path / "l20.usda") == 2**10 - 1 == _composed(tmp_path / "l20.usda")
