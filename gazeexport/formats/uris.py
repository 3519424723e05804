"""Which files a character's URIs and asset paths may name: relative paths to files inside the
character's folder; nothing on a network, by absolute path or outside that folder (symbolic links
resolved). glTF also takes ``data:`` URIs; USD asset paths are read as OpenUSD reads them (not
percent-decoded; ``package.usdz[inner]`` names a file inside a package, see usd_files)."""

from __future__ import annotations

import base64
import binascii
import re
from pathlib import Path
from urllib.parse import unquote, urlparse

from gazeexport.core.errors import InputError
from gazeexport.core.files import shown
from gazeexport.core.limits import MAX_NAME_BYTES

_SCHEME = re.compile(r"[A-Za-z][A-Za-z0-9+.-]*:")
"""How an asset path with a scheme begins: ``http:``, ``anon:``, ``omniverse:``, a drive letter ``C:``."""


def is_data(uri: str) -> bool:
    """Whether ``uri`` holds its bytes itself (a ``data:`` URI)."""
    return uri.startswith("data:")


def local_path(asset: Path, uri, what: str) -> Path | None:
    """The file a relative URI of ``asset`` (a .gltf/.glb path) names inside its folder; None for a
    data: URI. InputError (naming ``asset`` and ``what``) for a URI that is not a string, has a
    scheme or host, is absolute, leaves the folder, holds a NUL byte or a name over MAX_NAME_BYTES."""
    asset = Path(asset)
    if not isinstance(uri, str):
        raise InputError(f"{shown(asset)}: {what} has a uri that is not a string")
    if is_data(uri):
        return None
    parsed = urlparse(uri)
    if parsed.scheme or parsed.netloc or uri.startswith(("/", "\\")):
        raise InputError(
            f"{shown(asset)}: {what} points to {uri!r}; only files beside the asset (relative paths) and data: URIs "
            "are read"
        )
    relative = _plain(shown(asset), unquote(parsed.path), f"{what} has a uri", uri)
    folder = asset.resolve().parent
    target = (folder / relative).resolve()
    if not target.is_relative_to(folder):
        raise InputError(f"{shown(asset)}: {what} points outside the asset's folder ({uri!r}); refused")
    return target


def usd_relative(source: str, asset_path: str, what: str) -> str:
    """``asset_path`` (of the USD layer ``source``, as a message shows it) when it is a plain relative
    path; InputError for an absolute path, a scheme, an expression (`` `...` ``, which OpenUSD
    evaluates), file-format arguments (``:SDF_FORMAT_ARGS:``, which open another file than the one
    named), a NUL byte or a name over MAX_NAME_BYTES."""
    if asset_path.startswith(("/", "\\")) or _SCHEME.match(asset_path):
        raise InputError(
            f"{source}: {what} {asset_path!r} is not a relative path; only relative paths inside the file's folder "
            "are read"
        )
    if asset_path.startswith("`") or ":SDF_FORMAT_ARGS:" in asset_path:
        raise InputError(f"{source}: {what} {asset_path!r} is an expression or has file-format arguments; refused")
    return _plain(source, asset_path, what, asset_path)


def inside(source: str, target: Path, folders: tuple[Path, ...], what: str, written: str, scope: str) -> Path:
    """``target`` with its symbolic links resolved, when that lies inside one of ``folders`` (resolved);
    InputError naming ``source``, ``what``, the path as ``written`` and the folders' ``scope`` otherwise."""
    real = target.resolve()
    if not any(real.is_relative_to(folder) for folder in folders):
        raise InputError(f"{source}: {what} {written!r} points outside {scope}; refused")
    return real


def _plain(source: str, relative: str, what: str, written: str) -> str:
    """``relative`` when it holds no NUL byte and no name over MAX_NAME_BYTES; InputError otherwise."""
    if "\0" in relative:
        raise InputError(f"{source}: {what} with a NUL byte ({written!r}); refused")
    if any(len(part.encode("utf-8", "surrogatepass")) > MAX_NAME_BYTES for part in relative.split("/")):
        raise InputError(f"{source}: {what} naming a file of over {MAX_NAME_BYTES} bytes; refused")
    return relative


def data_bytes(asset: Path, uri: str, what: str) -> bytes:
    """The bytes of a base64 ``data:`` URI; InputError (naming ``asset`` and ``what``) when it is malformed."""
    _, comma, payload = uri.partition(",")
    try:
        if not comma:
            raise ValueError
        return base64.b64decode(payload, validate=True)
    except (ValueError, binascii.Error):
        raise InputError(f"{shown(asset)}: {what} has a malformed data: URI (base64 expected)") from None
