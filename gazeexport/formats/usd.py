"""USD primitives: time samples written straight into a layer, usdz packaging, the files a stage
reads, and OpenUSD's errors as one line."""

from __future__ import annotations

import io
import struct
import zipfile
from pathlib import Path

import numpy as np
from pxr import Ar, Sdf, Tf, Usd

from gazeexport.core.errors import InputError


def set_time_samples(layer: Sdf.Layer, attributes, time_codes: np.ndarray) -> None:
    """Write (attribute, (N, ...) keys, Vt array type) triples as time samples at ``time_codes``,
    straight into the layer inside one change block (fast for hour-long clips)."""
    with Sdf.ChangeBlock():
        for attribute, keys, array in attributes:
            path = attribute.GetPath()
            for code, key in zip(time_codes, keys):
                layer.SetTimeSample(path, float(code), array.FromNumpy(key))


def usdz_bytes(layer_path: Path, name: str) -> bytes:
    """The bytes of a .usdz package (OpenUSD's UsdUtils: stored, 64-byte aligned) of the saved layer at
    ``layer_path``, its entries named as the layer and what it references are; InputError naming ``name``
    (the output's) when OpenUSD cannot package it. The package is made beside the layer under a short name
    (its own name is not in its bytes): OpenUSD writes through a temporary file whose longer name an output
    name near the 255-byte limit would overflow."""
    from pxr import UsdUtils  # 11 ms of import, for .usdz only

    package = Path(layer_path).with_name("package.usdz")
    if not UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(str(layer_path)), str(package)):
        raise InputError(f"OpenUSD could not package {name}")
    return _without_timestamps(package.read_bytes())


def _without_timestamps(data: bytes) -> bytes:
    """The zip with every entry's modification time set to 1980-01-01 00:00 (the zip epoch), in
    place, so the same content gives the same bytes; offsets and alignment are unchanged."""
    patched = bytearray(data)
    with zipfile.ZipFile(io.BytesIO(data)) as package:
        entries = package.infolist()
    central = struct.unpack_from("<I", data, len(data) - 22 + 16)[0]  # end record (no zip comment)
    for entry in entries:
        struct.pack_into("<HH", patched, entry.header_offset + 10, 0, 0x21)  # local header: time, date
    offset = central
    for _ in entries:
        struct.pack_into("<HH", patched, offset + 12, 0, 0x21)  # central directory: time, date
        name, extra, comment = struct.unpack_from("<HHH", data, offset + 28)
        offset += 46 + name + extra + comment
    return bytes(patched)


def stage_files(stage: Usd.Stage) -> tuple[Path, ...]:
    """Every file the composed ``stage`` reads or names: the layers it uses (root, sublayers,
    references, payloads) and the files their asset paths resolve to (textures and the like); a
    layer or asset inside a .usdz as the package file. Asset paths that resolve to nothing are
    left out. InputError when OpenUSD cannot read a layer again."""
    from pxr import UsdUtils

    resolver, files = Ar.GetResolver(), []
    for layer in stage.GetUsedLayers():
        if layer.anonymous:
            continue
        files.append(_outer(layer.realPath))
        if Ar.IsPackageRelativePath(layer.realPath):
            continue  # what it names lies in the same package
        try:
            for group in UsdUtils.ExtractExternalReferences(layer.realPath):
                resolved = [str(resolver.Resolve(layer.ComputeAbsolutePath(asset))) for asset in group]
                files += [_outer(path) for path in resolved if path]
        except Tf.ErrorException as error:
            raise InputError(f"{layer.realPath}: OpenUSD cannot read it ({tf_reason(error)})") from None
    return tuple(dict.fromkeys(files))


def _outer(path: str) -> Path:
    """The file on disk of a path that may point inside a package (``a.usdz[b.usdc]``)."""
    return Path(Ar.SplitPackageRelativePathOuter(path)[0] if Ar.IsPackageRelativePath(path) else path)


def tf_reason(error: Tf.ErrorException) -> str:
    """What an OpenUSD error says, as one line: its first error's reason, without where in OpenUSD it arose."""
    lines = [line.strip() for line in str(error).strip().splitlines() if line.strip()] or ["unknown error"]
    return " ".join(lines[0].split(" : ", 1)[-1].strip("'").split())[:500]
