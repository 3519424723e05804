"""Hostile USD characters: the reference head with its Skeleton overridden by random joint names
(duplicates, unknown and malformed paths) and rest transforms (NaN, infinity, huge, zero or
mirrored scale), and a random Skeleton prim scale, through load_avatar and avatar_files: one
line (InputError) or a layer whose gaze is finite; and the fuzz campaign's USD cases, one by one,
as one line on stderr and exit status 2 from ``gazeexport export``.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from collections import Counter

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gazeexport.animation.animate import bake
from gazeexport.cli import main
from gazeexport.core.limits import MAX_USD_NESTING, MAX_USD_PRIMS
from gazeexport.core.track import GazeTrack
from helpers.fuzz import outcome
from helpers.tracks import write_synthetic, write_track_csv

JOINTS = ["Head", "Head/LeftEye", "Head/RightEye"]
NAMES = [*JOINTS, "LeftEye", "Head/LeftEye/Iris", "Neck", "Head/Left Eye", ""]
ODD = [0.0, 0.031, -0.031, 0.125, 1e300, -1e300, math.nan, math.inf, -math.inf]
SCALES = [1.0, 2.0, 0.0, -1.0, 1e-300, 1e300, math.nan, math.inf]
TALLY: Counter = Counter()


@pytest.fixture(scope="module")
def head(tmp_path_factory):
    """A folder with the reference head as char.usdc and a one-second track."""
    folder = tmp_path_factory.mktemp("usd-fuzz")
    write_synthetic(folder, "char", formats=("usdc",))
    return folder


@pytest.fixture(scope="module", autouse=True)
def _report_tally():
    yield
    if TALLY:
        print(f"\nUSD fuzz: {dict(TALLY)}")


def _track() -> GazeTrack:
    frames = np.arange(31)
    return GazeTrack(
        frames / 30.0, 0.5 + 0.2 * np.sin(frames / 5), 0.5 + 0.1 * np.cos(frames / 7), 3.0 + 0 * frames, 0 * frames
    )


def _character(folder, joints, transforms, root_scale):
    """folder/caseN.usda: a layer over char.usdc that overrides its Skeleton."""
    from pxr import Gf, Usd, UsdGeom, UsdSkel, Vt

    path = folder / f"case{sum(1 for _ in folder.glob('case*.usda'))}.usda"  # a new name: OpenUSD keeps layers open
    stage = Usd.Stage.CreateNew(str(path))
    stage.GetRootLayer().subLayerPaths.append("char.usdc")
    skeleton = UsdSkel.Skeleton(stage.OverridePrim("/Character/Skeleton"))
    if joints is not None:
        skeleton.CreateJointsAttr(joints)
    if transforms is not None:
        skeleton.CreateRestTransformsAttr(Vt.Matrix4dArray([Gf.Matrix4d(*m.ravel().tolist()) for m in transforms]))
    if root_scale is not None:
        UsdGeom.Xformable(skeleton.GetPrim()).AddScaleOp().Set(Gf.Vec3f(root_scale, 1.0, 1.0))
    stage.GetRootLayer().Save()
    return path


def _matrix(translation, scale, shear):
    m = np.eye(4)
    with np.errstate(invalid="ignore"):  # inf * 0
        m[:3, :3] *= scale
    m[0, 1] = shear
    m[3, :3] = translation  # USD's row-vector convention: translation in the last row
    return m


MATRICES = st.builds(
    _matrix,
    st.lists(st.one_of(st.sampled_from(ODD), st.floats(-1, 1)), min_size=3, max_size=3),
    st.sampled_from(SCALES),
    st.sampled_from([0.0, 0.0, 0.5]),
)


def _finite_gaze(path) -> bool:
    from pxr import Usd

    stage = Usd.Stage.Open(str(path))
    values = [
        np.asarray(attribute.Get(code), float)
        for prim in stage.TraverseAll()
        for attribute in prim.GetAttributes()
        for code in [Usd.TimeCode.Default(), *attribute.GetTimeSamples()]
        if attribute.Get(code) is not None
        if attribute.GetName() in ("rotations", "blendShapeWeights", "translations", "scales")
    ]
    return bool(values) and all(np.isfinite(v).all() for v in values)


@given(
    joints=st.one_of(st.just(JOINTS), st.lists(st.sampled_from(NAMES), max_size=4), st.none()),
    transforms=st.one_of(st.none(), st.lists(MATRICES, min_size=1, max_size=4)),
    root_scale=st.one_of(st.none(), st.sampled_from(SCALES)),
)
def test_mutated_usd_character_is_refused_in_one_line_or_animated_finitely(head, joints, transforms, root_scale):
    from gazeexport.retarget.avatar import avatar_files, load_avatar

    path = _character(head, joints, transforms, root_scale)
    files = outcome(TALLY, lambda: avatar_files(load_avatar(path), bake(_track(), fps=30.0), head / "out.usda"))
    if files is None:
        return
    for out, data in files.items():
        out.write_bytes(data)
        assert _finite_gaze(out)


def _edit(line_from: str, line_to: str):
    return lambda text: text.replace(line_from, line_to, 1)


def _nan_rest(text: str) -> str:
    """The left eye's rest translation (the second restTransforms matrix) made NaN."""
    at = text.index("restTransforms = [")
    return text[:at] + text[at:].replace("(0.031, 0.125, 0.075, 1)", "(nan, 0.125, 0.075, 1)", 1)


CASES = {
    "duplicate joint": _edit('"Head/LeftEye", "Head/RightEye"]', '"Head/LeftEye", "Head/LeftEye"]'),
    "duplicate root joint": _edit('["Head", "Head/LeftEye"', '["Head", "Head"'),
    "NaN rest pose": lambda text: _nan_rest(text),
    "truncated file": lambda text: text[: len(text) // 2],
    "not USD": lambda text: "#usda 1.0\n(\n    defaultPrim = \n",
}


@pytest.fixture(scope="module")
def char_usda(tmp_path_factory):
    folder = tmp_path_factory.mktemp("usd-cases")
    write_synthetic(folder, "char", formats=("usda",))
    return (folder / "char.usda").read_text(), write_track_csv(folder)


def _refused(capsys, rig, track, out) -> str:
    status = main(["export", str(track), "--rig", str(rig), "-o", str(out)])
    err = capsys.readouterr().err
    assert status == 2 and len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err and not out.exists()
    return err


@pytest.mark.parametrize("case", sorted(CASES))
def test_campaign_usd_case_is_one_line(tmp_path, capsys, char_usda, case):
    text, track = char_usda
    changed = CASES[case](text)
    assert changed != text
    (tmp_path / "char.usda").write_text(changed)
    err = _refused(capsys, tmp_path / "char.usda", track, tmp_path / "out.usda")
    if case.startswith("duplicate"):
        assert "more than once; each joint path must be unique" in err
    if case == "NaN rest pose":
        assert "joint 'Head/LeftEye' has a rest transform that is not finite" in err


def test_campaign_usd_character_that_is_no_file(tmp_path, capsys, char_usda):
    _, track = char_usda
    os.mkfifo(tmp_path / "fifo.usda")
    _refused(capsys, tmp_path / "fifo.usda", track, tmp_path / "out.usda")
    (tmp_path / "zero.usda").symlink_to("/dev/zero")
    _refused(capsys, tmp_path / "zero.usda", track, tmp_path / "out2.usda")


def test_validate_reports_non_finite_time_samples(tmp_path, char_usda):
    from pxr import Gf, Usd, Vt

    from gazeexport.validate import validate_file

    text, _ = char_usda
    (tmp_path / "char.usda").write_text(text)
    stage = Usd.Stage.Open(str(tmp_path / "char.usda"))
    stage.GetPrimAtPath("/Character/Gaze").GetAttribute("rotations").Set(
        Vt.QuatfArray([Gf.Quatf(math.nan, 0, 0, 0)] * 2), 3.0
    )
    stage.GetRootLayer().Save()
    report = validate_file(tmp_path / "char.usda")
    errors = [f.message for f in report.findings if f.severity == "error"]
    assert errors == [
        "/Character/Gaze.rotations: 1 of 240 time samples are not finite (NaN or infinity), the first at time code 3"
    ]


def test_campaign_skeleton_of_100000_joints_is_checked_in_one_pass(tmp_path, char_usda):
    """The repeated joint is found in one pass: comparing every joint with every other took 8.8 s
    for 20,000 joints, so 100,000 would take minutes; the child's timeout fails the test then."""
    from pxr import Usd, UsdSkel

    text, track = char_usda
    (tmp_path / "char.usda").write_text(text)
    stage = Usd.Stage.CreateNew(str(tmp_path / "many.usda"))
    stage.GetRootLayer().subLayerPaths.append("char.usda")
    joints = [*JOINTS, *(f"Head/J{i}" for i in range(100_000 - len(JOINTS) - 1)), "Head/J0"]
    UsdSkel.Skeleton(stage.OverridePrim("/Character/Skeleton")).CreateJointsAttr(joints)
    stage.GetRootLayer().Save()
    out = tmp_path / "out.usda"
    command = [sys.executable, "-m", "gazeexport", "export", str(track), "--rig", str(tmp_path / "many.usda")]
    result = subprocess.run([*command, "-o", str(out)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert "names joint 'Head/J0' more than once" in result.stderr and not out.exists()


def test_a_stage_composing_more_prims_than_the_limit_is_refused_in_one_line(tmp_path, capsys, char_usda):
    """References multiply prims: 101 prims referencing one layer of 200 compose 20,301 from 13 kB of text."""
    text, track = char_usda
    folder = _character_folder(tmp_path, text)
    trees = "".join(f'    def Xform "t{i}"\n    {{\n    }}\n' for i in range(200))
    grove = f'#usda 1.0\n(\n    defaultPrim = "Grove"\n)\n\ndef Xform "Grove"\n{{\n{trees}}}\n'
    (folder / "grove.usda").write_text(grove)
    groves = MAX_USD_PRIMS // 200 + 1
    body = "".join(
        f'    def "g{i}" (\n        references = @grove.usda@\n    )\n    {{\n    }}\n' for i in range(groves)
    )
    rig = _over(folder / "forest.usda", body=body)
    err = _refused(capsys, rig, track, tmp_path / "out.usda")
    assert f"forest.usda: its layers could compose more than {MAX_USD_PRIMS} prims" in err
    assert main(["validate", str(rig)]) == 2
    assert f"more than {MAX_USD_PRIMS} prims" in capsys.readouterr().err


def test_layers_that_double_their_prims_at_each_reference_are_refused_before_composing(tmp_path, capsys, char_usda):
    """22 layers of about 100 bytes, each prim referencing the next layer twice, compose 4 million prims: OpenUSD
    took 5 GiB and aborted on a 6 GiB cap. The bound on the layers refuses them before anything composes."""
    text, track = char_usda
    folder = _character_folder(tmp_path, text)
    for level in range(22):
        children = (
            "".join(f'    def Xform "{c}" (references = @./l{level + 1}.usda@</R>) {{}}\n' for c in "ab")
            if level < 21
            else '    def Xform "leaf" {}\n'
        )
        (folder / f"l{level}.usda").write_text(
            f'#usda 1.0\n(\n    defaultPrim = "R"\n)\ndef Xform "R"\n{{\n{children}}}\n'
        )
    rig = _over(folder / "laughs.usda", body='    def "L" (\n        references = @l0.usda@\n    )\n    {\n    }\n')
    err = _refused(capsys, rig, track, tmp_path / "out.usda")
    assert f"laughs.usda: its layers could compose more than {MAX_USD_PRIMS} prims" in err
    assert main(["validate", str(rig)]) == 2
    assert f"could compose more than {MAX_USD_PRIMS} prims" in capsys.readouterr().err


def _character_folder(tmp_path, text: str):
    """tmp_path/char/char.usda (the reference head) and tmp_path/outside/x.usda, a layer outside its folder."""
    (tmp_path / "char").mkdir()
    (tmp_path / "char" / "char.usda").write_text(text)
    (tmp_path / "outside").mkdir()
    (tmp_path / "outside" / "x.usda").write_text("#usda 1.0\n")
    return tmp_path / "char"


def _over(path, metadata: str = "", body: str = "", sublayers: str = "@char.usda@"):
    """A layer at ``path`` over char.usda: its sublayers, and an over of /Character with ``metadata`` and ``body``."""
    path.write_text(
        f'#usda 1.0\n(\n    subLayers = [{sublayers}]\n)\n\nover "Character" (\n{metadata}\n)\n{{\n{body}\n}}\n'
    )
    return path


def _run(*arguments) -> subprocess.CompletedProcess:
    """gazeexport in a child process, so a hang or a crash of OpenUSD fails the test instead of ending it."""
    command = [sys.executable, "-m", "gazeexport", *map(str, arguments)]
    return subprocess.run(command, capture_output=True, text=True, timeout=120)


def _one_line(result: subprocess.CompletedProcess, words: str) -> None:
    assert result.returncode == 2 and result.stderr.count("\n") == 1, (result.returncode, result.stderr)
    assert result.stderr.startswith("gazeexport: error: ") and words in result.stderr, result.stderr


@pytest.mark.parametrize("output, extra", [("out.usda", []), ("out.usdz", []), ("flat.usdc", ["--flatten"])])
def test_campaign_absolute_asset_path_is_refused_and_nothing_written(tmp_path, capsys, char_usda, output, extra):
    """``@/etc/passwd@`` in an attribute had a .usdz pack the machine's /etc/passwd."""
    text, track = char_usda
    rig = _over(_character_folder(tmp_path, text) / "secret.usda", body="    asset secret = @/etc/passwd@")
    status = main(["export", str(track), "--rig", str(rig), "-o", str(tmp_path / output), *extra])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and "asset path '/etc/passwd' is not a relative path" in err, err
    assert not (tmp_path / output).exists()
    assert main(["validate", str(rig)]) == 2 and "'/etc/passwd' is not a relative path" in capsys.readouterr().err


@pytest.mark.parametrize(
    "arc",
    [
        {"sublayers": "@char.usda@, @../outside/x.usda@"},
        {"metadata": "    prepend references = @../outside/x.usda@"},
        {"metadata": "    prepend payload = @../outside/x.usda@"},
        {"metadata": "    prepend references = @link.usda@"},  # a link inside the folder, to a file outside
    ],
    ids=["sublayer", "reference", "payload", "symlink"],
)
def test_campaign_layer_outside_the_character_folder_is_refused(tmp_path, capsys, char_usda, arc):
    """``--flatten`` had copied such a layer into the output."""
    text, track = char_usda
    folder = _character_folder(tmp_path, text)
    (folder / "link.usda").symlink_to(tmp_path / "outside" / "x.usda")
    rig = _over(folder / "rig.usda", **arc)
    for output, extra in (("flat.usda", ["--flatten"]), ("layer.usda", [])):
        status = main(["export", str(track), "--rig", str(rig), "-o", str(tmp_path / output), *extra])
        err = capsys.readouterr().err
        assert status == 2 and err.count("\n") == 1 and "points outside the USD character's folder" in err, err
        assert not (tmp_path / output).exists()


def test_campaign_fifo_sublayer_is_refused_at_once(tmp_path, char_usda):
    """A sublayer that is a FIFO had OpenUSD wait on it for ever, in export and in validate."""
    text, track = char_usda
    folder = _character_folder(tmp_path, text)
    os.mkfifo(folder / "fifo.usda")
    rig = _over(folder / "rig.usda", sublayers="@char.usda@, @fifo.usda@")
    _one_line(_run("export", track, "--rig", rig, "-o", tmp_path / "out.usda"), "is not a regular file (a pipe")
    _one_line(_run("validate", rig), "is not a regular file (a pipe")
    assert not (tmp_path / "out.usda").exists()


def test_campaign_100000_deep_prims_are_refused_before_openusd_parses_them(tmp_path, char_usda):
    """Prims nested 100,000 deep overflowed the stack of OpenUSD's text parser (a segmentation fault)."""
    text, track = char_usda
    deep = 'def "a" {\n' * 100_000 + "}\n" * 100_000
    rig = _over(_character_folder(tmp_path, text) / "deep.usda", body=deep)
    words = f"deep.usda: nested deeper than {MAX_USD_NESTING} levels (line "
    _one_line(_run("export", track, "--rig", rig, "-o", tmp_path / "out.usda"), words)
    _one_line(_run("sample", "--ocean", "HMLHL", "--duration", "1s", "--rig", rig, "-o", tmp_path / "s.usda"), words)
    _one_line(_run("validate", rig), words)
    assert not any(tmp_path.glob("*.usda"))


def test_character_with_layers_and_a_texture_in_its_folder_still_exports_and_validates(tmp_path, capsys, char_usda):
    """Relative sublayers, references, payloads and textures inside the folder (``..`` that stays in
    it included) are read; the .usdz packs the texture; a layer written elsewhere validates with
    --character."""
    import zipfile

    text, track = char_usda
    folder = _character_folder(tmp_path, text)
    (folder / "parts").mkdir()
    (folder / "textures").mkdir()
    (folder / "textures" / "skin.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    _over(folder / "parts" / "look.usda", body="    asset skin = @../textures/skin.png@", sublayers="")
    (folder / "parts" / "prop.usda").write_text('#usda 1.0\n(\n    defaultPrim = "Prop"\n)\n\ndef Xform "Prop"\n{\n}\n')
    rig = folder / "rig.usda"
    rig.write_text(
        '#usda 1.0\n(\n    defaultPrim = "Character"\n    metersPerUnit = 1\n    upAxis = "Y"\n'
        "    subLayers = [@parts/look.usda@, @char.usda@]\n)\n\n"
        'over "Character"\n{\n    def "Prop" (\n        prepend references = @./parts/prop.usda@\n'
        "        prepend payload = @parts/prop.usda@\n    )\n    {\n    }\n}\n"
    )
    for output, extra in (("layer.usda", []), ("flat.usdc", ["--flatten"]), ("packed.usdz", [])):
        assert main(["export", str(track), "--rig", str(rig), "-o", str(folder / output), *extra]) == 0, output
    with zipfile.ZipFile(folder / "packed.usdz") as package:
        assert [name.rsplit("/", 1)[-1] for name in package.namelist()][1:] == ["skin.png"]
    (tmp_path / "out").mkdir()
    assert main(["export", str(track), "--rig", str(rig), "-o", str(tmp_path / "out" / "elsewhere.usda")]) == 0
    capsys.readouterr()
    for path, extra in ((folder / "layer.usda", []), (tmp_path / "out" / "elsewhere.usda", ["--character", str(rig)])):
        assert main(["validate", str(path), *extra]) == 0, capsys.readouterr()
    assert main(["validate", str(tmp_path / "out" / "elsewhere.usda")]) == 2
    assert "name the character with --character" in capsys.readouterr().err
