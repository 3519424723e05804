"""gazeexport.retarget.usd_asset: a UsdSkel character gets the gaze as a layer over it, its file untouched,
its own animation playing on, and a stage of several characters asks which.

The characters are our own reference head's USD files, some of them changed in the test.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from gazeexport.cli import main
from helpers.tracks import write_synthetic, write_track_csv


def _skel_query(path, skeleton="/Character/Skeleton"):
    from pxr import Usd, UsdSkel

    stage = Usd.Stage.Open(str(path))
    cache = UsdSkel.Cache()
    cache.Populate(UsdSkel.Root(stage.GetPrimAtPath("/Character")), Usd.TraverseInstanceProxies())
    return stage, cache.GetSkelQuery(UsdSkel.Skeleton(stage.GetPrimAtPath(skeleton)))


def _weights_by_name(query, time) -> dict[str, float]:
    anim = query.GetAnimQuery()
    return dict(zip(anim.GetBlendShapeOrder(), anim.ComputeBlendShapeWeights(time)))


def test_usd_character_gets_a_layer_and_its_file_is_untouched(tmp_path):
    write_synthetic(tmp_path, "char", formats=("usda",))
    digest = hashlib.sha256((tmp_path / "char.usda").read_bytes()).hexdigest()
    for name, extra in (("layer.usda", []), ("flat.usdc", ["--flatten"]), ("packed.usdz", [])):
        assert (
            main(
                [
                    "export",
                    str(write_track_csv(tmp_path)),
                    "--rig",
                    str(tmp_path / "char.usda"),
                    "-o",
                    str(tmp_path / name),
                    *extra,
                ]
            )
            == 0
        )
    assert hashlib.sha256((tmp_path / "char.usda").read_bytes()).hexdigest() == digest
    layer = (tmp_path / "layer.usda").read_text()
    assert "@char.usda@" in layer and "def Mesh" not in layer  # a layer over the character, not a copy

    def eye_transforms(path, time):
        stage, query = _skel_query(path)
        return np.array(query.ComputeJointLocalTransforms(time)), str(query.GetAnimQuery().GetPrim().GetPath())

    for time in (0, 75, 200):
        native, native_source = eye_transforms(tmp_path / "char.usda", time)
        for name in ("layer.usda", "flat.usdc", "packed.usdz"):
            ours, source = eye_transforms(tmp_path / name, time)
            assert source == "/Character/Gaze2" and native_source == "/Character/Gaze"
            np.testing.assert_allclose(ours, native, atol=1e-6)


def test_usd_character_keeps_its_own_animation_playing(tmp_path, capfd):
    """A Skeleton has one animation source: ours carries the character's own animation too, so
    its head motion and shapes play on (at its own time codes: between our frames and past our
    last), while the gaze wins on the eye it also animates."""
    from pxr import Gf, UsdSkel, Vt

    write_synthetic(tmp_path, "char", formats=("usda",))  # 240 frames at 60 time codes per second
    stage, query = _skel_query(tmp_path / "char.usda")
    rest = query.GetSkeleton().GetRestTransformsAttr().Get()  # Head, Head/LeftEye, Head/RightEye
    body = UsdSkel.Animation.Define(stage, "/Character/Body")
    body.CreateJointsAttr(["Head", "Head/LeftEye"])
    body.CreateTranslationsAttr(Vt.Vec3fArray([Gf.Vec3f(rest[i].ExtractTranslation()) for i in (0, 1)]))
    body.CreateScalesAttr(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * 2))
    for code, degrees in ((0.0, 0.0), (37.5, 20.0), (400.0, -15.0)):
        turn = Gf.Rotation(Gf.Vec3d(1, 0, 0), degrees).GetQuat()
        body.CreateRotationsAttr().Set(Vt.QuatfArray([Gf.Quatf(turn), Gf.Quatf(turn)]), code)
    body.CreateBlendShapesAttr(["pupilDilateLeft", "eyeBlinkLeft"])
    body.CreateBlendShapeWeightsAttr().Set(Vt.FloatArray([0.2, 0.9]), 0.0)
    body.CreateBlendShapeWeightsAttr().Set(Vt.FloatArray([0.8, 0.1]), 50.5)
    UsdSkel.BindingAPI(query.GetSkeleton().GetPrim()).GetAnimationSourceRel().SetTargets(["/Character/Body"])
    stage.GetRootLayer().Export(str(tmp_path / "body.usda"))
    stage.GetRootLayer().Reload()  # char.usda stays as our writer wrote it
    digest = hashlib.sha256((tmp_path / "body.usda").read_bytes()).hexdigest()
    for name, extra in (("layer.usda", []), ("flat.usdc", ["--flatten"])):
        assert (
            main(
                [
                    "export",
                    str(write_track_csv(tmp_path)),
                    "--rig",
                    str(tmp_path / "body.usda"),
                    "-o",
                    str(tmp_path / name),
                    *extra,
                ]
            )
            == 0
        )
    out, err = capfd.readouterr()
    assert "/Character/Body goes on playing" in out and "Warning" not in err  # OpenUSD warned of the sublayer path once
    assert hashlib.sha256((tmp_path / "body.usda").read_bytes()).hexdigest() == digest

    body_stage, native_body = _skel_query(tmp_path / "body.usda")  # a query lives only as long as its stage
    char_stage, native_gaze = _skel_query(tmp_path / "char.usda")  # the same track on the same head, by our own writer
    for name in ("layer.usda", "flat.usdc"):
        our_stage, ours = _skel_query(tmp_path / name)
        assert str(ours.GetAnimQuery().GetPrim().GetPath()) == "/Character/Gaze2"
        # the gaze clip's range, not Body's 400
        assert (our_stage.GetStartTimeCode(), our_stage.GetEndTimeCode()) == (0.0, 239.0)
        for time in (0.0, 20.0, 37.5, 38.25, 120.0, 239.0, 300.0, 400.0, 500.0):
            merged = np.array(ours.ComputeJointLocalTransforms(time))
            np.testing.assert_allclose(
                merged[0], np.array(native_body.ComputeJointLocalTransforms(time))[0], atol=1e-6
            )  # head: theirs
            np.testing.assert_allclose(
                merged[1:], np.array(native_gaze.ComputeJointLocalTransforms(time))[1:], atol=1e-6
            )  # eyes: ours
            weights, theirs, gaze = (_weights_by_name(q, time) for q in (ours, native_body, native_gaze))
            assert weights["pupilDilateLeft"] == pytest.approx(theirs["pupilDilateLeft"], abs=1e-6)
            assert weights["eyeBlinkLeft"] == pytest.approx(gaze["eyeBlinkLeft"], abs=1e-6)
        assert _weights_by_name(ours, 25.25)["pupilDilateLeft"] == pytest.approx(0.5, abs=1e-6)


def test_usd_stage_with_two_characters_asks_which(tmp_path, capsys):
    from pxr import Usd

    write_synthetic(tmp_path, "char", formats=("usda",))
    stage = Usd.Stage.CreateNew(str(tmp_path / "two.usda"))
    for name in ("Alice", "Bob"):
        stage.DefinePrim(f"/{name}").GetReferences().AddReference("./char.usda")
    stage.GetRootLayer().Save()
    command = [
        "export",
        str(write_track_csv(tmp_path)),
        "--rig",
        str(tmp_path / "two.usda"),
        "-o",
        str(tmp_path / "bob.usda"),
    ]
    assert main(command) == 2
    assert "choose one with --character /Alice/Skeleton or /Bob/Skeleton" in capsys.readouterr().err
    assert main([*command, "--character", "Carol"]) == 2
    assert (
        "--character Carol: no Skeleton at or under a prim of that name or path "
        "(skeletons: /Alice/Skeleton, /Bob/Skeleton)"
    ) in capsys.readouterr().err
    for chosen in ("Bob", "/Bob", "/Bob/Skeleton"):
        assert main([*command, "--character", chosen, "--force"]) == 0
        layer = Usd.Stage.Open(str(tmp_path / "bob.usda"))
        # each has its Gaze from char.usda
        assert layer.GetPrimAtPath("/Bob/Gaze2") and not layer.GetPrimAtPath("/Alice/Gaze2")
        sources = {
            name: layer.GetPrimAtPath(f"/{name}/Skeleton").GetRelationship("skel:animationSource").GetTargets()
            for name in ("Alice", "Bob")
        }
        assert sources == {"Alice": ["/Alice/Gaze"], "Bob": ["/Bob/Gaze2"]}


def test_a_usd_characters_files_are_its_layers_and_what_its_asset_paths_name(tmp_path, capfd):
    import os

    from pxr import Sdf, Usd

    from gazeexport.retarget.avatar import load_avatar

    write_synthetic(tmp_path, "char", formats=("usdc", "usdz"))
    for name in ("ref.usda", "pay.usda"):
        part = Usd.Stage.CreateNew(str(tmp_path / name))
        part.SetDefaultPrim(part.DefinePrim("/Part"))
        part.GetRootLayer().Save()
    (tmp_path / "skin.png").write_bytes(b"png")
    stage = Usd.Stage.CreateNew(str(tmp_path / "top.usda"))
    stage.GetRootLayer().subLayerPaths.append("char.usdc")
    prim = stage.DefinePrim("/Props")
    prim.GetReferences().AddReference("./ref.usda")
    prim.GetPayloads().AddPayload("./pay.usda")
    prim.CreateAttribute("texture", Sdf.ValueTypeNames.Asset).Set(Sdf.AssetPath("./skin.png"))
    prim.CreateAttribute("lost", Sdf.ValueTypeNames.Asset).Set(Sdf.AssetPath("./missing.png"))
    stage.GetRootLayer().Save()
    capfd.readouterr()
    files = {os.path.realpath(p) for p in load_avatar(tmp_path / "top.usda").input_files()}
    names = ("top.usda", "char.usdc", "ref.usda", "pay.usda", "skin.png")
    assert files == {os.path.realpath(tmp_path / name) for name in names}  # missing.png resolves to nothing
    assert {p.name for p in load_avatar(tmp_path / "char.usdz").input_files()} == {"char.usdz"}  # a package is one
    assert capfd.readouterr().err == ""  # listing them warns of nothing
    track, referenced = write_track_csv(tmp_path), (tmp_path / "ref.usda").read_bytes()
    assert (
        main(["export", str(track), "--rig", str(tmp_path / "top.usda"), "-o", str(tmp_path / "ref.usda"), "--force"])
        == 2
    )
    assert "an input of this command" in capfd.readouterr().err and (tmp_path / "ref.usda").read_bytes() == referenced
