"""gazeexport/formats/meshopt.py against meshoptimizer's own encoder (npm ``meshoptimizer``).

Known arrays (positions with stride 12 and 16, morph deltas, uint16 / uint32 triangle and index
lists, each filter) are encoded by the JS encoder in node; our decoder must give the originals
back byte for byte (the codecs are lossless), and for the filters the reference decoder's output
within the one unit the specification allows (and the originals within the filter's precision).
Hostile bytes (random, truncated, altered streams) give a ValueError or a correctly sized
result, never another exception or a hang.
"""

from __future__ import annotations

import base64
import json
import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gazeexport.formats.meshopt import decode_view
from helpers.tools import REPO, require

MESHOPT = REPO / "node_modules" / "meshoptimizer" / "index.js"
ENCODE = """
const { pathToFileURL } = await import("node:url");
const { MeshoptEncoder, MeshoptDecoder } = await import(pathToFileURL(process.argv.at(-1)).href);
await MeshoptEncoder.ready; await MeshoptDecoder.ready;
const jobs = JSON.parse(require("node:fs").readFileSync(0, "utf8"));
const bytes = (b64) => new Uint8Array(Buffer.from(b64, "base64"));
const out = [];
for (const job of jobs) {
  let raw = bytes(job.data);
  const floats = new Float32Array(raw.buffer), [n, stride, bits] = [job.count, job.stride, job.bits];
  if (job.filter === "OCTAHEDRAL") raw = MeshoptEncoder.encodeFilterOct(floats, n, stride, bits);
  if (job.filter === "QUATERNION") raw = MeshoptEncoder.encodeFilterQuat(floats, n, stride, bits);
  if (job.filter === "EXPONENTIAL") raw = MeshoptEncoder.encodeFilterExp(floats, n, stride, bits, job.expMode);
  const encoded = job.version === undefined
    ? MeshoptEncoder.encodeGltfBuffer(raw, job.count, job.stride, job.mode)
    : MeshoptEncoder.encodeVertexBufferLevel(raw, job.count, job.stride, 2, job.version);
  const reference = new Uint8Array(job.count * job.stride);
  MeshoptDecoder.decodeGltfBuffer(reference, job.count, job.stride, encoded, job.mode, job.filter);
  out.push({ encoded: Buffer.from(encoded).toString("base64"), reference: Buffer.from(reference).toString("base64") });
}
process.stdout.write(JSON.stringify(out));
"""


def encoded(jobs: list[dict]) -> list[tuple[bytes, bytes]]:
    """(compressed bytes, the reference decoder's output) of each job, by meshoptimizer in node."""
    require(bool(shutil.which("node")) and MESHOPT.exists(), "node and the npm package meshoptimizer (npm ci)")
    payload = [{**job, "data": base64.b64encode(job["data"]).decode()} for job in jobs]
    run = subprocess.run(
        ["node", "--input-type=commonjs", "-e", f"(async () => {{ {ENCODE} }})()", str(MESHOPT)],
        input=json.dumps(payload),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    return [(base64.b64decode(r["encoded"]), base64.b64decode(r["reference"])) for r in json.loads(run.stdout)]


def extension(job: dict, data: bytes) -> dict:
    return {
        "buffer": 0,
        "byteOffset": 8,
        "byteLength": len(data),
        "byteStride": job["stride"],
        "count": job["count"],
        "mode": job["mode"],
        "filter": job.get("filter", "NONE"),
    }


def decoded(job: dict, data: bytes) -> bytes:
    return decode_view(extension(job, data), b"\xee" * 8 + data + b"\xee" * 5)  # the view inside a larger buffer


RNG = np.random.default_rng(13)


def grid_triangles(side: int, base: int) -> np.ndarray:
    """A side x side quad grid's triangles, vertex indices from ``base``."""
    rows = np.arange(side - 1)[:, None] * side + np.arange(side - 1)[None, :]
    quads = rows.ravel() + base
    first = np.stack([quads, quads + side, quads + 1], axis=1)
    second = np.stack([quads + 1, quads + side, quads + side + 1], axis=1)
    return np.concatenate([first, second], axis=1).reshape(-1)


def positions(count: int, width: int) -> np.ndarray:
    walk = np.cumsum(RNG.normal(0, 0.01, (count, 3)), axis=0).astype(np.float32)
    if width == 4:
        walk = np.concatenate([walk, np.ones((count, 1), np.float32)], axis=1)
    return walk


def morph_deltas(count: int) -> np.ndarray:
    deltas = np.zeros((count, 3), np.float32)
    moved = RNG.choice(count, count // 10, replace=False)
    deltas[moved] = RNG.normal(0, 0.002, (len(moved), 3))
    return deltas


LOSSLESS = {
    "positions, stride 12": (positions(1000, 3), 12, "ATTRIBUTES"),
    "positions, stride 16 (several blocks)": (positions(777, 4), 16, "ATTRIBUTES"),
    "morph deltas": (morph_deltas(3001), 12, "ATTRIBUTES"),
    "stride 256, random bytes": (RNG.integers(0, 256, (45, 256), dtype=np.uint8), 256, "ATTRIBUTES"),
    "one element": (np.array([[1.5, -2.0, 3.25]], np.float32), 12, "ATTRIBUTES"),
    "no elements": (np.zeros((0, 3), np.float32), 12, "ATTRIBUTES"),
    "uint16 triangles": (grid_triangles(40, 0).astype(np.uint16), 2, "TRIANGLES"),
    "uint32 triangles": (grid_triangles(30, 70_000).astype(np.uint32), 4, "TRIANGLES"),
    "shuffled triangles": (
        RNG.permutation(grid_triangles(20, 5).reshape(-1, 3)).reshape(-1).astype(np.uint32),
        4,
        "TRIANGLES",
    ),
    "uint16 index list": (np.repeat(np.arange(0, 4000, 7), 2)[1:-1].astype(np.uint16), 2, "INDICES"),
    "uint32 index list (deltas under 2^30)": (RNG.integers(0, 2**30, 500).astype(np.uint32), 4, "INDICES"),
}


@pytest.fixture(scope="module")
def lossless():
    jobs = [
        {"data": array.tobytes(), "count": len(array) if stride > 4 else array.size, "stride": stride, "mode": mode}
        for array, stride, mode in LOSSLESS.values()
    ]
    return dict(zip(LOSSLESS, zip(jobs, encoded(jobs))))


@pytest.mark.parametrize("case", list(LOSSLESS))
def test_codecs_give_the_encoded_bytes_back(case, lossless):
    job, (data, reference) = lossless[case]
    ours = decoded(job, data)
    assert ours == reference
    if job["mode"] == "TRIANGLES":  # the encoder may rotate a triangle's corners (its winding kept)
        kind = "<u2" if job["stride"] == 2 else "<u4"
        assert np.array_equal(rotated(np.frombuffer(ours, kind)), rotated(np.frombuffer(job["data"], kind)))
    else:
        assert ours == job["data"]


def rotated(indices: np.ndarray) -> np.ndarray:
    """Each triangle's corners rotated to start at its smallest index."""
    triangles = indices.reshape(-1, 3)
    first = np.argmin(triangles, axis=1)[:, None]
    return np.take_along_axis(triangles, (first + np.arange(3)) % 3, axis=1)


def unit_vectors(count: int) -> np.ndarray:
    v = RNG.normal(size=(count, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return np.concatenate([v, RNG.choice([-1.0, 1.0], (count, 1))], axis=1).astype(np.float32)


def quaternions(count: int) -> np.ndarray:
    q = RNG.normal(size=(count, 4))
    return (q / np.linalg.norm(q, axis=1, keepdims=True)).astype(np.float32)


FILTERED = {  # (floats, stride, filter, bits, exp mode, largest error against the originals)
    "octahedral, 8-bit": (unit_vectors(300), 4, "OCTAHEDRAL", 8, None, 0.03),
    "octahedral, 12 bits in 16": (unit_vectors(300), 8, "OCTAHEDRAL", 12, None, 2e-3),
    "octahedral, 16-bit": (unit_vectors(300), 8, "OCTAHEDRAL", 16, None, 2e-4),
    "quaternion, 12-bit": (quaternions(300), 8, "QUATERNION", 12, None, 2e-3),
    "quaternion, 16-bit": (quaternions(300), 8, "QUATERNION", 16, None, 2e-4),
    "exponential, separate": (
        RNG.normal(0, 50, (300, 3)).astype(np.float32),
        12,
        "EXPONENTIAL",
        15,
        "Separate",
        2**-14,
    ),
    "exponential, shared vector": (morph_deltas(300), 12, "EXPONENTIAL", 20, "SharedVector", 2**-19),
}


@pytest.fixture(scope="module")
def filtered():
    jobs = [
        {"data": floats.tobytes(), "count": len(floats), "stride": stride, "mode": "ATTRIBUTES", "filter": kind}
        | {"bits": bits, "expMode": mode}
        for floats, stride, kind, bits, mode, _ in FILTERED.values()
    ]
    return dict(zip(FILTERED, zip(jobs, encoded(jobs))))


@pytest.mark.parametrize("case", list(FILTERED))
def test_filters_match_the_reference_decoder_within_one_unit(case, filtered):
    floats, stride, kind, _, _, precision = FILTERED[case]
    job, (data, reference) = filtered[case]
    ours = decoded(job, data)
    assert len(ours) == len(reference) == len(floats) * stride
    if kind == "EXPONENTIAL":
        ours, theirs = np.frombuffer(ours, "<f4"), np.frombuffer(reference, "<f4")
        assert np.array_equal(ours, theirs)  # 2^e * m is exact in float32
        scale = np.maximum(np.abs(floats), np.abs(floats).max(axis=1 if "shared" in case else None, keepdims=True))
        assert np.all(np.abs(ours.reshape(floats.shape) - floats) <= precision * scale.reshape(floats.shape) + 1e-30)
        return
    kind_of, top = ("<i1", 127) if stride == 4 else ("<i2", 32767)
    ours, theirs = np.frombuffer(ours, kind_of).reshape(-1, 4), np.frombuffer(reference, kind_of).reshape(-1, 4)
    assert np.abs(ours.astype(int) - theirs).max() <= 1
    if kind == "OCTAHEDRAL":
        assert np.array_equal(ours[:, 3], theirs[:, 3])  # the fourth component passes through
        assert np.abs(ours[:, :3] / top - floats[:, :3]).max() < precision
    else:  # a quaternion and its negation are one rotation
        error = np.minimum(np.abs(ours / top - floats).max(axis=1), np.abs(ours / top + floats).max(axis=1))
        assert error.max() < precision


def test_a_version_1_attribute_stream_is_refused_by_name():
    array = positions(100, 3)
    job = {"data": array.tobytes(), "count": 100, "stride": 12, "mode": "ATTRIBUTES", "version": 1}
    data, _ = encoded([job])[0]
    assert data[0] == 0xA1
    with pytest.raises(ValueError, match="version 1; EXT_meshopt_compression uses version 0"):
        decoded(job, data)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"mode": "POINTS"}, "mode 'POINTS' is not one of"),
        ({"filter": "COLOR"}, "filter 'COLOR' is not one of"),
        ({"byteStride": 6}, "ATTRIBUTES needs a multiple of 4"),
        ({"byteStride": 260}, "ATTRIBUTES needs a multiple of 4"),
        ({"mode": "TRIANGLES", "byteStride": 8}, "TRIANGLES needs 2 or 4"),
        ({"mode": "INDICES", "byteStride": 2, "filter": "OCTAHEDRAL"}, "INDICES takes no filter"),
        ({"filter": "QUATERNION"}, "QUATERNION needs 8"),
        ({"count": -1}, "count -1 is not a whole number"),
        ({"count": True}, "count True is not a whole number"),
        ({"byteLength": 10_000}, "past the end of the buffer"),
        ({"count": 10**12}, "cannot hold"),
    ],
)
def test_malformed_extension_objects_are_value_errors(change, message):
    view = {"buffer": 0, "byteLength": 40, "byteStride": 12, "count": 0, "mode": "ATTRIBUTES"} | change
    with pytest.raises(ValueError, match=message):
        decode_view(view, bytes([0xA0]) + bytes(39))


MODES = st.sampled_from([("ATTRIBUTES", 4), ("ATTRIBUTES", 12), ("ATTRIBUTES", 16), ("TRIANGLES", 2)])
MODES |= st.sampled_from([("TRIANGLES", 4), ("INDICES", 2), ("INDICES", 4)])
HEADERS = {"ATTRIBUTES": 0xA0, "TRIANGLES": 0xE1, "INDICES": 0xD1}


@given(
    mode=MODES,
    kind=st.sampled_from(["NONE", "OCTAHEDRAL", "QUATERNION", "EXPONENTIAL"]),
    count=st.integers(0, 600),
    body=st.binary(max_size=400),
    keep_header=st.booleans(),
)
def test_hostile_bytes_are_value_errors_or_sized_results(mode, kind, count, body, keep_header):
    (name, stride) = mode
    data = (bytes([HEADERS[name]]) if keep_header else b"") + body
    view = {"buffer": 0, "byteLength": len(data), "byteStride": stride, "count": count, "mode": name, "filter": kind}
    try:
        out = decode_view(view, data)
    except ValueError:
        return
    assert len(out) == count * stride


def valid_streams() -> list[tuple[dict, bytes]]:
    """A few real streams (built by node once) for the altered-bytes property."""
    picks = [
        "positions, stride 12",
        "morph deltas",
        "uint16 triangles",
        "uint32 index list (deltas under 2^30)",
    ]
    jobs = []
    for name in picks:
        array, stride, mode = LOSSLESS[name]
        jobs.append({"data": array.tobytes(), "count": len(array) if stride > 4 else array.size, "stride": stride})
        jobs[-1]["mode"] = mode
    return [(extension(job, data), data) for job, (data, _) in zip(jobs, encoded(jobs))]


@pytest.fixture(scope="module")
def streams():
    return valid_streams()


@given(data=st.data())
def test_truncated_or_altered_streams_are_value_errors_or_sized_results(streams, data):
    view, stream = data.draw(st.sampled_from(streams))
    stream = bytearray(stream)
    cut = data.draw(st.integers(0, len(stream)))
    for _ in range(data.draw(st.integers(0, 4))):
        at = data.draw(st.integers(0, max(len(stream) - 1, 0)))
        if stream:
            stream[at] = data.draw(st.integers(0, 255))
    stream = bytes(stream[:cut] if data.draw(st.booleans()) else stream)
    view = view | {"byteOffset": 0, "byteLength": len(stream)}
    try:
        out = decode_view(view, stream)
    except ValueError:
        return
    assert len(out) == view["count"] * view["byteStride"]
