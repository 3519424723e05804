"""Hostile checkpoints: the shipped joint event model's metadata, mutated, either loads and samples a
finite track or is refused with one line (InputError); and the fuzz campaign's cases, one by one,
end as one line on stderr and exit status 2 from ``gazeexport sample``.

The property runs the conftest budget (``FUZZ_EXAMPLES``); with ``-s`` the module prints its tally.
"""

from __future__ import annotations

import copy
import json
import os
import re
import shutil
from collections import Counter

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gan.sampling import SHIPPED, load_model, sample
from gazeexport.cli import main
from helpers.fuzz import outcome

SOURCE = SHIPPED / "joint"
META = json.loads((SHIPPED / "joint.json").read_text())
DELETE = object()
TALLY: Counter = Counter()


def _paths(value, prefix=()):
    """Every key and index path of the document; of a list only the first, second and last item."""
    if prefix:
        yield prefix
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _paths(item, (*prefix, key))
    elif isinstance(value, list):
        for index in sorted({0, 1, len(value) - 1} & set(range(len(value)))):
            yield from _paths(value[index], (*prefix, index))


PATHS = list(_paths(META))
VALUES = st.one_of(
    st.integers(-3, 3),
    st.sampled_from([-1, 0, 10**30, -(10**30), 2**63]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e-300, 1e300, -0.0]),
    st.text(max_size=4),
    st.lists(st.integers(-2, 2), max_size=3),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
    st.none(),
    st.booleans(),
    st.just(DELETE),
)


def _mutated(path: tuple, value) -> dict:
    meta = copy.deepcopy(META)
    *head, last = path
    holder = meta
    for key in head:
        holder = holder[key]
    if value is DELETE:
        del holder[last]
    else:
        holder[last] = value
    return meta


@pytest.fixture(scope="module", autouse=True)
def _report_tally():
    yield
    if TALLY:
        print(f"\ncheckpoint fuzz: {dict(TALLY)}")


@given(path=st.sampled_from(PATHS), value=VALUES)
def test_mutated_checkpoint_loads_and_samples_or_is_refused_in_one_line(tmp_path, path, value):
    if not (tmp_path / "joint.safetensors").exists():
        shutil.copy(SHIPPED / "joint.safetensors", tmp_path / "joint.safetensors")
    (tmp_path / "joint.json").write_text(json.dumps(_mutated(path, value)))  # NaN and inf as JSON's non-literals
    track = outcome(TALLY, lambda: sample(load_model(tmp_path / "joint"), 0, 2.0, seed=0))
    if track is None:
        return
    assert len(track) == 121
    for column in (track.x, track.y, track.pupil_mm, track.blink):
        assert np.isfinite(column).all()


def _set(path: str, value):
    return lambda meta: _apply(meta, path.split("."), value)


def _apply(meta: dict, keys: list[str], value) -> None:
    for key in keys[:-1]:
        meta = meta[key]
    if value is DELETE:
        del meta[keys[-1]]
    else:
        meta[keys[-1]] = value


BASE = (SHIPPED / "joint.json").read_text()
EDITS = {
    "blink shape 0": _set("blinks.interval_shape", 0),
    "negative blink shape": _set("blinks.interval_shape", -2.5),
    "huge blink rate": _set("blinks.log_rate", [12.0] + [0.0] * 15),
    "huge blink rate literal": _set("blinks.log_rate", [1e300] + [0.0] * 15),
    "zero durations": _set("blinks.durations_frames", [0, 0, 0]),
    "empty durations": _set("blinks.durations_frames", []),
    "no data summary": _set("data", DELETE),
    "no class windows": _set("data.class_windows", DELETE),
    "class window key": _set("data.class_windows", {"999": 3}),
    "order as text": _set("architecture.order", "4"),
    "classes wrong": _set("architecture.classes", 3),
    "unknown model": _set("architecture.model", "transformer"),
    "tensors of the wrong shape": _set("architecture.order", 3),
    "scale divides by zero": _set("scale.log_duration_std", 0.0),
    "pupil range reversed": _set("pupil.range_mm", [6.0, 2.0]),
    "pupil offsets short": _set("pupil.offset_mm", [0.0] * 4),
    "tensor list a list": _set("tensors", [1, 2]),
    "metadata an array": lambda meta: meta.clear(),
}
TEXTS = {
    "deep JSON": BASE.rstrip()[:-1] + ', "x": ' + "[" * 200 + "]" * 200 + "}",
    "5000-digit number": BASE.replace('"order": 4', '"order": ' + "7" * 5000),
    "NaN literal": re.sub(r'"interval_shape": [0-9.]+', '"interval_shape": NaN', BASE),
    "1e400 (infinity)": re.sub(r'"interval_shape": [0-9.]+', '"interval_shape": 1e400', BASE),
    "not UTF-8": BASE.encode().replace(b'"condition": "joint"', b'"condition": "\xff"'),
    "truncated": BASE[: len(BASE) // 2],
}


def _checkpoint(folder, text: str | bytes):
    folder.mkdir()
    shutil.copy(SHIPPED / "joint.safetensors", folder / "joint.safetensors")
    (folder / "joint.json").write_bytes(text if isinstance(text, bytes) else text.encode())
    return folder / "joint"


def _refused(capsys, stem, tmp_path) -> str:
    status = main(["sample", "--ocean", "HMLHL", "--model", str(stem), "-o", str(tmp_path / "x.glb")])
    err = capsys.readouterr().err
    assert status == 2 and len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err and not (tmp_path / "x.glb").exists()
    return err


@pytest.mark.parametrize("case", sorted(EDITS))
def test_campaign_metadata_case_is_one_line(tmp_path, capsys, case):
    meta = copy.deepcopy(META)
    EDITS[case](meta)
    _refused(capsys, _checkpoint(tmp_path / "m", json.dumps(meta if meta else [])), tmp_path)


@pytest.mark.parametrize("case", sorted(TEXTS))
def test_campaign_text_case_is_one_line(tmp_path, capsys, case):
    _refused(capsys, _checkpoint(tmp_path / "m", TEXTS[case]), tmp_path)


def test_campaign_messages_name_the_value(tmp_path, capsys):
    meta = copy.deepcopy(META)
    meta["blinks"]["interval_shape"] = "wide"
    err = _refused(capsys, _checkpoint(tmp_path / "m", json.dumps(meta)), tmp_path)
    assert "Expected `float`, got `str` - at `$.blinks.interval_shape`" in err
    err = _refused(capsys, _checkpoint(tmp_path / "n", TEXTS["deep JSON"]), tmp_path)
    assert "nested 201 levels deep" in err


def test_campaign_weights_of_the_wrong_shape(tmp_path, capsys):
    from safetensors.numpy import load_file, save_file

    stem = _checkpoint(tmp_path / "m", BASE)
    tensors = load_file(str(SOURCE) + ".safetensors")
    tensors["hidden1.weight"] = tensors["hidden1.weight"][:, :-3].copy()
    save_file(tensors, str(stem) + ".safetensors")
    meta = copy.deepcopy(META)
    meta["tensors"]["hidden1.weight"] = list(tensors["hidden1.weight"].shape)
    (tmp_path / "m" / "joint.json").write_text(json.dumps(meta))
    assert "its tensors do not fit its architecture" in _refused(capsys, stem, tmp_path)
    tensors["hidden1.weight"][0, 0] = np.nan
    meta["tensors"]["hidden1.weight"] = list(tensors["hidden1.weight"].shape)
    save_file(tensors, str(stem) + ".safetensors")
    assert "is not all finite numbers" in _refused(capsys, stem, tmp_path)


@pytest.mark.parametrize("part", ["joint.json", "joint.safetensors"])
@pytest.mark.parametrize("kind", ["fifo", "/dev/zero"])
def test_campaign_checkpoint_part_that_is_no_file(tmp_path, capsys, part, kind):
    folder = tmp_path / "m"
    folder.mkdir()
    for name in ("joint.json", "joint.safetensors"):
        if name != part:
            shutil.copy(SHIPPED / name, folder / name)
    if kind == "fifo":
        os.mkfifo(folder / part)
    else:
        (folder / part).symlink_to("/dev/zero")
    assert "is not a regular file" in _refused(capsys, folder / "joint", tmp_path)


def test_campaign_checkpoint_path_is_a_device(tmp_path, capsys):
    _refused(capsys, "/dev/zero", tmp_path)
