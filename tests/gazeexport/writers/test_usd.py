"""The USD writer: UsdSkel structure, time samples equal to the Curves, validators, anim-only layers."""

import numpy as np
import pytest
from pxr import Sdf, Usd, UsdGeom, UsdSkel

from gazeexport.animation.animate import animate
from gazeexport.cli import main
from gazeexport.core.errors import InputError
from gazeexport.core.rig import Rig
from gazeexport.validate import validate_file
from gazeexport.writers.usd import usd_bytes
from helpers.tracks import synthetic_track, write_synthetic, write_track_csv
from rigs import load_rig


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    folder = tmp_path_factory.mktemp("usd")
    rig, curves = write_synthetic(folder, formats=("usda", "usdc", "usdz"))
    return rig, curves, folder


@pytest.mark.parametrize("fmt", ["usda", "usdc", "usdz"])
def test_stage_holds_skeleton_animation_and_blend_shapes(written, fmt):
    rig, curves, folder = written
    stage = Usd.Stage.Open(str(folder / f"gaze.{fmt}"))
    assert stage.GetDefaultPrim().GetPath() == Sdf.Path("/Character") and stage.GetDefaultPrim().IsA(UsdSkel.Root)
    assert UsdGeom.GetStageUpAxis(stage) == "Y" and UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert stage.GetTimeCodesPerSecond() == stage.GetFramesPerSecond() == 60.0
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (0.0, len(curves) - 1.0)

    skeleton = UsdSkel.Skeleton(stage.GetPrimAtPath("/Character/Skeleton"))
    assert list(skeleton.GetJointsAttr().Get()) == ["Head", "Head/LeftEye", "Head/RightEye"]
    animation = UsdSkel.Animation(
        stage.GetPrimAtPath(UsdSkel.BindingAPI(skeleton).GetAnimationSourceRel().GetTargets()[0])
    )
    assert list(animation.GetJointsAttr().Get()) == ["Head/LeftEye", "Head/RightEye"]
    shapes = list(animation.GetBlendShapesAttr().Get())
    assert shapes == list(rig.target_names)
    for frame in (0, len(curves) // 2, len(curves) - 1):
        rotations = np.array(
            [
                [q.GetImaginary()[0], q.GetImaginary()[1], q.GetImaginary()[2], q.GetReal()]
                for q in animation.GetRotationsAttr().Get(frame)
            ]
        )
        np.testing.assert_allclose(
            rotations, [curves.rotations["LeftEye"][frame], curves.rotations["RightEye"][frame]], atol=1e-6
        )
        np.testing.assert_allclose(
            animation.GetBlendShapeWeightsAttr().Get(frame), [curves.weights[n][frame] for n in shapes], atol=1e-6
        )

    pupil = stage.GetPrimAtPath("/Character/Eyes_Pupil")
    binding = UsdSkel.BindingAPI(pupil)
    assert list(binding.GetBlendShapesAttr().Get()) == ["pupilDilateLeft", "pupilDilateRight"]
    assert [t.name for t in binding.GetBlendShapeTargetsRel().GetTargets()] == ["pupilDilateLeft", "pupilDilateRight"]
    assert binding.GetSkeletonRel().GetTargets() == [skeleton.GetPath()]
    # UsdSkel's own skinning query: at the last frame the pupil points where the Curves say.
    cache = UsdSkel.Cache()
    cache.Populate(UsdSkel.Root(stage.GetDefaultPrim()), Usd.PrimDefaultPredicate)
    query = cache.GetSkelQuery(skeleton)
    skinning = cache.GetSkinningQuery(pupil)
    points = UsdGeom.Mesh(pupil).GetPointsAttr().Get()
    frame = len(curves) - 1
    transforms = query.ComputeSkinningTransforms(frame)
    assert skinning.ComputeSkinnedPoints(transforms, points, frame)
    left = np.array(points)[np.array(UsdGeom.Mesh(pupil).GetPointsAttr().Get())[:, 0] > 0].mean(
        axis=0
    ) - rig.joint_position("LeftEye")
    from gazeexport.core.rotation import quaternion_matrix

    expected = quaternion_matrix(curves.rotations["LeftEye"][frame]) @ [0, 0, 1]
    assert np.degrees(np.arccos(np.clip(left @ expected / np.linalg.norm(left), -1, 1))) < 0.01


@pytest.mark.parametrize("fmt", ["usda", "usdc", "usdz"])
def test_openusd_validators_pass_our_files(written, fmt):
    report = validate_file(written[2] / f"gaze.{fmt}")
    assert report.count("error") == 0 and report.count("warning") == 0, report.text()
    assert any(c.startswith("OpenUSD validators") for c in report.checkers)


def test_validators_catch_a_broken_binding(written, tmp_path):
    stage = Usd.Stage.Open(str(written[2] / "gaze.usda"))
    stage.GetPrimAtPath("/Character/Eyes_Pupil").RemoveAPI(UsdSkel.BindingAPI)  # skel properties, no SkelBindingAPI
    UsdSkel.BindingAPI(stage.GetPrimAtPath("/Character/Eyes_Iris")).GetBlendShapeTargetsRel().SetTargets([])
    stage.GetRootLayer().Export(str(tmp_path / "broken.usda"))
    report = validate_file(tmp_path / "broken.usda")
    errors = [f"{f.source}: {f.message}" for f in report.findings if f.severity == "error"]
    assert any(e.startswith("OpenUSD validators: MissingSkelBindingAPI") and "Eyes_Pupil" in e for e in errors), errors
    assert any(e.startswith("gazeexport USD checks: /Character/Eyes_Iris: 2 skel:blendShapes but 0") for e in errors), (
        errors
    )
    assert main(["validate", str(tmp_path / "broken.usda")]) == 1


def test_usdz_is_a_valid_package(written, tmp_path):
    folder = written[2]
    assert Sdf.ZipFile.Open(str(folder / "gaze.usdz")).GetFileNames() == ["gaze.usdc"]
    import zipfile  # zipped by hand: compressed, or stored off usdz's 64-byte alignment

    for name, compression in (("deflated", zipfile.ZIP_DEFLATED), ("unaligned", zipfile.ZIP_STORED)):
        with zipfile.ZipFile(tmp_path / f"{name}.usdz", "w", compression) as package:
            package.write(folder / "gaze.usdc", "gaze.usdc")
    deflated = validate_file(tmp_path / "deflated.usdz")
    assert not deflated.ok and "compressed files are not supported" in deflated.text()
    unaligned = validate_file(tmp_path / "unaligned.usdz")
    assert any(f.severity == "error" and f.source == "OpenUSD validators" for f in unaligned.findings), unaligned.text()


def test_usdz_bytes_depend_only_on_content(written, tmp_path):
    rig, curves, folder = written
    import zipfile

    again = usd_bytes(tmp_path / "gaze.usdz", curves, rig)  # OpenUSD stamps the zip with the time of packaging
    assert again == (folder / "gaze.usdz").read_bytes()
    package = zipfile.ZipFile(folder / "gaze.usdz")
    assert [entry.date_time for entry in package.infolist()] == [(1980, 1, 1, 0, 0, 0)] and package.testzip() is None


def test_anim_only_layer_composes_over_a_character(tmp_path):
    rig = load_rig("reference")
    first = animate(synthetic_track(seed=0), rig)
    second = animate(synthetic_track(seed=5), rig)
    (tmp_path / "character.usdc").write_bytes(usd_bytes(tmp_path / "character.usdc", first, rig))
    (tmp_path / "gaze.usda").write_bytes(usd_bytes(tmp_path / "gaze.usda", second, rig, anim_only=True))
    layer = Sdf.Layer.FindOrOpen(str(tmp_path / "gaze.usda"))
    assert layer.GetPrimAtPath("/Character").specifier == Sdf.SpecifierOver
    assert [p.name for p in layer.GetPrimAtPath("/Character").nameChildren] == ["Skeleton", "Gaze"]
    stage = Usd.Stage.CreateInMemory()
    stage.SetTimeCodesPerSecond(60)  # else USD rescales the sublayers' time codes to 24 per second
    stage.GetRootLayer().subLayerPaths = [str(tmp_path / "gaze.usda"), str(tmp_path / "character.usdc")]
    animation = UsdSkel.Animation(stage.GetPrimAtPath("/Character/Gaze"))
    frame = 100
    rotations = animation.GetRotationsAttr().Get(frame)
    assert rotations[0].GetReal() == pytest.approx(second.rotations["LeftEye"][frame][3], abs=1e-6)
    assert rotations[0].GetReal() != pytest.approx(first.rotations["LeftEye"][frame][3], abs=1e-6)
    assert validate_file(tmp_path / "gaze.usda").ok


def test_anim_only_needs_a_skeleton(tmp_path):
    rig = load_rig("reference")
    curves = animate(synthetic_track(), rig)
    boneless = Rig("boneless", (), rig.meshes, rig.materials)
    with pytest.raises(InputError, match="no skeleton"):
        usd_bytes(tmp_path / "gaze.usda", curves, boneless, anim_only=True)


def test_cli_anim_only_rules(tmp_path, capsys):
    track = write_track_csv(tmp_path, "t.csv")
    assert main(["export", str(track), "-o", str(tmp_path / "a.glb"), "--anim-only"]) == 2
    assert "--anim-only writes USD layers only" in capsys.readouterr().err
    assert main(["export", str(track), "-o", str(tmp_path / "a.usdc"), "--anim-only"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.usdc", "t.csv"]


def test_a_rigs_later_usda_is_the_whole_file_spliced(tmp_path, monkeypatch):
    """The first .usda on a rig is written whole, with no extra work; the second and later splice the rig's kept
    prims into the clip's own animation: the bytes equal the whole file written from scratch, for clips of
    other lengths, gaze, blinks and a turning head."""
    from dataclasses import replace

    from gazeexport.writers import usd

    rig = load_rig("reference")
    first = synthetic_track()
    later = [
        synthetic_track(duration_s=2.5, seed=3),
        replace(first, head_yaw_deg=20.0 * np.sin(first.time), head_pitch_deg=np.zeros(len(first.time))),
    ]
    monkeypatch.setattr(usd, "_RIG_TEXTS", {})
    kept = []
    monkeypatch.setattr(usd, "_rig_text", lambda *args, _take=usd._rig_text: kept.append(1) or _take(*args))
    usd_bytes(tmp_path / "a.usda", animate(first, rig), rig)
    assert kept == []  # one clip on a rig: nothing kept, nothing done twice
    for track in later:
        curves = animate(track, rig)
        spliced = usd_bytes(tmp_path / "b.usda", curves, rig)
        monkeypatch.setattr(usd, "_RIG_TEXTS", {})  # a fresh process: written whole
        assert spliced == usd_bytes(tmp_path / "b.usda", curves, rig)
        monkeypatch.setattr(usd, "_RIG_TEXTS", {id(rig): (rig, usd._PENDING)})  # the rig seen once before
    assert kept == [1, 1] and usd._RIG_TEXTS[id(rig)][1] == usd._PENDING


def test_a_rig_text_that_does_not_rebuild_its_file_is_not_used(tmp_path, monkeypatch):
    from gazeexport.writers import usd

    rig, curves = load_rig("reference"), animate(synthetic_track(), load_rig("reference"))
    monkeypatch.setattr(usd, "ANIMATION_OPENING", "no such text")
    assert usd._rig_text(curves, rig) is None
    monkeypatch.setattr(usd, "_RIG_TEXTS", {id(rig): (rig, usd._PENDING)})
    assert usd._usda_text(curves, rig) is None and usd._RIG_TEXTS[id(rig)][1] is None
