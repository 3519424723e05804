"""EXT_meshopt_compression bufferViews decoded, for inspection only (the file's bytes are never rewritten).

``decode_view(extension, source)`` returns the bytes a compressed bufferView stands for, given
its extension object (``buffer``, ``byteOffset``, ``byteLength``, ``byteStride``, ``count``,
``mode``, ``filter``) and the bytes of the buffer it names. Implemented as the extension's
specification (Appendix A and B) and meshoptimizer's reference decoder have it: the attribute
codec (mode ATTRIBUTES, header 0xa0, version 0), the triangle codec (TRIANGLES, 0xe1), the
index sequence codec (INDICES, 0xd1) and the filters NONE, OCTAHEDRAL, QUATERNION and
EXPONENTIAL (to the one unit in the last place the specification allows). Malformed data is a
ValueError saying what is wrong; every loop is bounded by the compressed bytes, and the output
size is checked against what those bytes can hold before anything is allocated.
"""

from __future__ import annotations

import numpy as np

MODES = ("ATTRIBUTES", "TRIANGLES", "INDICES")
FILTERS = ("NONE", "OCTAHEDRAL", "QUATERNION", "EXPONENTIAL")
VERTEX_HEADER, TRIANGLE_HEADER, SEQUENCE_HEADER = 0xA0, 0xE1, 0xD1
VERTEX_TAIL_MIN = 32  # the attribute stream's tail: the baseline element, padded to 32 bytes
UNZIGZAG8 = np.array([(v >> 1) ^ (-(v & 1) & 0xFF) for v in range(256)], np.uint8)
# 2-bit and 4-bit sentinel groups: each byte's deltas, most significant bits first
_TWO = [tuple((b >> shift) & 3 for shift in (6, 4, 2, 0)) for b in range(256)]
_FOUR = [((b >> 4) & 15, b & 15) for b in range(256)]
MASK32 = 0xFFFFFFFF


def decode_view(extension: dict, source: bytes) -> bytes:
    """The decoded bytes (``count`` times ``byteStride``) of a bufferView whose
    EXT_meshopt_compression object is ``extension``; ``source``: the bytes of the buffer it names."""
    if not isinstance(extension, dict):
        raise ValueError("the EXT_meshopt_compression object is not an object")
    offset = _whole(extension.get("byteOffset", 0), "byteOffset")
    length = _whole(extension.get("byteLength"), "byteLength")
    stride = _whole(extension.get("byteStride"), "byteStride")
    count = _whole(extension.get("count"), "count")
    mode, kind = extension.get("mode"), extension.get("filter", "NONE")
    if mode not in MODES:
        raise ValueError(f"mode {mode!r} is not one of {', '.join(MODES)}")
    if kind not in FILTERS:
        raise ValueError(f"filter {kind!r} is not one of {', '.join(FILTERS)}")
    if offset + length > len(source):
        raise ValueError(f"bytes {offset} to {offset + length} are past the end of the buffer ({len(source)} bytes)")
    data = bytes(source[offset : offset + length])
    if mode == "ATTRIBUTES":
        if stride == 0 or stride % 4 or stride > 256:
            raise ValueError(f"byteStride {stride}: ATTRIBUTES needs a multiple of 4 up to 256")
        if kind == "OCTAHEDRAL" and stride not in (4, 8) or kind == "QUATERNION" and stride != 8:
            raise ValueError(f"byteStride {stride}: filter {kind} needs {'4 or 8' if kind == 'OCTAHEDRAL' else '8'}")
        decoded = _attributes(data, count, stride)
        return _filtered(decoded, kind, stride)
    if stride not in (2, 4):
        raise ValueError(f"byteStride {stride}: {mode} needs 2 or 4")
    if kind != "NONE":
        raise ValueError(f"filter {kind}: {mode} takes no filter")
    indices = _triangles(data, count) if mode == "TRIANGLES" else _sequence(data, count)
    return indices.astype("<u2" if stride == 2 else "<u4").tobytes()


def _whole(value, what: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise ValueError(f"{what} {value!r} is not a whole number >= 0")
    return value


def _block_elements(stride: int) -> int:
    return min((8192 // stride) & ~15, 256)


def _header_bytes(elements: int) -> int:
    return ((elements + 15) // 16 + 3) // 4


def _attributes(data: bytes, count: int, stride: int) -> np.ndarray:
    """(count, stride) bytes of an attribute stream (version 0)."""
    if not data:
        raise ValueError("an empty ATTRIBUTES stream")
    if data[0] != VERTEX_HEADER:
        if data[0] & 0xF0 == VERTEX_HEADER:
            raise ValueError(f"attribute codec version {data[0] & 15}; EXT_meshopt_compression uses version 0")
        raise ValueError(f"header byte 0x{data[0]:02x} is not an ATTRIBUTES stream's 0xa0")
    tail = max(VERTEX_TAIL_MIN, stride)
    end = len(data) - tail  # where the attribute blocks must end
    block = _block_elements(stride)
    full, rest = divmod(count, block)
    least = 1 + stride * (full * _header_bytes(block) + (_header_bytes(rest) if rest else 0))
    if least > end:
        raise ValueError(f"{len(data)} bytes cannot hold {count} elements of {stride} bytes (truncated)")
    last = np.frombuffer(data, np.uint8, stride, len(data) - stride).copy()
    out = np.empty((count, stride), np.uint8)
    pos = 1
    for start in range(0, count, block):
        n = min(block, count - start)
        groups = (n + 15) // 16
        headers = _header_bytes(n)
        deltas = bytearray(stride * groups * 16)
        for k in range(stride):
            if pos + headers > end:
                raise ValueError(f"the attribute stream is truncated at byte {pos}")
            header = data[pos : pos + headers]
            pos += headers
            for g in range(groups):
                bits = (header[g >> 2] >> ((g & 3) << 1)) & 3
                if bits == 0:
                    continue
                at = (k * groups + g) * 16
                if bits == 3:
                    if pos + 16 > end:
                        raise ValueError(f"the attribute stream is truncated at byte {pos}")
                    deltas[at : at + 16] = data[pos : pos + 16]
                    pos += 16
                    continue
                width, table, sentinel = (4, _TWO, 3) if bits == 1 else (8, _FOUR, 15)
                if pos + width > end:
                    raise ValueError(f"the attribute stream is truncated at byte {pos}")
                values = [v for b in data[pos : pos + width] for v in table[b]]
                pos += width
                for m in range(16):
                    if values[m] == sentinel:
                        if pos >= end:
                            raise ValueError(f"the attribute stream is truncated at byte {pos}")
                        values[m] = data[pos]
                        pos += 1
                deltas[at : at + 16] = bytes(values)
        steps = UNZIGZAG8[np.frombuffer(bytes(deltas), np.uint8).reshape(stride, groups * 16)[:, :n]]
        values = np.cumsum(steps, axis=1, dtype=np.uint8) + last[:, None]  # byte arithmetic wraps round
        out[start : start + n] = values.T
        last = values[:, -1].copy()
    if pos != end:
        raise ValueError(f"the attribute stream has {end - pos} bytes left over before its tail")
    return out


def _vbyte(data: bytes, pos: int, end: int) -> tuple[int, int]:
    """(value, next position) of a varint-7 (LEB128) number of up to 5 bytes, as meshoptimizer reads it."""
    value = shift = 0
    for i in range(5):
        if pos >= end:
            raise ValueError(f"the index stream is truncated at byte {pos}")
        byte = data[pos]
        pos += 1
        value |= (byte & 0x7F if i < 4 else byte) << shift
        if byte < 0x80:
            break
        shift += 7
    return value & MASK32, pos


def _unzigzag32(v: int) -> int:
    return (v >> 1) ^ (-(v & 1) & MASK32)


def _triangles(data: bytes, count: int) -> np.ndarray:
    """The ``count`` indices of a triangle stream (mode TRIANGLES)."""
    if count % 3:
        raise ValueError(f"count {count}: TRIANGLES needs a multiple of 3")
    triangles = count // 3
    if len(data) < 1 + triangles + 16:
        raise ValueError(f"{len(data)} bytes cannot hold {triangles} triangles (truncated)")
    if data[0] != TRIANGLE_HEADER:
        raise ValueError(f"header byte 0x{data[0]:02x} is not a TRIANGLES stream's 0xe1")
    decoder = _TriangleDecoder(data, 1 + triangles)
    out = np.empty(count, np.uint32)
    for i in range(triangles):
        code = data[1 + i]
        high, low = code >> 4, code & 15
        out[3 * i : 3 * i + 3] = decoder.from_edge(high, low) if high < 15 else decoder.free(low)
    if decoder.pos != decoder.end:
        raise ValueError(f"the triangle stream has {decoder.end - decoder.pos} bytes left over before its tail")
    return out


class _TriangleDecoder:
    """The index codec's state over one stream: the 16 most recent edges and vertices (FIFOs), the next new
    index, the last explicit one, and the read position of the extra data after the codes (which ends
    where the 16 code-auxiliary bytes begin)."""

    def __init__(self, data: bytes, extra_from: int):
        self.data, self.end = data, len(data) - 16
        self.codeaux = data[self.end :]
        self.edges = [(MASK32, MASK32)] * 16
        self.vertices = [MASK32] * 16
        self.edge_at = self.vertex_at = 0
        self.next = self.last = 0
        self.pos = extra_from

    def _new(self) -> int:
        index, self.next = self.next, (self.next + 1) & MASK32
        return index

    def _explicit(self) -> int:
        value, self.pos = _vbyte(self.data, self.pos, self.end)
        self.last = (self.last + _unzigzag32(value)) & MASK32
        return self.last

    def _push_vertex(self, index: int) -> None:
        self.vertices[self.vertex_at] = index
        self.vertex_at = (self.vertex_at + 1) & 15

    def _push_edges(self, *edges: tuple[int, int]) -> None:
        for edge in edges:
            self.edges[self.edge_at] = edge
            self.edge_at = (self.edge_at + 1) & 15

    def from_edge(self, high: int, low: int) -> tuple[int, int, int]:
        """A triangle on a recent edge (code's high nibble < 15); its third vertex by the low nibble."""
        a, b = self.edges[(self.edge_at - 1 - high) & 15]
        if low == 0:
            c = self._new()
        elif low < 13:
            c = self.vertices[(self.vertex_at - 1 - low) & 15]
        elif low < 15:
            self.last = c = (self.last + (1 if low == 14 else -1)) & MASK32
        else:
            c = self._explicit()
        if low == 0 or low >= 13:
            self._push_vertex(c)
        self._push_edges((c, b), (a, c))
        return a, b, c

    def free(self, low: int) -> tuple[int, int, int]:
        """A triangle sharing no recent edge (code's high nibble 15), its corners coded by an extra byte."""
        if low < 14:
            extra, explicit = self.codeaux[low], False
        else:
            if self.pos >= self.end:
                raise ValueError(f"the index stream is truncated at byte {self.pos}")
            extra, explicit = self.data[self.pos], True
            self.pos += 1
            if extra == 0:
                self.next = 0
        z, w = extra >> 4, extra & 15
        a = self._explicit() if low == 15 else self._new()
        corners = []
        for part in (z, w):
            if part == 0:
                corners.append(self._new())
            elif part == 15 and explicit:
                corners.append(self._explicit())
            else:
                corners.append(self.vertices[(self.vertex_at - part) & 15])
        b, c = corners
        self._push_vertex(a)
        for part, index in ((z, b), (w, c)):
            if part == 0 or (part == 15 and explicit):
                self._push_vertex(index)
        self._push_edges((b, a), (c, b), (a, c))
        return a, b, c


def _sequence(data: bytes, count: int) -> np.ndarray:
    """The ``count`` indices of an index sequence (mode INDICES)."""
    if len(data) < 1 + count + 4:
        raise ValueError(f"{len(data)} bytes cannot hold {count} indices (truncated)")
    if data[0] != SEQUENCE_HEADER:
        raise ValueError(f"header byte 0x{data[0]:02x} is not an INDICES stream's 0xd1")
    end = len(data) - 4
    out = np.empty(count, np.uint32)
    last = [0, 0]
    pos = 1
    for i in range(count):
        v, pos = _vbyte(data, pos, end)
        baseline = v & 1
        last[baseline] = out[i] = (last[baseline] + _unzigzag32(v >> 1)) & MASK32
    if pos != end:
        raise ValueError(f"the index sequence has {end - pos} bytes left over before its tail")
    return out


def _filtered(decoded: np.ndarray, kind: str, stride: int) -> bytes:
    """The decoded elements with the filter ``kind`` undone (float32 arithmetic, as the reference)."""
    if kind == "NONE" or not len(decoded):
        return decoded.tobytes()
    with np.errstate(all="ignore"):
        if kind == "OCTAHEDRAL":
            kind_of = np.dtype("<i1" if stride == 4 else "<i2")
            top = np.float32(127 if stride == 4 else 32767)
            values = decoded.reshape(-1).view(kind_of).reshape(-1, 4).copy()
            x, y = values[:, 0].astype(np.float32), values[:, 1].astype(np.float32)
            z = values[:, 2].astype(np.float32) - np.abs(x) - np.abs(y)
            t = np.minimum(z, np.float32(0))
            x = x + np.where(x >= 0, t, -t)
            y = y + np.where(y >= 0, t, -t)
            scale = top / np.sqrt(x * x + y * y + z * z)
            for column, value in enumerate((x, y, z)):
                values[:, column] = _rounded(value * scale, top)
            return values.tobytes()
        if kind == "QUATERNION":
            values = decoded.reshape(-1).view("<i2").reshape(-1, 4)
            scale = np.float32(1 / np.sqrt(np.float32(2))) / (values[:, 3] | 3).astype(np.float32)
            x, y, z = (values[:, c].astype(np.float32) * scale for c in range(3))
            w = np.sqrt(np.maximum(np.float32(1) - x * x - y * y - z * z, np.float32(0)))
            top = np.float32(32767)
            which = (values[:, 3] & 3).astype(np.intp)
            out = np.empty_like(values)
            rows = np.arange(len(values))
            for shift, value in ((1, x), (2, y), (3, z), (0, w)):
                out[rows, (which + shift) & 3] = _rounded(value * top, top)
            return out.tobytes()
        values = decoded.reshape(-1).view("<i4")  # EXPONENTIAL
        exponent = values >> 24
        mantissa = ((values << 8) >> 8).astype(np.float32)
        return np.ldexp(mantissa, exponent.astype(np.int32)).astype("<f4").tobytes()


def _rounded(value: np.ndarray, top: np.float32) -> np.ndarray:
    """Rounded half away from zero, as the reference decoder's ``int(v + (v >= 0 ? 0.5 : -0.5))``;
    what no valid element yields (NaN, out of range) is clipped to ±top."""
    rounded = np.trunc(value + np.where(value >= 0, np.float32(0.5), np.float32(-0.5)))
    return np.clip(np.nan_to_num(rounded, nan=0.0), -top - 1, top).astype(np.int32)
