"""`gazeexport validate`'s VRM checks: every .vrm and .vrma the tool writes passes them, and hand-broken
copies fail with an error naming the path in the JSON, and hostile values never crash them."""

import copy
from contextlib import contextmanager

import pytest
from hypothesis import given

from gazeexport.cli import main
from gazeexport.validate import validate_file, validate_files, vrm_checks
from gazeexport.validate.report import FileReport
from gazeexport.validate.vrm_checks import SOURCE
from helpers.fuzz import CHANGES, mutate
from helpers.glb_files import glb_of, read_glb


@pytest.fixture(scope="module")
def outputs(avatar_files, tmp_path_factory):
    """name -> path of the VRM 1.0 and 0.x test characters (vrm1.vrm, vrm0.vrm), what `sample` writes for them
    (.vrm and .vrma) and with `-o clip.vrma` (no character)."""
    folder = tmp_path_factory.mktemp("vrm_checks")
    sample = ["sample", "--ocean", "HMLHL", "--duration", "3s"]
    for family in ("vrm1", "vrm0"):
        assert main([*sample, "--rig", str(avatar_files[family]), "-o", str(folder / f"{family}_gaze.vrm")]) == 0
    assert main([*sample, "-o", str(folder / "clip.vrma")]) == 0
    return {path.name: path for path in folder.glob("*.vrm*")} | {f"{f}.vrm": avatar_files[f] for f in ("vrm1", "vrm0")}


def errors(report) -> list[str]:
    return [f.message for f in report.findings if f.severity == "error"]


@pytest.mark.parametrize("name", ["vrm1_gaze.vrm", "vrm1_gaze.vrma", "vrm0_gaze.vrm", "vrm0_gaze.vrma", "clip.vrma"])
def test_every_vrm_and_vrma_we_write_passes(outputs, name):
    report = validate_file(outputs[name])
    assert errors(report) == [], report.text()
    (ran,) = [c for c in report.checkers if c.startswith(SOURCE)]
    expected = {".vrma": "VRMC_vrm_animation 1.0: 0 human bones, 3 expressions, a lookAt; 4 channels"}
    expected[".vrm"] = "VRMC_vrm 1.0: 18 human bones" if name.startswith("vrm1") else "VRM (VRM 0.x): 18 human bones"
    assert expected[outputs[name].suffix] in ran
    vrm_warnings = [f.message for f in report.findings if f.source == SOURCE and f.severity == "warning"]
    assert vrm_warnings == (["$.extensions.VRM.humanoid.humanBones: no chest; VRM 0.x's table of bones marks it "
                             "required (its schema does not)"] if name == "vrm0_gaze.vrm" else [])  # fmt: skip


def test_the_character_s_own_oddities_are_inherited(outputs):
    (report,) = validate_files([outputs["vrm0_gaze.vrm"]], character=outputs["vrm0.vrm"])
    (chest,) = [f for f in report.findings if f.source == SOURCE]
    assert chest.severity == "warning" and chest.message.startswith(f"inherited from {outputs['vrm0.vrm']}: ")
    assert "humanBones: no chest" in chest.message


def broken(outputs, tmp_path, name: str, edit) -> list[str]:
    """The VRM checks' errors for a copy of ``name`` whose JSON ``edit`` changed."""
    document, blob = read_glb(outputs[name])
    document = copy.deepcopy(document)
    edit(document)
    path = tmp_path / f"broken{outputs[name].suffix}"
    path.write_bytes(glb_of(document, blob))
    return [f.message for f in validate_file(path).findings if f.severity == "error" and f.source == SOURCE]


def vrm1(document):
    return document["extensions"]["VRMC_vrm"]


def vrm0(document):
    return document["extensions"]["VRM"]


def vrma(document):
    return document["extensions"]["VRMC_vrm_animation"]


BROKEN = {
    "vrm1 without specVersion": (
        "vrm1_gaze.vrm",
        lambda d: vrm1(d).pop("specVersion"),
        "$.extensions.VRMC_vrm.specVersion: missing; the VRMC_vrm schema requires it",
    ),
    "vrm1 human bone past the nodes": (
        "vrm1_gaze.vrm",
        lambda d: vrm1(d)["humanoid"]["humanBones"]["hips"].update(node=len(d["nodes"])),
        "$.extensions.VRMC_vrm.humanoid.humanBones.hips.node: names node 21, which does not exist (the file has 21)",
    ),
    "vrm1 two bones on one node": (
        "vrm1_gaze.vrm",
        lambda d: vrm1(d)["humanoid"]["humanBones"]["spine"].update(node=17),
        "$.extensions.VRMC_vrm.humanoid.humanBones.spine.node: node 17 is also hips; human bones are unique",
    ),
    "vrm1 a required bone missing": (
        "vrm1_gaze.vrm",
        lambda d: vrm1(d)["humanoid"]["humanBones"].pop("leftFoot"),
        "$.extensions.VRMC_vrm.humanoid.humanBones: missing leftFoot; the VRMC_vrm schema requires it",
    ),
    "vrm1 expression bind past the mesh's targets": (
        "vrm1_gaze.vrm",
        lambda d: vrm1(d)["expressions"]["preset"]["blink"]["morphTargetBinds"][0].update(index=5),
        "$.extensions.VRMC_vrm.expressions.preset.blink.morphTargetBinds[0].index: morph target 5, but mesh 1 has 5",
    ),
    "vrm1 lookAt range of 1e38": (
        "vrm1_gaze.vrm",
        lambda d: vrm1(d)["lookAt"]["rangeMapVerticalUp"].update(inputMaxValue=1e38),
        "$.extensions.VRMC_vrm.lookAt.rangeMapVerticalUp.inputMaxValue is 1e+38; it must be a number above 0 and at "
        "most 180",
    ),
    "vrm1 lookAt output of 1e38": (
        "vrm1_gaze.vrm",
        lambda d: vrm1(d)["lookAt"]["rangeMapHorizontalOuter"].update(outputScale=1e38),
        "$.extensions.VRMC_vrm.lookAt.rangeMapHorizontalOuter.outputScale is 1e+38; it must be a number from 0 to 90",
    ),
    "vrm1 meta without authors": (
        "vrm1_gaze.vrm",
        lambda d: vrm1(d)["meta"].update(authors=[]),
        "$.extensions.VRMC_vrm.meta.authors: Expected array of length >= 1",
    ),
    "vrm1 lookAt type unknown": (
        "vrm1_gaze.vrm",
        lambda d: vrm1(d)["lookAt"].update(type="eyes"),
        "$.extensions.VRMC_vrm.lookAt.type: Invalid enum value 'eyes'",
    ),
    "vrm0 human bone past the nodes": (
        "vrm0_gaze.vrm",
        lambda d: vrm0(d)["humanoid"]["humanBones"][0].update(node=99),
        "$.extensions.VRM.humanoid.humanBones[0].node: names node 99, which does not exist (the file has 21)",
    ),
    "vrm0 blend shape bind past the mesh's targets": (
        "vrm0_gaze.vrm",
        lambda d: vrm0(d)["blendShapeMaster"]["blendShapeGroups"][0]["binds"][0].update(index=7),
        "$.extensions.VRM.blendShapeMaster.blendShapeGroups[0].binds[0]: morph target 7, but mesh 1 has 5",
    ),
    "vrm0 blend shape bind on no mesh": (
        "vrm0_gaze.vrm",
        lambda d: vrm0(d)["blendShapeMaster"]["blendShapeGroups"][0]["binds"][0].update(mesh=2),
        "$.extensions.VRM.blendShapeMaster.blendShapeGroups[0].binds[0]: names mesh 2, which does not exist (the file "
        "has 2)",
    ),
    "vrm0 lookAt range of 1e38": (
        "vrm0_gaze.vrm",
        lambda d: vrm0(d)["firstPerson"]["lookAtVerticalUp"].update(xRange=1e38),
        "$.extensions.VRM.firstPerson.lookAtVerticalUp.xRange is 1e+38; it must be a number above 0 and at most 180",
    ),
    "vrma without specVersion": (
        "clip.vrma",
        lambda d: vrma(d).pop("specVersion"),
        "$.extensions.VRMC_vrm_animation.specVersion: missing; the VRMC_vrm_animation schema requires it",
    ),
    "vrma lookAt past the nodes": (
        "clip.vrma",
        lambda d: vrma(d)["lookAt"].update(node=4),
        "$.extensions.VRMC_vrm_animation.lookAt.node: names node 4, which does not exist (the file has 4)",
    ),
    "vrma expression past the nodes": (
        "clip.vrma",
        lambda d: vrma(d)["expressions"]["preset"]["blink"].update(node=40),
        "$.extensions.VRMC_vrm_animation.expressions.preset.blink.node: names node 40, which does not exist (the "
        "file has 4)",
    ),
    "vrma look expression": (
        "clip.vrma",
        lambda d: vrma(d)["expressions"]["preset"].update(lookUp={"node": 1}),
        "$.extensions.VRMC_vrm_animation.expressions.preset.lookUp: a .vrma carries the gaze in its lookAt; it may "
        "not animate lookUp",
    ),
    "vrma expression channel on a missing sampler": (
        "clip.vrma",
        lambda d: d["animations"][0]["channels"][1].update(sampler=9),
        "$.animations[0].channels[1] (expression blink, translation): names sampler 9, which does not exist",
    ),
    "vrma lookAt keys of the wrong type": (
        "clip.vrma",
        lambda d: d["animations"][0]["samplers"][0].update(output=d["animations"][0]["samplers"][1]["output"]),
        "$.animations[0].channels[0] (lookAt lookAt, rotation): keys are SCALAR, values VEC3; rotation needs SCALAR "
        "and VEC4",
    ),
}


@pytest.mark.parametrize("case", list(BROKEN))
def test_a_broken_copy_fails_naming_the_json_path(outputs, tmp_path, case):
    name, edit, expected = BROKEN[case]
    found = broken(outputs, tmp_path, name, edit)
    assert any(message.startswith(expected) for message in found), found


def test_the_checks_follow_the_extension_not_the_suffix(outputs, tmp_path, capsys):
    document, blob = read_glb(outputs["vrm1_gaze.vrm"])
    vrm1(document)["humanoid"]["humanBones"]["head"]["node"] = 50
    (tmp_path / "character.glb").write_bytes(glb_of(document, blob))  # a VRM named .glb is checked as one
    assert any("humanBones.head.node: names node 50" in m for m in errors(validate_file(tmp_path / "character.glb")))
    del document["extensions"]["VRMC_vrm"]
    document["extensionsUsed"] = []
    (tmp_path / "plain.vrm").write_bytes(glb_of(document, blob))  # a .vrm must be a VRM
    assert "$.extensions: a .vrm holds VRMC_vrm (VRM 1.0) or VRM (VRM 0.x); this file has neither" in errors(
        validate_file(tmp_path / "plain.vrm")
    )
    (tmp_path / "plain.glb").write_bytes(glb_of(document, blob))  # a plain glTF gets no VRM checks
    assert not [c for c in validate_file(tmp_path / "plain.glb").checkers if c.startswith(SOURCE)]
    assert main(["validate", str(tmp_path / "character.glb")]) == 1
    assert (
        "error: [gazeexport VRM checks] $.extensions.VRMC_vrm.humanoid.humanBones.head.node" in capsys.readouterr().out
    )


@contextmanager
def unguarded(add, what):
    yield


@pytest.mark.parametrize("name", ["vrm1_gaze.vrm", "vrm0_gaze.vrm", "clip.vrma"])
@given(changes=CHANGES)
def test_hostile_extension_values_are_findings_never_a_crash(outputs, tmp_path, monkeypatch, name, changes):
    """Mutated VRM extensions (and, for the .vrma, its animation) are reported; the checks themselves never
    raise, even with the guard that turns a malformed part into a finding taken away."""
    monkeypatch.setattr(vrm_checks, "guarded", unguarded)
    document, blob = read_glb(outputs[name])
    document = copy.deepcopy(document)
    mutate([document["extensions"], *document.get("animations", [])[:1]], changes)
    path = tmp_path / f"case{outputs[name].suffix}"
    path.write_bytes(glb_of(document, blob))
    report = FileReport(str(path))
    vrm_checks.check(path, report)
    assert all("\n" not in f.message and f.message for f in report.findings)
