"""Hostile glTF characters: a mutated file is read cleanly (a result or one InputError line) and
validated without a crash; and a regression corpus of the cases a fuzz campaign found, each
through the CLI (export: exit 2 and one line; validate: exit 1 and a report, no traceback).

Counts of the property tests' outcomes are printed at the end of the module's run (run it with
``FUZZ_EXAMPLES=2000`` for a bigger budget).
"""

from __future__ import annotations

import json
import math
import os
import signal
import struct
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gazeexport.animation.animate import bake
from gazeexport.cli import main
from gazeexport.core.errors import InputError
from gazeexport.core.limits import MAX_GLTF_NODES
from gazeexport.formats import glb
from gazeexport.retarget import gltf_asset
from gazeexport.retarget.avatar import avatar_files, load_avatar
from gazeexport.validate import khronos, validate_file
from helpers.fuzz import mutate, set_value
from helpers.glb_files import glb_of
from helpers.tracks import synthetic_track, write_synthetic, write_track_csv

HANG_S = 60  # a case that takes longer counts as a hang (and fails)
OUTCOMES: Counter = Counter()


class Hang(Exception):
    pass


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """(folder, document, BIN chunk, GLB bytes) of the reference head's GLB; and the outcome counts at the end."""
    folder = tmp_path_factory.mktemp("fuzz")
    write_synthetic(folder, "ref", formats=("glb",))
    asset = gltf_asset.read_asset(folder / "ref.glb")
    yield folder, asset.document, asset.bin_chunk, (folder / "ref.glb").read_bytes()
    if OUTCOMES:
        line = ", ".join(f"{key} {value}" for key, value in sorted(OUTCOMES.items()))
        print(f"\nfuzz outcomes: {line}")


@pytest.fixture
def no_khronos(monkeypatch):
    """The property tests run our checks only: the Khronos validator takes a second per file."""
    monkeypatch.setattr(khronos, "unavailable_reason", lambda: "skipped in the property tests")


def _alarm(signum, frame):
    raise Hang


def _exercise(folder: Path, data: bytes, kind: str) -> None:
    """Read ``data`` as a character (and, when it reads, map and animate it), then validate it;
    count the outcome. Anything but a clean InputError line or a report fails."""
    path = folder / "case.glb"
    path.write_bytes(data)
    OUTCOMES[f"{kind} tried"] += 1
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(HANG_S)
    started = time.monotonic()
    try:
        try:
            gltf_asset.read_asset_bytes(path, data)
            avatar_files(load_avatar(path), bake(synthetic_track(1.0)), folder / "case_out.glb")
            OUTCOMES[f"{kind} read and animated"] += 1
        except InputError as error:
            assert "\n" not in str(error) and str(error), repr(error)
            OUTCOMES[f"{kind} clean errors"] += 1
        report = validate_file(path)
        assert "\n" not in "".join(f.message for f in report.findings)
    except Hang:
        OUTCOMES[f"{kind} hangs"] += 1
        raise
    except Exception:
        OUTCOMES[f"{kind} other exceptions"] += 1
        raise
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
        OUTCOMES[f"{kind} slowest ms"] = max(OUTCOMES[f"{kind} slowest ms"], int(1000 * (time.monotonic() - started)))


# (a) properties: byte-level and JSON-level mutations of a valid GLB

spots = st.one_of(st.integers(0, 40), st.integers(0, 20000), st.integers(0, 2**31))  # header, JSON, anywhere


@given(
    flips=st.lists(st.tuples(spots, st.integers(0, 255)), max_size=6),
    cut=st.none() | spots,
)
def test_a_mutated_container_reads_cleanly_and_validates(source, no_khronos, flips, cut):
    folder, _, _, data = source
    data = bytearray(data)
    for spot, value in flips:
        data[spot % len(data)] = value
    if cut is not None:
        data = data[: cut % (len(data) + 1)]
    _exercise(folder, bytes(data), "container")


HOSTILE_VALUES = st.one_of(
    st.sampled_from([0, 1, 7, -1, -4, 2**31, 2**40, 10**30, math.nan, math.inf, -math.inf, "", "x", [], {}, None]),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6),
    st.lists(st.integers(-3, 60), max_size=5),
    st.dictionaries(st.sampled_from(["node", "index", "uri", "byteLength", "count"]), st.integers(-3, 60), max_size=2),
)


@given(
    changes=st.lists(
        st.tuples(st.integers(0, 10**6), st.booleans(), HOSTILE_VALUES),
        min_size=1,
        max_size=3,
    )
)
def test_a_mutated_document_reads_cleanly_and_validates(source, no_khronos, changes):
    folder, document, blob, _ = source
    document = json.loads(json.dumps(document))
    mutate([document], changes)
    text = json.dumps(document).replace("-Infinity", "-1e400").replace("Infinity", "1e400")  # inf as JSON can hold it
    _exercise(folder, glb.join(text.encode(), blob), "document")


# (b) the regression corpus: every case the campaign found


MARK = 31415.9265  # a number the test replaces in the JSON text, for what json.dumps cannot write
EXPORT_CASES = {
    "accessor a number": (set_value(("accessors", 0), 5), r"\$\.accessors\[0\]: Expected object, got int"),
    "bufferView a number": (set_value(("bufferViews", 0), 5), r"\$\.bufferViews\[0\]: Expected object"),
    "buffer a number": (set_value(("buffers", 0), 5), r"\$\.buffers\[0\]: Expected object"),
    "node a number": (set_value(("nodes", 0), 5), r"\$\.nodes\[0\]: Expected object"),
    "mesh a number": (set_value(("meshes", 0), 5), r"\$\.meshes\[0\]: Expected object"),
    "primitive a number": (set_value(("meshes", 0, "primitives", 0), 5), r"\$\.meshes\[0\]\.primitives\[0\]: Expected"),
    "children a number": (set_value(("nodes", 0, "children"), 3), r"\$\.nodes\[0\]\.children: Expected array, got int"),
    "joints a number": (set_value(("skins", 0, "joints"), 3), r"\$\.skins\[0\]\.joints: Expected array"),
    "byteStride a string": (set_value(("bufferViews", 0, "byteStride"), "4"), r"byteStride: Expected int, got str"),
    "byteStride negative": (set_value(("bufferViews", 0, "byteStride"), -4), r"byteStride: Expected int >= 4"),
    "translation of 2": (set_value(("nodes", 0, "translation"), [0, 1]), r"translation: Expected array of length >= 3"),
    "rotation of 5": (set_value(("nodes", 0, "rotation"), [0, 0, 0, 1, 0]), r"rotation: Expected array of length <= 4"),
    "animation name a list": (set_value(("animations", 0, "name"), ["a"]), r"animations\[0\]\.name: Expected str"),
    "NaN translation": (set_value(("nodes", 0, "translation"), [0, math.nan, 0]), r"NaN is not JSON"),
    "inf translation": (set_value(("nodes", 0, "translation"), [0, math.inf, 0]), r"Infinity is not JSON"),
    "1e400 translation": (
        set_value(("nodes", 0, "translation"), [0, MARK, 0]),
        r"translation\[1\]: Expected a finite number",
        "1e400",
    ),
    "zero quaternion": (
        set_value(("nodes", 0, "rotation"), [0, 0, 0, 0]),
        r"rotation of length 0, not a unit quaternion",
    ),
    "skin joint missing": (
        set_value(("skins", 0, "joints"), [0, 99]),
        r"joints\[1\]: names node 99, which does not exist",
    ),
    "nested 500": (set_value(("asset", "extras"), MARK), r"nested 502 levels deep", "[" * 500 + "]" * 500),
    "nested 200000": (set_value(("asset", "extras"), MARK), r"nested 200002 levels deep", "[" * 200000 + "]" * 200000),
    "5000-digit count": (set_value(("accessors", 0, "count"), MARK), r"does not parse", "9" * 5000),
    "uri with NUL": (set_value(("buffers", 0, "uri"), "a\0.bin"), r"NUL byte"),
    "uri of 300": (set_value(("buffers", 0, "uri"), "a" * 300 + ".bin"), r"over 255 bytes"),
}


def _corpus_glb(source, case) -> bytes:
    folder, document, blob, _ = source
    change, _, *literal = EXPORT_CASES[case]
    document = json.loads(json.dumps(document))
    change(document)
    text = json.dumps(document)
    if literal:
        text = text.replace(repr(MARK), literal[0])
    return glb.join(text.encode(), blob)


def _export(folder: Path, rig: Path, capsys) -> tuple[int, str]:
    code = main(["export", str(write_track_csv(folder)), "--rig", str(rig), "-o", str(folder / "out.glb")])
    captured = capsys.readouterr()
    assert "Traceback" not in captured.out + captured.err
    return code, captured.err


@pytest.mark.parametrize("case", EXPORT_CASES)
def test_corpus_export_refuses_in_one_line(case, source, tmp_path, capsys):
    (tmp_path / "bad.glb").write_bytes(_corpus_glb(source, case))
    code, err = _export(tmp_path, tmp_path / "bad.glb", capsys)
    assert code == 2 and err.count("\n") == 1 and err.startswith("gazeexport: error:"), err
    assert __import__("re").search(EXPORT_CASES[case][1], err), err
    assert not (tmp_path / "out.glb").exists()


def test_corpus_json_chunk_not_a_multiple_of_4(source, tmp_path, capsys):
    _, document, blob, _ = source
    text = json.dumps(document).encode() + b" " * 3
    text = text[: len(text) - len(text) % 4 + 1]  # one byte past a multiple of 4, then padding after the chunk
    body = struct.pack("<II", len(text), glb.JSON_CHUNK) + text + b" " * (-len(text) % 4)
    body += struct.pack("<II", len(blob), glb.BIN_CHUNK) + blob
    (tmp_path / "bad.glb").write_bytes(glb.MAGIC + struct.pack("<II", 2, 12 + len(body)) + body)
    code, err = _export(tmp_path, tmp_path / "bad.glb", capsys)
    assert code == 2 and err.count("\n") == 1 and "not a multiple of 4" in err, err


def test_corpus_bin_file_that_is_a_fifo(tmp_path, capsys):
    write_synthetic(tmp_path, "ref", formats=("gltf",))
    (tmp_path / "ref.bin").unlink()
    os.mkfifo(tmp_path / "ref.bin")
    code, err = _export(tmp_path, tmp_path / "ref.gltf", capsys)
    assert code == 2 and err.count("\n") == 1 and "not a regular file" in err, err


def test_corpus_glb_declaring_less_than_its_bin_chunk_is_accepted(source, tmp_path, capsys):
    """Blender's VRM exporter writes buffers[0].byteLength below the BIN chunk's size, with views past it."""
    _, document, blob, _ = source
    document = json.loads(json.dumps(document))
    last = max(document["bufferViews"], key=lambda view: view["byteOffset"] + view["byteLength"])
    document["buffers"][0]["byteLength"] = last["byteOffset"]  # the last view lies past the declared length
    (tmp_path / "short.glb").write_bytes(glb_of(document, blob))
    code = main(
        [
            "export",
            str(write_track_csv(tmp_path)),
            "--rig",
            str(tmp_path / "short.glb"),
            "-o",
            str(tmp_path / "out.glb"),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    warnings = [line for line in out.splitlines() if line.startswith("warning: buffer 0 declares")]
    assert len(warnings) == 1 and f"BIN chunk holds {len(blob)}" in warnings[0]  # one line says what was accepted
    written = gltf_asset.read_asset(tmp_path / "out.glb")
    assert written.bin_chunk[: len(blob)] == blob
    assert written.document["buffers"][0]["byteLength"] == len(written.bin_chunk)


@pytest.mark.parametrize("count", [MAX_GLTF_NODES + 1, 10**6])
@pytest.mark.parametrize("container", [".glb", ".vrm", ".gltf"])
def test_a_character_of_more_nodes_than_the_limit_is_refused_in_one_line(source, tmp_path, capsys, container, count):
    _, document, blob, _ = source
    document = json.loads(json.dumps(document))
    document["nodes"].extend({} for _ in range(count - len(document["nodes"])))
    rig = tmp_path / f"many{container}"
    if container == ".gltf":
        (tmp_path / "many.bin").write_bytes(blob)
        document["buffers"][0]["uri"] = "many.bin"
        rig.write_text(json.dumps(document))
    else:
        rig.write_bytes(glb_of(document, blob))
    code, err = _export(tmp_path, rig, capsys)
    assert code == 2 and err.count("\n") == 1, err
    assert f"many{container}: {count} nodes; at most {MAX_GLTF_NODES} are read" in err
    assert not (tmp_path / "out.glb").exists()


def test_a_character_of_as_many_nodes_as_the_limit_is_read(source, tmp_path):
    _, document, blob, _ = source
    document = json.loads(json.dumps(document))
    document["nodes"].extend({} for _ in range(MAX_GLTF_NODES - len(document["nodes"])))
    asset = gltf_asset.read_asset_bytes(tmp_path / "many.glb", glb_of(document, blob))
    assert len(asset.document["nodes"]) == MAX_GLTF_NODES


def _binary(change):
    """A GLB of the reference head with ``change(document, blob: bytearray)`` applied."""

    def make(source) -> bytes:
        _, document, blob, _ = source
        document, blob = json.loads(json.dumps(document)), bytearray(blob)
        result = change(document, blob)
        return result if isinstance(result, bytes) else glb_of(document, bytes(blob))

    return make


def _sampler_view(document, which: str) -> dict:
    return document["bufferViews"][document["accessors"][document["animations"][0]["samplers"][0][which]]["bufferView"]]


def _poke(which: str, value: float):
    def change(document, blob):
        start = _sampler_view(document, which)["byteOffset"]
        blob[start : start + 4] = np.float32(value).tobytes()

    return change


def _json_literal(document, blob):
    text = json.dumps(document).replace(json.dumps(document["nodes"][0]["name"]), '"x", "extras": NaN', 1)
    return glb.join(text.encode(), bytes(blob))


def _chunks(*chunks: tuple[int, bytes]) -> bytes:
    body = b"".join(struct.pack("<II", len(data), kind) + data for kind, data in chunks)
    return glb.MAGIC + struct.pack("<II", 2, 12 + len(body)) + body


def _json_of(document) -> bytes:
    text = json.dumps(document).encode()
    return text + b" " * (-len(text) % 4)


VALIDATE_CASES = {
    "truncated GLB": (lambda source: source[3][: len(source[3]) // 2], "truncated"),
    "zero-length BIN chunk": (
        _binary(lambda d, b: _chunks((glb.JSON_CHUNK, _json_of(d)), (glb.BIN_CHUNK, b""))),
        "declares|past its",
    ),
    "second BIN chunk": (
        _binary(lambda d, b: _chunks((glb.JSON_CHUNK, _json_of(d)), (glb.BIN_CHUNK, bytes(b)), (glb.BIN_CHUNK, b""))),
        "more than one JSON or BIN chunk",
    ),
    "no buffers": (_binary(lambda d, b: d.update(buffers=[])), "names buffer 0, which does not exist"),
    "mesh index out of range": (_binary(lambda d, b: d["nodes"][0].update(mesh=99)), "names mesh 99"),
    "accessor a number": (_binary(lambda d, b: d["accessors"].__setitem__(0, 5)), "Expected object, got int"),
    "channel node out of range": (
        _binary(lambda d, b: d["animations"][0]["channels"][0]["target"].update(node=999)),
        "names node 999",
    ),
    "sampler accessor out of range": (
        _binary(lambda d, b: d["animations"][0]["samplers"][0].update(output=999)),
        "names accessor 999",
    ),
    "view past its buffer": (_binary(lambda d, b: d["bufferViews"][-1].update(byteLength=10**9)), "past its"),
    "NaN keyframe value": (_binary(_poke("output", math.nan)), "keyframe values not finite"),
    "inf key time": (_binary(_poke("input", math.inf)), "key times not finite"),
    "NaN literal in the JSON": (_binary(_json_literal), "NaN is not JSON"),
    "buffer on the network": (_binary(lambda d, b: d["buffers"][0].update(uri="https://x.org/a.bin")), "only files"),
    "buffer outside the folder": (_binary(lambda d, b: d["buffers"][0].update(uri="../../etc/passwd")), "outside"),
    "image by absolute path": (_binary(lambda d, b: d.update(images=[{"uri": "/etc/passwd"}])), "only files"),
    "a million nodes": (
        _binary(lambda d, b: d["nodes"].extend({} for _ in range(10**6))),
        r"Validator\] not run: .*1000006 nodes(.|\n)*cannot read the file as glTF: .*1000006 nodes; at most 20000",
    ),
}


@pytest.mark.parametrize("case", VALIDATE_CASES)
def test_corpus_validate_reports_without_crashing(case, source, tmp_path, capsys):
    make, message = VALIDATE_CASES[case]
    (tmp_path / "bad.glb").write_bytes(make(source))
    assert main(["validate", str(tmp_path / "bad.glb")]) == 1
    captured = capsys.readouterr()
    assert "Traceback" not in captured.out + captured.err and captured.err == ""
    assert "FAILED" in captured.out and __import__("re").search(message, captured.out), captured.out
