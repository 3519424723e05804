"""Which files a USD file reaches: checked before OpenUSD opens any of them, and again on what a
composed stage reaches before it is written out.

The rule, glTF's (uris.py) for USD: every asset path of every layer the file reaches — sublayers,
references, payloads, value clips, asset-valued attributes and metadata (textures, which .usdz
packaging copies) — is a relative path naming a file inside the top file's folder (anchored as
OpenUSD anchors it, then symbolic links resolved), or inside a .usdz package there; a file it names
that exists is a regular file (no pipe, device, socket or folder) within MAX_ASSET_FILE_BYTES. A layer
(a composition arc, or an asset path naming a .usd, .usda, .usdc or .usdz file) must exist and
is checked in turn, before Sdf opens it: a text layer is read by usda_scan (its nesting within
MAX_USD_NESTING, every ``@...@``); a crate layer must begin with ``PXR-USDC``, is opened by Sdf
alone (its reader builds paths without recursing) and its prims' nesting counted without recursion.
Each layer's asset paths are also what Sdf lists as its composition arcs and what
UsdUtils.ExtractExternalReferences lists (the list .usdz packaging works from: value-clip templates
and UDIM tiles expanded). A texture that does not exist is let through: nothing is read there. A
layer OpenUSD cannot parse reaches nothing (OpenUSD reports it when it opens the stage); a package
entry stored compressed neither (OpenUSD reads only stored entries).

Prims: the layers' composed prim count is bounded (usd_prim_bound) before the stage is composed, and the
composed stage is counted again (check_composed).

Limits: a crate's values (dictionaries in its metadata) are left to OpenUSD's reader, bounded by
the file size; the files are checked, then opened by path, so one swapped in between is not seen.
"""

from __future__ import annotations

import contextlib
import itertools
import mmap
import os
import posixpath
import struct
import zipfile
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

from pxr import Sdf, Tf, Usd, UsdUtils

from gazeexport.core.errors import InputError, OverLimit
from gazeexport.core.files import check_regular, shown
from gazeexport.core.limits import MAX_ASSET_FILE_BYTES, MAX_USD_ASSET_PATHS, MAX_USD_NESTING, MAX_USD_PRIMS

from .suffixes import USD, suffix
from .uris import inside, usd_relative
from .usd_prim_bound import ArcCycle, composed_prims_bound
from .usda_scan import MAGIC, scan_text

CRATE_MAGIC = b"PXR-USDC"
"""How every .usdc (crate) layer begins."""
_LOCAL_HEADER = struct.Struct("<4s22xHH")  # a zip entry's local header: signature, ..., name and extra lengths


@dataclass(frozen=True)
class _Layer:
    """A layer to check: a file, or an entry of a .usdz package (``inner``), and what OpenUSD calls it."""

    file: Path
    inner: str | None
    identifier: str = field(compare=False)


@dataclass(frozen=True)
class _Entry:
    """A package entry: where its bytes start in the package, how many, and whether stored uncompressed."""

    offset: int
    size: int
    stored: bool


def open_layers(path: Path, what: str, also: Path | None = None, hint: str = "") -> list[Sdf.Layer]:
    """Every layer the USD file ``path`` reaches, each opened by Sdf alone (none composed) once it is
    checked; holding them while OpenUSD composes the stage keeps it from reading a layer again.
    ``what`` names the file in messages ("USD character"); ``also``: a second file whose folder
    its asset paths may reach too (validate's --character); ``hint`` ends the message for a path
    outside the folders. InputError, one line naming the layer and the asset path, for what the
    rule refuses (module docstring) and for composition arcs that form a cycle; OverLimit when the layers
    could compose more than MAX_USD_PRIMS prims (usd_prim_bound), before OpenUSD composes any."""
    walk = _Walk(Path(path), what, also, hint)
    layers = walk.run()
    try:
        bound = composed_prims_bound(layers[0], MAX_USD_PRIMS) if layers else 0
    except ArcCycle as cycle:
        raise InputError(f"{walk.given}: its composition arcs form a cycle (through {cycle}); refused") from None
    if bound > MAX_USD_PRIMS:
        raise OverLimit(
            f"{walk.given}: its layers could compose more than {MAX_USD_PRIMS} prims (every reference, payload and "
            "variant counted in full); refused"
        )
    return layers


def check_composed(stage: Usd.Stage, name: str) -> None:
    """InputError when a prim of the composed ``stage`` (instances' prototypes included) sits deeper than
    MAX_USD_NESTING: references can stack layers, each shallow enough, and OpenUSD's writers recurse
    per level; OverLimit when it has more than MAX_USD_PRIMS prims (references can multiply them too),
    found before anything else walks them."""
    prototypes = (Usd.PrimRange.AllPrims(prototype) for prototype in stage.GetPrototypes())
    for count, prim in enumerate(itertools.chain(stage.TraverseAll(), *prototypes), 1):
        if count > MAX_USD_PRIMS:
            raise OverLimit(f"{name}: the composed stage has more than {MAX_USD_PRIMS} prims; refused")
        if prim.GetPath().pathElementCount > MAX_USD_NESTING:
            raise InputError(
                f"{name}: the composed stage nests prims deeper than {MAX_USD_NESTING} levels (its references stack "
                "them); refused"
            )


def check_dependencies(layer_path: Path, character: Path, name: str) -> None:
    """For a layer composed from ``character`` (a flattened stage before it is written or packaged):
    InputError when a file UsdUtils finds from it (what .usdz packaging copies) lies outside the
    character's folder or is no regular file within MAX_ASSET_FILE_BYTES; the layer itself excepted."""
    folder = _folder(character)
    layers, assets, _ = UsdUtils.ComputeAllDependencies(Sdf.AssetPath(str(layer_path)))
    for found in [layer.identifier for layer in layers] + [str(asset) for asset in assets]:
        file = Path(found.split("[", 1)[0] if found.endswith("]") else found)  # a package, for a path inside it
        if file.resolve() == Path(layer_path).resolve():
            continue
        real = inside(name, file, (folder,), "the composed stage reaches", found, "the character's folder")
        check_regular(real, f"{name}: the composed stage reaches", MAX_ASSET_FILE_BYTES)


def _folder(path: Path) -> Path:
    """The folder a USD file's asset paths may reach: where it is named (OpenUSD anchors there), links resolved."""
    return Path(os.path.abspath(path)).parent.resolve()


class _Walk:
    """One check of a file and every layer it reaches, breadth first, each layer once."""

    def __init__(self, path: Path, what: str, also: Path | None, hint: str):
        self.what = what
        self.folders = (_folder(path), *((_folder(also),) if also is not None else ()))
        self.scope = f"the {what}'s folder" + (f" and {shown(also)}'s" if also is not None else "") + hint
        self.packages: dict[Path, dict[str, _Entry]] = {}
        self.seen = 0
        check_regular(path, what, MAX_ASSET_FILE_BYTES)
        self.given = shown(path)
        self.top = self._layer(Path(os.path.abspath(path)))

    def run(self) -> list[Sdf.Layer]:
        queue, queued, opened = deque([self.top]), {self.top}, []
        while queue:
            layer = queue.popleft()
            sdf_layer, paths, arcs = self._read(layer)
            if sdf_layer is None:
                continue
            opened.append(sdf_layer)
            self.seen += len(paths)
            if self.seen > MAX_USD_ASSET_PATHS:
                raise InputError(f"{self.given}: reaches more than {MAX_USD_ASSET_PATHS} asset paths")
            for asset_path in sorted(paths):
                target = self._reach(layer, asset_path, asset_path in arcs)
                if target is not None and target not in queued:
                    queued.add(target)
                    queue.append(target)
        return opened

    def _name(self, layer: _Layer) -> str:
        """A layer as messages show it: the top file as it was given, a package's entry as ``package[entry]``."""
        if layer == self.top:
            return self.given
        return shown(layer.identifier if layer.inner is None else f"{layer.file}[{layer.inner}]")

    def _layer(self, file: Path) -> _Layer:
        """The layer a checked file holds: the file, or a package's first entry (its root layer)."""
        if suffix(file) != ".usdz":
            return _Layer(file, None, str(file))
        entries = self._entries(file)
        if not entries:
            raise InputError(f"{self.what} {shown(file)} is an empty package")
        return _Layer(file, next(iter(entries)), str(file))

    def _read(self, layer: _Layer) -> tuple[Sdf.Layer | None, set[str], set[str]]:
        """The layer opened by Sdf once its bytes pass, its asset paths and the composition arcs among them."""
        name = self._name(layer)
        with open(layer.file, "rb") as handle, _mapped(handle) as data:
            start, size = (0, len(data)) if layer.inner is None else self._stored(layer)
            if size < 0:
                return None, set(), set()
            head = bytes(data[start : start + len(CRATE_MAGIC)])
            kind = suffix(layer.inner or layer.file)
            if head.startswith(MAGIC) and kind in (".usd", ".usda"):
                paths = scan_text(data, start, start + size, name)
            elif head == CRATE_MAGIC and kind in (".usd", ".usdc"):
                paths = set()
            else:
                raise InputError(f"{name}: not a USD layer (neither #usda text nor a PXR-USDC crate)")
        try:
            sdf_layer = Sdf.Layer.FindOrOpen(layer.identifier)
        except Tf.ErrorException:
            sdf_layer = None
        if sdf_layer is None:
            return None, set(), set()
        if head == CRATE_MAGIC:
            _crate_nesting(sdf_layer, name)
        arcs = set(sdf_layer.GetCompositionAssetDependencies())
        params = UsdUtils.ExtractExternalReferencesParams()
        params.SetResolveUdimPaths(True)
        listed = UsdUtils.ExtractExternalReferences(layer.identifier, params)
        return sdf_layer, paths | arcs | {p for bucket in listed for p in bucket}, arcs

    def _stored(self, layer: _Layer) -> tuple[int, int]:
        """(offset, size) of a package entry's bytes; size -1 for one stored compressed (OpenUSD reads none)."""
        entry = self._entries(layer.file)[layer.inner]
        return (entry.offset, entry.size) if entry.stored else (0, -1)

    def _entries(self, package: Path) -> dict[str, _Entry]:
        """A .usdz package's entries in order, read once; InputError when it is no zip archive."""
        if package not in self.packages:
            try:
                with zipfile.ZipFile(package) as archive, open(package, "rb") as handle:
                    entries = {}
                    for info in archive.infolist():
                        handle.seek(info.header_offset)
                        signature, name, extra = _LOCAL_HEADER.unpack(handle.read(_LOCAL_HEADER.size))
                        offset = info.header_offset + _LOCAL_HEADER.size + name + extra
                        if signature != b"PK\x03\x04" or offset + info.compress_size > os.path.getsize(package):
                            raise zipfile.BadZipFile("an entry lies outside the file")
                        stored = info.compress_type == zipfile.ZIP_STORED
                        entries[info.filename] = _Entry(offset, info.compress_size, stored)
            except (zipfile.BadZipFile, struct.error, OSError, ValueError) as error:
                raise InputError(f"{shown(package)}: not a readable .usdz package ({error})") from None
            self.packages[package] = entries
        return self.packages[package]

    def _reach(self, source: _Layer, asset_path: str, arc: bool) -> _Layer | None:
        """The layer ``asset_path`` of ``source`` names, to check next; None for a file that is no layer
        (checked here) or nothing; InputError for what the rule refuses."""
        name = self._name(source)
        what = "sublayer, reference or payload" if arc else "asset path"
        if not asset_path:
            return None
        if asset_path.endswith("]") and "[" in asset_path:  # package.usdz[inner]
            outer, _, inner = asset_path[:-1].partition("[")
            package = self._reach(source, outer, True)
            if package is None or package.inner is None or "[" in inner:
                raise InputError(f"{name}: {what} {asset_path!r} names no layer of a .usdz package; refused")
            return self._in_package(name, package.file, inner, arc, asset_path)
        relative = usd_relative(name, asset_path, what)
        if source.inner is not None:
            inner = posixpath.normpath(posixpath.join(posixpath.dirname(source.inner), relative))
            return self._in_package(name, source.file, inner, arc, asset_path)
        anchored = Path(os.path.normpath(source.file.parent / relative))
        real = inside(name, anchored, self.folders, what, asset_path, self.scope)
        if not (arc or suffix(anchored) in USD):
            if os.path.lexists(real):
                check_regular(real, f"{name}: {what}", MAX_ASSET_FILE_BYTES)
            return None
        check_regular(anchored, f"{name}: {what}", MAX_ASSET_FILE_BYTES)
        if suffix(anchored) not in USD:
            raise InputError(f"{name}: {what} {asset_path!r} is no USD layer ({', '.join(sorted(USD))}); refused")
        return self._layer(anchored)

    def _in_package(self, name: str, package: Path, inner: str, arc: bool, written: str) -> _Layer | None:
        """The layer at ``inner`` inside ``package``; None for an entry that is no layer, or a missing one
        that is no arc."""
        what = "sublayer, reference or payload" if arc else "asset path"
        if inner == ".." or inner.startswith("../"):
            raise InputError(f"{name}: {what} {written!r} points outside its .usdz package; refused")
        layer = arc or suffix(inner) in USD
        if inner not in self._entries(package):
            if layer:
                raise InputError(f"{name}: {what} {written!r} is not in the package {shown(package)}")
            return None
        if not layer:
            return None
        if suffix(inner) not in USD - {".usdz"}:
            raise InputError(
                f"{name}: {what} {written!r} is no USD layer of the package (a package in a package is "
                "not read); refused"
            )
        return _Layer(package, inner, f"{package}[{inner}]")


def _mapped(handle):
    """The open file's bytes as a read-only memory map (``b""`` for an empty file, which cannot be mapped)."""
    if os.fstat(handle.fileno()).st_size == 0:
        return contextlib.nullcontext(b"")
    return mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ)


def _crate_nesting(layer: Sdf.Layer, name: str) -> None:
    """InputError when the crate layer's prims (variants counting two levels, as in text) nest deeper
    than MAX_USD_NESTING; walked with a list, not recursion."""
    stack = [(layer.pseudoRoot, 0)]
    while stack:
        spec, depth = stack.pop()
        if depth > MAX_USD_NESTING:
            raise InputError(f"{name}: prims nested deeper than {MAX_USD_NESTING} levels; refused")
        stack.extend((child, depth + 1) for child in spec.nameChildren.values())
        for variant_set in spec.variantSets.values():
            stack.extend((variant.primSpec, depth + 2) for variant in variant_set.variants.values())
