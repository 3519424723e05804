"""A .glb or .gltf file as plain JSON and the bytes of each of its buffers, read safely.

The file and every file it names are read as regular files within MAX_ASSET_FILE_BYTES, the
JSON strictly (gazeexport.core.json_text), a document of more than MAX_GLTF_NODES nodes refused
before anything walks them, URIs by gazeexport.formats.uris' rules. Every problem is an
InputError naming the file (OverLimit for a limit passed).
"""

from __future__ import annotations

from pathlib import Path

from gazeexport.core.errors import InputError, OverLimit
from gazeexport.core.files import read_regular, shown
from gazeexport.core.json_text import parse_json
from gazeexport.core.limits import MAX_ASSET_FILE_BYTES, MAX_GLTF_NODES

from . import glb, uris


def parse_gltf(path: Path, data: bytes, container: str) -> tuple[dict, bytes | None, bytes]:
    """(document, BIN chunk or None, raw chunks after it) of a file's bytes; ``container``: "glb"
    or "gltf". The document is a JSON object of at most MAX_GLTF_NODES nodes, not yet checked against the
    glTF schema."""
    if container == "glb":
        try:
            text, bin_chunk, extra = glb.split(data)
        except glb.GlbError as error:
            raise InputError(f"{shown(path)}: {error}") from None
    else:
        text, bin_chunk, extra = data, None, b""
    document = parse_json(text, f"{shown(path)}: the glTF JSON")
    if not isinstance(document, dict):
        raise InputError(f"{shown(path)}: the glTF JSON is not an object")
    nodes = document.get("nodes")
    if isinstance(nodes, list) and len(nodes) > MAX_GLTF_NODES:
        raise OverLimit(f"{shown(path)}: {len(nodes)} nodes; at most {MAX_GLTF_NODES} are read")
    return document, bin_chunk, extra


def buffer_data(path: Path, document: dict, index: int, bin_chunk: bytes | None) -> bytes:
    """The bytes of buffer ``index``: the BIN chunk for a first buffer without a uri (other such
    buffers, e.g. EXT_meshopt_compression fallbacks, have none), a data: URI decoded, or a file."""
    buffer = document["buffers"][index]
    uri = buffer.get("uri") if isinstance(buffer, dict) else None
    if uri is None:
        return (bin_chunk or b"") if index == 0 else b""
    return linked_file(path, uri, f"buffer {index}")


def usable_sizes(document: dict, held: list[int]) -> list[int]:
    """Each buffer's usable length in bytes: ``held``, the bytes its data has, but its declared ``byteLength``
    for a buffer that EXT_meshopt_compression marks as a fallback (it holds no bytes by design: its views are
    decoded from compressed ones)."""
    sizes = []
    for buffer, size in zip(document.get("buffers", []), held):
        fallback = buffer.get("extensions", {}).get("EXT_meshopt_compression", {}).get("fallback")
        sizes.append(max(size, buffer["byteLength"]) if fallback else size)
    return sizes


def views_past_their_buffer(document: dict, sizes: list[int]) -> list[tuple[int, int, int]]:
    """(index, end byte, buffer size) of each bufferView that ends past its buffer's ``sizes`` entry."""
    found = []
    for index, view in enumerate(document.get("bufferViews", [])):
        end = view.get("byteOffset", 0) + view["byteLength"]
        if end > sizes[view["buffer"]]:
            found.append((index, end, sizes[view["buffer"]]))
    return found


def linked_file(path: Path, uri, what: str) -> bytes:
    """The bytes a buffer's or image's ``uri`` names: a data: URI or a file beside ``path``."""
    local = uris.local_path(path, uri, what)
    if local is None:
        return uris.data_bytes(path, uri, what)
    return read_regular(local, f"{shown(path)}: {what} file", MAX_ASSET_FILE_BYTES)


def linked_paths(path: Path, document: dict) -> tuple[Path, ...]:
    """The files beside ``path`` that its document's buffers and images name (not data: URIs), by
    uris.local_path's rules (InputError for a URI they refuse)."""
    found = []
    for key in ("buffers", "images"):
        items = document.get(key, [])
        for index, item in enumerate(items if isinstance(items, list) else []):
            uri = item.get("uri") if isinstance(item, dict) else None
            local = uris.local_path(path, uri, f"{key[:-1]} {index}") if uri is not None else None
            if local is not None:
                found.append(local)
    return tuple(found)


def read_gltf(path: Path) -> tuple[dict, bytes | None]:
    """(document, BIN chunk or None) of a .glb (told by its magic) or .gltf file."""
    data = read_regular(path, "glTF file", MAX_ASSET_FILE_BYTES)
    document, bin_chunk, _ = parse_gltf(path, data, "glb" if data[:4] == glb.MAGIC else "gltf")
    return document, bin_chunk


def load_gltf(path: Path) -> tuple[dict, list[bytes]]:
    """(document, buffers) of a .glb or .gltf; InputError when it is broken or unsafe."""
    path = Path(path)
    document, bin_chunk = read_gltf(path)
    buffers = document.get("buffers", [])
    if not isinstance(buffers, list):
        raise InputError(f"{shown(path)}: 'buffers' must be a list")
    return document, [buffer_data(path, document, i, bin_chunk) for i in range(len(buffers))]
