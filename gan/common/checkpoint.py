"""Checkpoints: weights in safetensors, metadata in JSON beside them (NAME.safetensors + NAME.json).

Loading reads both as a user's files (regular files within the size limits, gazeexport.core.files),
the metadata as strict JSON, the tensors with ``safetensors.numpy`` (never pickle, no torch needed),
and checks that the metadata's tensor list (names and shapes) matches the weights file and that
every weight is a finite number. What a generator's metadata must hold is gan.checkpoint_schema's
(built from gan.common.schema's parts). ``git_revision`` is the provenance training writes into the metadata.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import msgspec
import numpy as np
from safetensors import SafetensorError
from safetensors.numpy import load, save

from gazeexport.core.atomic import write_files
from gazeexport.core.errors import InputError
from gazeexport.core.files import read_regular, shown
from gazeexport.core.json_text import parse_json
from gazeexport.core.limits import MAX_ASSET_FILE_BYTES, MAX_JSON_BYTES

from .schema import Count

FORMAT = "gazeexport-gan/1"
TensorShapes = dict[str, list[Count]]
"""The metadata's list of tensors: name -> shape."""


def _part(stem: Path, suffix: str) -> Path:
    return stem.parent / f"{stem.name}{suffix}"


def tensor_shapes(listed, what: str) -> TensorShapes:
    """The metadata's tensor list (name -> shape); InputError naming ``what`` when it is not one."""
    try:
        return msgspec.convert(listed, TensorShapes)
    except msgspec.ValidationError as error:
        raise InputError(f"{what}: tensors: {str(error).splitlines()[0]}") from None


def save_checkpoint(stem: Path, tensors: dict[str, np.ndarray], meta: dict) -> None:
    """Write stem.safetensors and stem.json together (all or nothing, replacing old ones)."""
    meta = {**meta, "format": FORMAT, "tensors": {k: list(v.shape) for k, v in sorted(tensors.items())}}
    contents = {
        _part(stem, ".safetensors"): save({k: np.require(v, requirements="C") for k, v in tensors.items()}),
        _part(stem, ".json"): (json.dumps(meta, indent=1, sort_keys=True) + "\n").encode(),
    }
    write_files(contents, force=True)


def load_checkpoint(path: Path) -> tuple[dict[str, np.ndarray], dict]:
    """(tensors, metadata) of a checkpoint given as NAME, NAME.json or NAME.safetensors."""
    stem = Path(path)
    if stem.suffix in (".json", ".safetensors"):
        stem = stem.with_suffix("")
    weights, meta_path = _part(stem, ".safetensors"), _part(stem, ".json")
    for part in (weights, meta_path):
        if not part.exists():
            raise InputError(f"checkpoint {shown(stem)} is incomplete: {shown(part)} is missing")
    what = f"checkpoint metadata {shown(meta_path)}"
    meta = parse_json(read_regular(meta_path, "checkpoint metadata", MAX_JSON_BYTES), f"{what} is not valid JSON")
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise InputError(f"{shown(meta_path)} is not a gazeexport GAN checkpoint (format {FORMAT} expected)")
    expected = tensor_shapes(meta.get("tensors", {}), what)
    data = read_regular(weights, "checkpoint weights", MAX_ASSET_FILE_BYTES)
    try:
        tensors = load(data)
    except (SafetensorError, ValueError, TypeError) as error:
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise InputError(f"checkpoint weights {shown(weights)} are unreadable: {reason}") from None
    actual = {k: list(v.shape) for k, v in tensors.items()}
    if expected != actual:
        differing = sorted(set(expected) ^ set(actual)) or sorted(k for k in expected if expected[k] != actual[k])
        names = ", ".join(shown(name) for name in differing[:3])
        raise InputError(f"checkpoint {shown(stem)}: metadata does not match its weights ({names})")
    for name, value in tensors.items():
        if value.dtype.kind not in "biuf" or (value.dtype.kind == "f" and not np.isfinite(value).all()):
            raise InputError(f"checkpoint weights {shown(weights)}: tensor {shown(name)} is not all finite numbers")
    return tensors, meta


def git_revision() -> str:
    """The checkout's commit, as training records it in a checkpoint's metadata ("unknown" outside git)."""
    result = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=Path(__file__).parent)
    return result.stdout.strip() or "unknown"
