"""glTF accessors: the component and type tables, appending arrays to a buffer, reading them.

Documents are plain JSON (dicts and lists). An accessor's values come back as a
(count, width) array of its component type; normalized integers are not scaled.
``AccessorReader`` reads them through EXT_meshopt_compression views too, decoding each such view
on first use (gazeexport.formats.meshopt, in memory; the file is never rewritten).
"""

from __future__ import annotations

import numpy as np

from .meshopt import decode_view

COMPONENT_DTYPES = {
    5120: np.dtype(np.int8),
    5121: np.dtype(np.uint8),
    5122: np.dtype(np.int16),
    5123: np.dtype(np.uint16),
    5125: np.dtype(np.uint32),
    5126: np.dtype(np.float32),
}
COMPONENT_TYPES = {dtype: component for component, dtype in COMPONENT_DTYPES.items()}
TYPE_WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
WIDTH_TYPES = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963  # bufferView targets
MESHOPT = "EXT_meshopt_compression"


def element_bytes(component_type, kind) -> int:
    """Bytes of one element of an accessor (0 for an unknown componentType or type)."""
    dtype = COMPONENT_DTYPES.get(component_type) if isinstance(component_type, int) else None
    width = TYPE_WIDTHS.get(kind) if isinstance(kind, str) else None
    return dtype.itemsize * width if dtype is not None and width is not None else 0


class BufferBuilder:
    """Appends arrays to one buffer: each gets a bufferView and an accessor in the given lists.

    ``base``: where the appended bytes start in the buffer (after data already there); each
    array is padded to 4 bytes, so every view starts aligned.
    """

    def __init__(self, views: list, accessors: list, buffer: int = 0, base: int = 0):
        self.views, self.accessors, self.buffer = views, accessors, buffer
        self.base = base
        self.data = bytearray()

    def add(self, array: np.ndarray, target: int | None = None, bounds: bool = False) -> int:
        """The new accessor's index; ``bounds``: with per-column min and max (POSITION, times)."""
        array = np.ascontiguousarray(array)
        width = 1 if array.ndim == 1 else int(np.prod(array.shape[1:]))
        view = {"buffer": self.buffer, "byteOffset": self.base + len(self.data), "byteLength": array.nbytes}
        if target is not None:
            view["target"] = target
        self.views.append(view)
        self.data += array.tobytes() + b"\0" * (-array.nbytes % 4)
        accessor = {
            "bufferView": len(self.views) - 1,
            "componentType": COMPONENT_TYPES[array.dtype],
            "count": len(array),
            "type": WIDTH_TYPES[width],
        }
        if bounds:
            flat = array.reshape(len(array), width)
            accessor.update(min=flat.min(axis=0).tolist(), max=flat.max(axis=0).tolist())
        self.accessors.append(accessor)
        return len(self.accessors) - 1


def read_accessor(document: dict, buffers: list[bytes], index: int) -> np.ndarray:
    """(count, width) values of accessor ``index``, sparse substitution included; ValueError (what
    is wrong, which accessor) for an index, type or range that the document or buffers do not hold."""
    accessor = _item(document, "accessors", index)
    try:
        dtype, width = COMPONENT_DTYPES[accessor["componentType"]], TYPE_WIDTHS[accessor["type"]]
        count = _whole(accessor["count"], "count")
    except (KeyError, TypeError):
        raise ValueError(f"accessor {index}: no known componentType, type and count") from None
    if "bufferView" in accessor:
        values = _view_rows(
            document, buffers, accessor["bufferView"], accessor.get("byteOffset", 0), count, dtype, width
        )
    else:
        values = np.zeros((count, width), dtype)
    if "sparse" in accessor:
        try:
            sparse = accessor["sparse"]
            indices, substitutes, changed = sparse["indices"], sparse["values"], _whole(sparse["count"], "count")
            index_dtype = COMPONENT_DTYPES[indices["componentType"]]
            index_view, value_view = indices["bufferView"], substitutes["bufferView"]
        except (KeyError, TypeError):
            raise ValueError(f"accessor {index}: a malformed sparse object") from None
        where = _view_rows(document, buffers, index_view, indices.get("byteOffset", 0), changed, index_dtype, 1).ravel()
        if np.any(where >= count):
            raise ValueError(f"accessor {index}: a sparse index past its {count} elements")
        values[where] = _view_rows(
            document, buffers, value_view, substitutes.get("byteOffset", 0), changed, dtype, width
        )
    return values


class UndecodableView(ValueError):
    """An EXT_meshopt_compression bufferView whose data cannot be decoded; the message says which and why."""


class AccessorReader:
    """``read(index)``: read_accessor on a document whose EXT_meshopt_compression bufferViews are decoded
    the first time an accessor reads them (each becomes a plain view of a decoded buffer appended to
    the buffers, in memory only). UndecodableView for a compressed view that cannot be decoded,
    ValueError (read_accessor's) for anything else the document or buffers do not hold."""

    def __init__(self, document: dict, buffers: list[bytes]):
        self.buffers = list(buffers)
        views = document.get("bufferViews")
        self.document = dict(document, bufferViews=list(views)) if isinstance(views, list) else document
        self._decoded: set[int] = set()

    def read(self, index: int) -> np.ndarray:
        self._decode_views(index)
        return read_accessor(self.document, self.buffers, index)

    def floats(self, index: int) -> np.ndarray:
        """read(index) as float64, a normalized integer accessor (KHR_mesh_quantization) mapped as the
        specification maps it: unsigned to [0, 1], signed to [-1, 1]."""
        values = self.read(index)
        if not self.document["accessors"][index].get("normalized") or values.dtype.kind == "f":
            return values.astype(np.float64)
        return np.maximum(values.astype(np.float64) / float(np.iinfo(values.dtype).max), -1.0)

    def _decode_views(self, index: int) -> None:
        accessors = self.document.get("accessors")
        if not isinstance(accessors, list) or not isinstance(index, int) or not 0 <= index < len(accessors):
            return  # read_accessor says what is wrong
        item = accessors[index]
        if not isinstance(item, dict) or not isinstance(self.document.get("bufferViews"), list):
            return
        sparse = item.get("sparse") if isinstance(item.get("sparse"), dict) else {}
        wanted = [item.get("bufferView")] + [
            part.get("bufferView") for part in (sparse.get("indices"), sparse.get("values")) if isinstance(part, dict)
        ]
        views = self.document["bufferViews"]
        for view_index in wanted:
            if not isinstance(view_index, int) or not 0 <= view_index < len(views) or view_index in self._decoded:
                continue
            view = views[view_index]
            extensions = view.get("extensions") if isinstance(view, dict) else None
            extension = extensions.get(MESHOPT) if isinstance(extensions, dict) else None
            if extension is None:
                continue
            try:
                source = extension.get("buffer") if isinstance(extension, dict) else None
                if not isinstance(source, int) or not 0 <= source < len(self.buffers):
                    raise ValueError(f"it names buffer {source!r}, which does not exist")
                data = decode_view(extension, self.buffers[source])
            except ValueError as error:
                raise UndecodableView(f"{MESHOPT} bufferView {view_index} could not be decoded ({error})") from None
            self.buffers.append(data)
            plain = {"buffer": len(self.buffers) - 1, "byteLength": len(data)}
            if view.get("byteStride") is not None:
                plain["byteStride"] = view["byteStride"]
            views[view_index] = plain
            self._decoded.add(view_index)


def _item(document: dict, key: str, index) -> dict:
    items = document.get(key)
    if not isinstance(items, list) or not isinstance(index, int) or not 0 <= index < len(items):
        raise ValueError(f"no {key[:-1]} {index!r} (the document has {len(items) if isinstance(items, list) else 0})")
    if not isinstance(items[index], dict):
        raise ValueError(f"{key[:-1]} {index} is not an object")
    return items[index]


def _whole(value, what: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise ValueError(f"{what} {value!r} is not a whole number >= 0")
    return value


def _view_rows(document, buffers, view_index, offset, count, dtype, width) -> np.ndarray:
    view = _item(document, "bufferViews", view_index)
    element = dtype.itemsize * width
    stride = _whole(view.get("byteStride") or element, "byteStride")
    start = _whole(view.get("byteOffset", 0), "byteOffset") + _whole(offset, "byteOffset")
    buffer = view.get("buffer")
    if not isinstance(buffer, int) or not 0 <= buffer < len(buffers):
        raise ValueError(f"bufferView {view_index} names buffer {buffer!r}, which does not exist")
    end = start + stride * (count - 1) + element if count else start
    limit = min(
        len(buffers[buffer]),
        _whole(view.get("byteOffset", 0), "byteOffset") + _whole(view.get("byteLength"), "byteLength"),
    )
    if end > limit:
        raise ValueError(f"bufferView {view_index}: {count} elements from byte {start} end at {end}, past its {limit}")
    rows = np.ndarray((count, width), dtype, buffer=buffers[buffer], offset=start, strides=(stride, dtype.itemsize))
    return np.array(rows)
